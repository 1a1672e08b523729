//! The intersection's right of way against highway-env's: every regulation step recorded
//! by `tools/record_regulation.py` (`data/golden/regulation_*.json`) replays to the
//! reference's target speeds and yields, and a changed decision is seen; and the
//! intersection's IDM parameters (`tools/record_idm.py`) give the reference's
//! accelerations.

use std::path::PathBuf;

use env_highway::scenarios::regulation_golden::{recognises, replay};
use serde_json::Value;

fn files() -> Vec<Value> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../data/golden");
    let mut out = Vec::new();
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().and_then(|e| e.to_str()) != Some("json") {
            continue;
        }
        let doc: Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
        if recognises(&doc) {
            out.push(doc);
        }
    }
    out
}

#[test]
fn every_recorded_regulation_step_yields_as_the_reference() {
    let files = files();
    assert!(!files.is_empty(), "no regulation golden file");
    for doc in &files {
        let calls = doc["calls"].as_array().unwrap();
        let told: usize = calls
            .iter()
            .flat_map(|c| c["after"].as_array().unwrap())
            .filter(|a| a["is_yielding"] == true)
            .count();
        // Enough decisions of both kinds to matter.
        assert!(
            calls.len() >= 100 && told >= 10,
            "{} calls, {told} yields",
            calls.len()
        );
        let r = replay(doc).unwrap();
        assert!(r.divergence.is_none(), "{}", r.divergence.unwrap());
        assert!(r.checked >= 2 * calls.len());
    }
}

#[test]
fn a_changed_decision_is_a_divergence() {
    let mut doc = files().remove(0);
    let (k, i) = doc["calls"]
        .as_array()
        .unwrap()
        .iter()
        .enumerate()
        .find_map(|(k, c)| {
            c["after"]
                .as_array()
                .unwrap()
                .iter()
                .position(|a| a["is_yielding"] == true)
                .map(|i| (k, i))
        })
        .unwrap();
    doc["calls"][k]["after"][i]["is_yielding"] = Value::Bool(false);
    let d = replay(&doc).unwrap().divergence.expect("a divergence");
    assert_eq!(d.field, "is_yielding");
    assert!(
        d.location.contains(&format!("call {k}, vehicle {i}")),
        "{}",
        d.location
    );
}

#[test]
fn the_intersection_s_traffic_drives_by_its_own_idm_parameters() {
    use env_highway::scenarios::intersection::{recognises_idm, replay_idm};
    let path =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../data/golden/idm_intersection.json");
    let doc: Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    assert!(recognises_idm(&doc));
    let r = replay_idm(&doc).unwrap();
    assert!(r.divergence.is_none(), "{}", r.divergence.unwrap());
    assert!(r.checked > 500, "{} values", r.checked);
    // With highway-env's own parameters the accelerations differ: the file tests them.
    let mut other = doc.clone();
    other["params"]["distance_wanted"] = serde_json::json!(10.0);
    let d = replay_idm(&other)
        .unwrap()
        .divergence
        .expect("a divergence");
    assert_eq!(
        (d.location.as_str(), d.field.as_str()),
        ("params", "distance_wanted")
    );
}
