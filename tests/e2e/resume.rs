//! Checkpoints: an interrupted highway run resumes to exactly the uninterrupted result.

use crate::support::*;
use std::path::Path;

fn highway_short(out: &Path, extra: &[&str]) -> std::process::Output {
    runner()
        .args([
            "reproduce",
            "highway-ddqn",
            "--steps",
            "2400",
            "--seeds",
            "2",
            "--eval-episodes",
            "2",
            "--checkpoint-every",
            "600",
            "--validate-every",
            "500",
        ])
        .args(["--set", "learning_starts=200", "--out"])
        .arg(out)
        .args(extra)
        .output()
        .unwrap()
}

#[test]
fn an_interrupted_highway_run_resumes_to_exactly_the_uninterrupted_result() {
    let whole = Scratch::new("resume-whole");
    let parts = Scratch::new("resume-parts");
    let done = highway_short(&whole, &[]);
    assert!(matches!(done.status.code(), Some(0 | 1)), "{done:?}");

    let stopped = highway_short(&parts, &["--stop-after", "1000"]);
    assert_eq!(stopped.status.code(), Some(2), "{stopped:?}");
    let stderr = String::from_utf8_lossy(&stopped.stderr);
    assert!(stderr.contains("--resume"), "{stderr}");
    assert!(!parts.join("summary.json").exists());
    let trainer = read_json(&parts.join("checkpoints/seed0/trainer.json"));
    let t = trainer["t"].as_u64().unwrap();
    assert!((1000..2400).contains(&t), "stopped at step {t}");

    // Resuming against another budget is refused, with the reason.
    let other = runner()
        .args([
            "reproduce",
            "highway-ddqn",
            "--steps",
            "3000",
            "--seeds",
            "2",
        ])
        .args(["--checkpoint-every", "600", "--resume", "--out"])
        .arg(&parts)
        .output()
        .unwrap();
    assert_eq!(other.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&other.stderr);
    assert!(
        stderr.contains("of another run") && stderr.contains("step budget"),
        "{stderr}"
    );

    let resumed = highway_short(&parts, &["--resume"]);
    assert_eq!(resumed.status.code(), done.status.code(), "{resumed:?}");
    assert!(String::from_utf8_lossy(&resumed.stdout).contains("resumed from checkpoints"));
    for file in [
        "metrics.jsonl",
        "model_seed0/model.safetensors",
        "model_seed1/model.safetensors",
    ] {
        assert!(
            std::fs::read(whole.join(file)).unwrap() == std::fs::read(parts.join(file)).unwrap(),
            "{file} differs after resuming"
        );
    }
    let (a, b) = (
        read_json(&whole.join("summary.json")),
        read_json(&parts.join("summary.json")),
    );
    for key in [
        "eval",
        "eval_shielded",
        "eval_default_reward",
        "mean_curve",
        "validations",
        "selected_steps",
    ] {
        assert_eq!(a["metrics"][key], b["metrics"][key], "{key}");
    }
    // Validated every 500 steps, at episode ends: about five times per seed, and each
    // seed is evaluated with the network of its best validation.
    let validations = a["metrics"]["validations"].as_array().unwrap();
    assert_eq!(validations.len(), 2);
    for (seed, v) in validations.iter().enumerate() {
        let v = v.as_array().unwrap();
        assert!((4..=5).contains(&v.len()), "{v:?}");
        let best = v
            .iter()
            .max_by(|x, y| x[1].as_f64().unwrap().total_cmp(&y[1].as_f64().unwrap()))
            .unwrap();
        assert_eq!(a["metrics"]["selected_steps"][seed], best[0]);
    }
}
