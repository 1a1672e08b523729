//! `golden`: every file in `data/golden/` replays, and a tampered or unknown file is reported.

use crate::support::*;
use serde_json::Value;
use std::path::PathBuf;

#[test]
fn golden_replay_passes_on_every_file_in_data_golden() {
    let dir = workspace().join("data/golden");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .collect();
    files.sort();
    assert!(!files.is_empty());
    let emit = Scratch::new("emit");
    let out = runner()
        .arg("golden")
        .args(&files)
        .arg("--emit")
        .arg(&emit)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}");
    assert!(
        stdout
            .trim_end()
            .ends_with(&format!("{} passed, 0 failed", files.len())),
        "{stdout}"
    );
    for file in &files {
        let emitted = read_json(&emit.join(file.file_name().unwrap()));
        let original = read_json(file);
        let keys = |v: &Value| v.as_object().unwrap().keys().cloned().collect::<Vec<_>>();
        assert_eq!(keys(&emitted), keys(&original), "{}", file.display());
    }
}

#[test]
fn golden_replay_reports_a_tampered_file() {
    let original = read_json(&workspace().join("data/golden/taxi_v3_table.json"));
    let mut tampered = original.clone();
    tampered["transitions"][328][1][0] = Value::from(999);
    let dir = Scratch::new("tampered");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("taxi.json");
    std::fs::write(&path, serde_json::to_string(&tampered).unwrap()).unwrap();
    std::fs::write(dir.join("junk.json"), "{\"hello\": 1}").unwrap();
    let out = runner()
        .arg("golden")
        .arg(&path)
        .arg(dir.join("junk.json"))
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(1), "{stdout}");
    assert!(
        stdout.contains("FAILED") && stdout.contains("328"),
        "{stdout}"
    );
    assert!(
        stdout.contains("not a golden file of a known kind"),
        "{stdout}"
    );
    assert!(
        stdout.trim_end().ends_with("0 passed, 2 failed"),
        "{stdout}"
    );
}
