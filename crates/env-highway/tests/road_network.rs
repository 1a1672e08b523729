//! Replays the road-network golden files in data/golden (lanes of every kind and the
//! networks of highway-env's scenarios, recorded by `tools/record_road_network.py`), and
//! checks that the replay sees a changed answer.

use std::path::PathBuf;

use env_highway::network_golden::{recognises, replay};
use serde_json::Value;

fn files() -> Vec<(PathBuf, Value)> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../data/golden");
    let mut out = Vec::new();
    for entry in std::fs::read_dir(&dir).expect("data/golden exists") {
        let path = entry.unwrap().path();
        if path.extension().and_then(|e| e.to_str()) != Some("json") {
            continue;
        }
        let doc: Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
        if recognises(&doc) {
            out.push((path, doc));
        }
    }
    out.sort_by(|a, b| a.0.cmp(&b.0));
    out
}

#[test]
fn every_road_network_file_replays_without_divergence() {
    let files = files();
    assert!(!files.is_empty(), "no road-network golden file");
    for (path, doc) in &files {
        let r = replay(doc).unwrap();
        assert!(
            r.checked > 10_000,
            "{}: only {} values",
            path.display(),
            r.checked
        );
        assert!(
            r.divergence.is_none(),
            "{}: {}",
            path.display(),
            r.divergence.unwrap()
        );
    }
}

#[test]
fn a_changed_answer_is_a_divergence_naming_it() {
    let (_, mut doc) = files().remove(0);
    let heading = &mut doc["lanes"][7]["queries"][3]["heading_at"];
    *heading = serde_json::json!(heading.as_f64().unwrap() + 1e-3);
    let d = replay(&doc).unwrap().divergence.expect("a divergence");
    assert_eq!(
        (d.location.as_str(), d.field.as_str()),
        ("lane 7, query 3", "heading_at")
    );

    let (_, mut doc) = files().remove(0);
    let net = doc["networks"]
        .as_array_mut()
        .unwrap()
        .iter_mut()
        .find(|n| n["env"] == "roundabout-v0")
        .unwrap();
    net["queries"]["closest"][1]["index"][2] = serde_json::json!(7);
    let d = replay(&doc).unwrap().divergence.expect("a divergence");
    assert!(d.location.ends_with("(roundabout-v0), closest 1"), "{d}");
}
