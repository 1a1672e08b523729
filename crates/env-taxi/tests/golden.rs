//! Golden replay: every Taxi table under `data/golden/` matches the Rust env, and alterations are caught.

use std::path::PathBuf;

use env_taxi::golden::{recognises, replay};
use serde_json::Value;

fn golden_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../data/golden")
}

fn load(name: &str) -> Value {
    let text = std::fs::read_to_string(golden_dir().join(name)).expect("golden file readable");
    serde_json::from_str(&text).expect("golden file is JSON")
}

#[test]
fn every_taxi_table_in_data_golden_replays_without_divergence() {
    let mut replayed = Vec::new();
    for entry in std::fs::read_dir(golden_dir()).expect("data/golden exists") {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|e| e != "json") {
            continue;
        }
        let doc: Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
        if !recognises(&doc) {
            continue;
        }
        let result = replay(&doc).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        assert_eq!(result.divergence, None, "{}", path.display());
        // 3000 transitions of 3 or more values each, plus the initial states.
        assert!(
            result.checked > 9000,
            "{}: only {} checked",
            path.display(),
            result.checked
        );
        replayed.push(path.file_name().unwrap().to_string_lossy().into_owned());
    }
    for name in ["taxi_v3_table.json", "taxi_v4_rainy_table.json"] {
        assert!(
            replayed.iter().any(|r| r == name),
            "{name} not replayed: {replayed:?}"
        );
    }
}

#[test]
fn the_other_golden_files_are_not_taken_for_taxi_tables() {
    assert!(!recognises(&load("cartpole_v1_traces.json")));
    assert!(!recognises(&load("highway_highway_v0_seed0.json")));
}

#[test]
fn emitted_document_equals_the_recorded_one() {
    for name in ["taxi_v3_table.json", "taxi_v4_rainy_table.json"] {
        let doc = load(name);
        let result = replay(&doc).unwrap();
        assert_eq!(result.emitted, doc, "{name}");
    }
}

#[test]
fn an_altered_transition_is_reported_at_its_state_action_and_field() {
    let mut doc = load("taxi_v3_table.json");
    doc["transitions"][328][4][0] = 329.into();
    doc["transitions"][400][5][1] = 20.0.into();
    let result = replay(&doc).unwrap();
    let d = result.divergence.expect("divergence");
    assert_eq!(d.location, "state 328, action 4");
    assert_eq!(d.field, "next_state");
    assert_eq!(d.expected, "329");
    assert_eq!(d.got, "328");
    // The emitted document carries the Rust value, not the altered one.
    assert_eq!(result.emitted["transitions"][328][4][0], 328);
}

#[test]
fn an_altered_rainy_probability_is_reported_with_the_outcome_index() {
    let mut doc = load("taxi_v4_rainy_table.json");
    doc["transitions"][77][2][2][0] = 0.2.into();
    let d = replay(&doc).unwrap().divergence.expect("divergence");
    assert_eq!(d.location, "state 77, action 2");
    assert_eq!(d.field, "outcomes[2].probability");
}

#[test]
fn the_deterministic_table_replayed_as_rainy_diverges_on_the_outcome_count() {
    let mut doc = load("taxi_v3_table.json");
    doc["config"] = serde_json::json!({"is_rainy": true});
    let d = replay(&doc).unwrap().divergence.expect("divergence");
    assert_eq!(d.location, "state 0, action 0");
    assert_eq!(d.field, "outcomes");
    assert_eq!((d.expected.as_str(), d.got.as_str()), ("1", "3"));
}

#[test]
fn altered_initial_states_render_and_mask_are_caught() {
    let mut doc = load("taxi_v3_table.json");
    doc["initial_states"][0] = 0.into();
    let d = replay(&doc).unwrap().divergence.expect("divergence");
    assert_eq!(d.location, "initial_states (ascending)");

    let mut doc = load("taxi_v3_table.json");
    doc["ansi_render"]["328"] = "+---------+\n".into();
    let d = replay(&doc).unwrap().divergence.expect("divergence");
    assert_eq!(d.location, "ansi_render, state 328");

    let mut doc = load("taxi_v3_table.json");
    doc["action_mask"]["454"][3] = 0.into();
    let d = replay(&doc).unwrap().divergence.expect("divergence");
    assert_eq!(
        (d.location.as_str(), d.field.as_str()),
        ("action_mask, state 454", "[3]")
    );

    let mut doc = load("taxi_v3_table.json");
    doc["decode_examples"]["454"][0] = 3.into();
    let d = replay(&doc).unwrap().divergence.expect("divergence");
    assert_eq!(
        (d.location.as_str(), d.field.as_str()),
        ("decode_examples, state 454", "[0]")
    );
}

#[test]
fn malformed_documents_are_errors_that_name_what_is_wrong() {
    let mut doc = load("taxi_v3_table.json");
    doc.as_object_mut().unwrap().remove("transitions");
    let err = replay(&doc).unwrap_err().to_string();
    assert!(err.contains("transitions"), "{err}");

    let mut doc = load("taxi_v3_table.json");
    doc["transitions"][3][1] = serde_json::json!([7, "x", false]);
    let err = replay(&doc).unwrap_err().to_string();
    assert!(
        err.contains("transitions[3][1]") && err.contains("reward"),
        "{err}"
    );

    let mut doc = load("taxi_v3_table.json");
    doc["ansi_render"] = serde_json::json!({"three": "x"});
    let err = replay(&doc).unwrap_err().to_string();
    assert!(err.contains("three"), "{err}");

    let mut doc = load("taxi_v3_table.json");
    doc["config"] = serde_json::json!({"is_rainy": true, "rainy_probability": 0.9});
    let err = replay(&doc).unwrap_err().to_string();
    assert!(err.contains("rainy_probability"), "{err}");
}
