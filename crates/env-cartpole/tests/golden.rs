//! Golden replay: every CartPole trace under `data/golden/` matches the Rust env, and alterations are caught.

use std::path::PathBuf;

use env_cartpole::golden::{recognises, replay};
use serde_json::{Value, json};

fn golden_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../data/golden")
}

fn load(name: &str) -> Value {
    let text = std::fs::read_to_string(golden_dir().join(name)).expect("golden file readable");
    serde_json::from_str(&text).expect("golden file is JSON")
}

#[test]
fn every_cartpole_trace_in_data_golden_replays_without_divergence() {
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
        assert!(result.checked > 0);
        replayed.push(path.file_name().unwrap().to_string_lossy().into_owned());
    }
    assert!(
        replayed.iter().any(|r| r == "cartpole_v1_traces.json"),
        "{replayed:?}"
    );
}

#[test]
fn the_recorded_traces_are_checked_value_by_value() {
    let doc = load("cartpole_v1_traces.json");
    let steps: usize = doc["episodes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e["steps"].as_array().unwrap().len())
        .sum();
    let result = replay(&doc).unwrap();
    // Four obs, four state, reward and two flags per step.
    assert_eq!(result.checked, steps * 11);
    // The dynamics keep the reference's operation order: the float64 states
    // come out bit for bit, so the emitted document is the recorded one.
    assert_eq!(result.emitted, doc);
    let ep = &result.emitted["episodes"][4];
    assert_eq!(ep["steps"].as_array().unwrap().len(), 500);
    assert_eq!(ep["steps"][499]["truncated"], true);
    assert_eq!(ep["initial_state"], doc["episodes"][4]["initial_state"]);
    let (got, want) = (
        &ep["steps"][10]["state"][2],
        &doc["episodes"][4]["steps"][10]["state"][2],
    );
    assert!((got.as_f64().unwrap() - want.as_f64().unwrap()).abs() < 1e-12);
}

#[test]
fn other_golden_files_are_not_taken_for_cartpole_traces() {
    assert!(!recognises(&load("taxi_v3_table.json")));
    assert!(!recognises(&load("highway_highway_v0_seed0.json")));
}

#[test]
fn an_altered_state_is_reported_at_its_episode_step_and_field() {
    let mut doc = load("cartpole_v1_traces.json");
    let v = doc["episodes"][1]["steps"][7]["state"][2].as_f64().unwrap();
    doc["episodes"][1]["steps"][7]["state"][2] = json!(v * (1.0 + 1e-7));
    // A later, larger alteration must not hide the first one.
    doc["episodes"][2]["steps"][0]["obs"][0] = json!(1.0);
    let d = replay(&doc).unwrap().divergence.expect("divergence");
    assert_eq!(d.location, "episode 1, step 7");
    assert_eq!(d.field, "state[2]");
    assert_eq!(d.got, v.to_string());
}

#[test]
fn a_state_within_tolerance_is_not_a_divergence() {
    let mut doc = load("cartpole_v1_traces.json");
    let v = doc["episodes"][0]["steps"][3]["state"][0].as_f64().unwrap();
    doc["episodes"][0]["steps"][3]["state"][0] = json!(v * (1.0 + 1e-11));
    let v = doc["episodes"][0]["steps"][3]["obs"][1].as_f64().unwrap();
    doc["episodes"][0]["steps"][3]["obs"][1] = json!(v + 5e-7);
    assert_eq!(replay(&doc).unwrap().divergence, None);
}

#[test]
fn an_altered_action_diverges_at_that_step_in_the_observation() {
    let mut doc = load("cartpole_v1_traces.json");
    let a = doc["episodes"][5]["steps"][40]["action"].as_u64().unwrap();
    doc["episodes"][5]["steps"][40]["action"] = json!(1 - a);
    let d = replay(&doc).unwrap().divergence.expect("divergence");
    assert_eq!(d.location, "episode 5, step 40");
    // The push changes the cart velocity at once.
    assert_eq!(d.field, "obs[1]");
}

#[test]
fn altered_reward_and_flags_are_caught() {
    let mut doc = load("cartpole_v1_traces.json");
    doc["episodes"][0]["steps"][24]["terminated"] = json!(false);
    let d = replay(&doc).unwrap().divergence.expect("divergence");
    assert_eq!(
        (d.location.as_str(), d.field.as_str()),
        ("episode 0, step 24", "terminated")
    );

    let mut doc = load("cartpole_v1_traces.json");
    doc["episodes"][3]["steps"][2]["reward"] = json!(0.0);
    let d = replay(&doc).unwrap().divergence.expect("divergence");
    assert_eq!(
        (d.location.as_str(), d.field.as_str()),
        ("episode 3, step 2", "reward")
    );

    // The same traces under the Sutton-Barto reward differ in the first reward.
    let mut doc = load("cartpole_v1_traces.json");
    doc["config"] = json!({"sutton_barto_reward": true});
    let d = replay(&doc).unwrap().divergence.expect("divergence");
    assert_eq!(
        (d.location.as_str(), d.field.as_str(), d.got.as_str()),
        ("episode 0, step 0", "reward", "0")
    );

    // Without the time limit the long episodes are not truncated.
    let mut doc = load("cartpole_v1_traces.json");
    doc["episodes"][4]["config"] = json!({"max_episode_steps": null});
    let d = replay(&doc).unwrap().divergence.expect("divergence");
    assert_eq!(
        (d.location.as_str(), d.field.as_str()),
        ("episode 4, step 499", "truncated")
    );
}

#[test]
fn malformed_documents_are_errors_that_name_what_is_wrong() {
    let err = replay(&json!({"episodes": 3})).unwrap_err().to_string();
    assert!(err.contains("episodes"), "{err}");

    let mut doc = load("cartpole_v1_traces.json");
    doc["episodes"][2]["steps"][5]
        .as_object_mut()
        .unwrap()
        .remove("action");
    let err = replay(&doc).unwrap_err().to_string();
    assert!(
        err.contains("episodes[2].steps[5]") && err.contains("action"),
        "{err}"
    );

    let mut doc = load("cartpole_v1_traces.json");
    doc["episodes"][0]["steps"][1]["action"] = json!(2);
    let err = replay(&doc).unwrap_err().to_string();
    assert!(err.contains("invalid action 2"), "{err}");

    let mut doc = load("cartpole_v1_traces.json");
    doc["episodes"][0]["initial_state"] = json!([0.0, 0.0]);
    assert!(
        replay(&doc)
            .unwrap_err()
            .to_string()
            .contains("initial_state")
    );

    let mut doc = load("cartpole_v1_traces.json");
    doc["config"] = json!({"kinematics_integrator": "rk4"});
    assert!(replay(&doc).unwrap_err().to_string().contains("rk4"));
}
