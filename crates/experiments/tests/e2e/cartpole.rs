//! `reproduce cartpole`: the smoke run, `--set`, and the same curve for the same seed.

use crate::support::*;

#[test]
fn cartpole_smoke_run_trains_and_writes_the_run_folder() {
    let out = Scratch::new("cartpole");
    let result = runner()
        .args([
            "reproduce",
            "cartpole",
            "--episodes",
            "12",
            "--eval-episodes",
            "3",
        ])
        .args(["--set", "learning_starts=100", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&result.stdout);
    // Twelve episodes cannot solve CartPole: the run reports a failed check (exit 1), not an error.
    assert_eq!(
        result.status.code(),
        Some(1),
        "{stdout}\n{}",
        String::from_utf8_lossy(&result.stderr)
    );
    let summary = read_json(&out.join("summary.json"));
    assert_eq!(summary["experiment"], "cartpole");
    assert_eq!(summary["passed"], false);
    let m = &summary["metrics"];
    assert_eq!(m["train_episodes"], 12);
    assert_eq!(m["eval_episodes"], 3);
    let steps = m["train_steps"].as_u64().unwrap();
    let updates = m["train_updates"].as_u64().unwrap();
    assert_eq!(
        updates,
        steps - 100,
        "one update per step after learning_starts"
    );
    assert!(m["updates_per_second"].as_f64().unwrap() > 0.0);
    assert!(m["eval_mean_return"].as_f64().unwrap() >= 8.0);
    let lines = std::fs::read_to_string(out.join("metrics.jsonl")).unwrap();
    assert_eq!(lines.lines().count(), 12);
    let config = read_json(&out.join("config.json"));
    assert_eq!(config["dqn"]["learning_starts"], 100);
    assert_eq!(
        config["dqn"]["hidden_layers"],
        serde_json::json!([512, 256, 64])
    );
    assert!(out.join("model/model.safetensors").exists() && out.join("model/config.json").exists());
    assert!(
        std::fs::read_to_string(out.join("reward_curve.svg"))
            .unwrap()
            .starts_with("<svg")
    );
}

#[test]
fn a_bad_override_names_the_key() {
    let out = runner()
        .args(["reproduce", "cartpole", "--set", "batchsize=3"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("unknown config key `batchsize`") && err.contains("batch_size"),
        "{err}"
    );
    let out = runner()
        .args(["reproduce", "cartpole", "--set", "batch_size=0"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("batch_size"));
}

#[test]
fn same_seed_same_cartpole_curve() {
    let run = |name: &str| {
        let out = Scratch::new(name);
        runner()
            .args([
                "reproduce",
                "cartpole",
                "--episodes",
                "6",
                "--eval-episodes",
                "1",
                "--seed",
                "3",
            ])
            .args([
                "--set",
                "learning_starts=64",
                "--set",
                "hidden_layers=[32,16]",
                "--out",
            ])
            .arg(&out)
            .output()
            .unwrap();
        std::fs::read_to_string(out.join("metrics.jsonl")).unwrap()
    };
    let first = run("cp-seed-a");
    assert_eq!(first.lines().count(), 6);
    assert_eq!(first, run("cp-seed-b"));
}
