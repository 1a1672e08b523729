//! Replays every stored fuzz input on stable: the seed corpus and each input a fuzzer
//! found a defect with, so that the test suite keeps those defects fixed without nightly.

use std::path::{Path, PathBuf};

fn inputs(folder: &str, target: &str) -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../fuzz")
        .join(folder)
        .join(target);
    let Ok(entries) = std::fs::read_dir(&dir) else {
        return Vec::new();
    };
    let mut files: Vec<PathBuf> = entries.map(|e| e.unwrap().path()).collect();
    files.sort();
    files
}

fn replay(folder: &str) -> usize {
    let mut count = 0;
    for target in fuzz_harness::TARGETS {
        for path in inputs(folder, target.name) {
            let data = std::fs::read(&path).unwrap();
            let outcome = std::panic::catch_unwind(|| (target.run)(&data));
            assert!(
                outcome.is_ok(),
                "{} fails on {}",
                target.name,
                path.display()
            );
            count += 1;
        }
    }
    count
}

#[test]
fn every_target_has_seeds_and_passes_them() {
    for target in fuzz_harness::TARGETS {
        assert!(
            !inputs("seeds", target.name).is_empty(),
            "no seeds for `{}`: run `cargo run -p fuzz-harness --example write_seeds`",
            target.name
        );
    }
    replay("seeds");
}

#[test]
fn every_input_a_fuzzer_found_a_defect_with_stays_fixed() {
    replay("regressions");
}

#[test]
fn every_target_has_a_fuzz_target_file() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fuzz/fuzz_targets");
    for target in fuzz_harness::TARGETS {
        let file = dir.join(format!("{}.rs", target.name));
        let text = std::fs::read_to_string(&file).unwrap_or_default();
        assert!(
            text.contains(&format!("fuzz_harness::run(\"{}\", data)", target.name)),
            "{} does not run the `{}` body",
            file.display(),
            target.name
        );
    }
}
