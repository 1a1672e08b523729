//! The learners' results on record: runs against the summaries committed in `data/reference/`.
//!
//! Each reference file holds the command that made it and its `summary.json` without the
//! timings (`runner::report::without_timings`). A fresh run of the command must give that
//! summary exactly, every float to the last bit, on any x86-64 machine: the envs are
//! scalar `f64` and the learners' kernels sum in one order whatever the CPU's vector
//! width (ARCHITECTURE.md, "What reproduces where"). The short runs are checked here; the
//! full ones (`reproduce cartpole` and `reproduce highway-dqn`, minutes) with
//! `cargo test -p experiments --test e2e -- --ignored full_runs`. A change that is meant
//! to move the numbers rewrites the files with `RL_DRIVING_BLESS=1` and says why in its
//! commit.

use crate::support::*;
use serde_json::{Value, json};

/// A reference: its file in `data/reference/` and the arguments of its run.
struct Reference {
    name: &'static str,
    args: &'static [&'static str],
}

const SHORT: [Reference; 2] = [
    Reference {
        name: "cartpole-short",
        args: &[
            "reproduce",
            "cartpole",
            "--episodes",
            "15",
            "--eval-episodes",
            "3",
            "--set",
            "learning_starts=100",
        ],
    },
    Reference {
        name: "highway-dqn-short",
        args: &[
            "reproduce",
            "highway-dqn",
            "--steps",
            "3000",
            "--seeds",
            "2",
            "--eval-episodes",
            "3",
        ],
    },
];

const FULL: [Reference; 2] = [
    Reference {
        name: "cartpole",
        args: &["reproduce", "cartpole", "--seed", "0"],
    },
    Reference {
        name: "highway-dqn",
        args: &["reproduce", "highway-dqn", "--seed", "0"],
    },
];

/// Runs `reference`'s command and compares its summary with the committed one (or,
/// with `RL_DRIVING_BLESS=1`, writes it).
fn check(reference: &Reference) {
    let out = Scratch::new(reference.name);
    let result = runner()
        .args(reference.args)
        .arg("--out")
        .arg(&*out)
        .output()
        .unwrap();
    // A run whose checks fail (the short ones cannot solve anything) still exits 0 or 1.
    expect_code(&result, &[0, 1]);
    let summary = runner::report::without_timings(&read_json(&out.join("summary.json")));
    let command = format!("cargo xtask {}", reference.args.join(" "));
    let file = workspace()
        .join("data/reference")
        .join(format!("{}.summary.json", reference.name));
    if std::env::var_os("RL_DRIVING_BLESS").is_some() {
        let record = json!({"command": command, "summary": summary});
        let text = serde_json::to_string_pretty(&record).unwrap() + "\n";
        std::fs::write(&file, text).unwrap();
        return;
    }
    let record = read_json(&file);
    assert_eq!(record["command"], Value::from(command.clone()), "{file:?}");
    let differ = runner::report::differences(&record["summary"], &summary);
    assert!(
        differ.is_empty(),
        "`{command}` no longer gives {file:?}: {} values differ, first {:?}.\n\
         If the change is meant, rewrite the file with RL_DRIVING_BLESS=1 and say why.",
        differ.len(),
        &differ[..differ.len().min(8)]
    );
}

#[test]
fn short_runs_give_the_committed_summaries_to_the_last_bit() {
    for reference in &SHORT {
        check(reference);
    }
}

#[test]
#[ignore = "minutes: the full cartpole and highway-dqn runs"]
fn full_runs_give_the_committed_summaries_to_the_last_bit() {
    for reference in &FULL {
        check(reference);
    }
}

#[test]
fn an_unknown_kernel_is_refused_by_name() {
    let out = Scratch::new("kernel");
    for (value, says) in [
        (
            "sse4",
            "RL_DRIVING_KERNEL=\"sse4\": allowed values are auto, avx512, avx2, portable",
        ),
        ("avx1024", "allowed values are auto, avx512, avx2, portable"),
    ] {
        let result = runner()
            .args(["reproduce", "cartpole", "--episodes", "2", "--out"])
            .arg(&*out)
            .env("RL_DRIVING_KERNEL", value)
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&result.stderr);
        assert_eq!(result.status.code(), Some(2), "{stderr}");
        assert!(stderr.contains(says), "{value}: {stderr}");
    }
}
