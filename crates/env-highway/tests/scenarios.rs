//! The scenario envs replay every recorded highway-env scenario episode of
//! `data/golden/scenario_*.json` to the reference's numbers.

use std::path::PathBuf;

fn golden_files() -> Vec<PathBuf> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../data/golden");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .expect("data/golden exists")
        .map(|e| e.expect("a directory entry").path())
        .filter(|p| {
            p.file_name()
                .and_then(|n| n.to_str())
                .is_some_and(|n| n.starts_with("scenario_") && n.ends_with(".json"))
        })
        .collect();
    files.sort();
    files
}

#[test]
fn every_recorded_scenario_episode_replays_to_the_reference() {
    let files = golden_files();
    assert!(files.len() >= 4, "found only {files:?}");
    for file in files {
        let doc: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&file).unwrap()).unwrap();
        assert!(env_highway::scenarios::golden::recognises(&doc), "{file:?}");
        let replay = env_highway::scenarios::golden::replay(&doc)
            .unwrap_or_else(|e| panic!("{file:?}: {e}"));
        assert!(
            replay.divergence.is_none(),
            "{file:?}: {:?} after {} values",
            replay.divergence,
            replay.checked
        );
        assert!(replay.checked > 100, "{file:?}: {} values", replay.checked);
    }
}
