//! Replays every highway golden trace in data/golden against the Rust environment.

use std::path::PathBuf;

use env_highway::golden::{recognises, replay};
use serde_json::Value;

fn golden_files() -> Vec<(PathBuf, Value)> {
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
fn every_highway_golden_trace_replays_without_divergence() {
    let files = golden_files();
    assert!(
        files.len() >= 8,
        "found only {} highway traces",
        files.len()
    );
    let mut failures = Vec::new();
    for (path, doc) in &files {
        let r = replay(doc).unwrap();
        assert!(
            r.checked > 100,
            "{}: only {} values checked",
            path.display(),
            r.checked
        );
        if let Some(d) = r.divergence {
            failures.push(format!("{}: {d}", path.display()));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
