//! The highway runs: the smoke run, `reproduce highway`, TensorBoard files, the shield in training.

use crate::support::*;
use serde_json::Value;
use std::path::PathBuf;

#[test]
fn highway_smoke_run_trains_every_seed_and_writes_the_summary() {
    let out = trained_highway();
    let summary = read_json(&out.join("summary.json"));
    assert_eq!(summary["experiment"], "highway-ddqn");
    let m = &summary["metrics"];
    assert_eq!(m["train_steps"], 1200);
    assert_eq!(m["seeds"], serde_json::json!([0, 1]));
    for key in [
        "eval",
        "eval_shielded",
        "eval_default_reward",
        "eval_configs.study_appendix_iii_2",
        "baselines.random",
        "baselines.idle",
    ] {
        let entry = runner::report::lookup(m, key).unwrap_or_else(|| panic!("{key} missing"));
        assert_eq!(entry["episodes"], 4, "{key}");
        for field in [
            "mean_return",
            "std_return",
            "crash_rate",
            "mean_speed",
            "mean_length",
        ] {
            assert!(entry[field].is_f64(), "{key}.{field}");
        }
    }
    let per_seed = m["eval_per_seed"].as_array().unwrap();
    assert_eq!(per_seed.len(), 2);
    assert!(per_seed.iter().all(|e| e["episodes"] == 2));
    let table = std::fs::read_to_string(out.join("per_seed.md")).unwrap();
    for (seed, e) in per_seed.iter().enumerate() {
        let row = format!(
            "| {seed} | last | 2 | {:.2} | {:.3} |",
            e["mean_return"].as_f64().unwrap(),
            e["crash_rate"].as_f64().unwrap()
        );
        assert!(table.contains(&row), "{row} in\n{table}");
    }
    let lines = std::fs::read_to_string(out.join("metrics.jsonl")).unwrap();
    assert!(
        lines.lines().count() >= 2,
        "at least one training episode per seed"
    );
    assert!(
        out.join("model_seed0/model.safetensors").exists()
            && out.join("model_seed1/config.json").exists()
    );
    assert!(
        std::fs::read_to_string(out.join("reward_curve.svg"))
            .unwrap()
            .starts_with("<svg")
    );
    assert_eq!(read_json(&out.join("config.json"))["dqn"]["double_q"], true);
}

#[test]
fn highway_all_runs_the_three_and_draws_one_figure() {
    let out = Scratch::new("highway-all");
    let result = runner()
        .args([
            "reproduce",
            "highway",
            "--steps",
            "1100",
            "--seeds",
            "1",
            "--eval-episodes",
            "1",
        ])
        .args(["--set", "learning_starts=100", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&result.stdout);
    assert!(
        matches!(result.status.code(), Some(0 | 1)),
        "{stdout}\n{}",
        String::from_utf8_lossy(&result.stderr)
    );
    let summary = read_json(&out.join("summary.json"));
    assert_eq!(summary["experiment"], "highway");
    for run in ["highway-dqn", "highway-ddqn", "highway-reward"] {
        assert_eq!(summary["metrics"][run]["train_steps"], 1100, "{run}");
        assert!(out.join(run).join("summary.json").exists(), "{run}");
        assert!(
            summary["checks"]
                .as_array()
                .unwrap()
                .iter()
                .any(|c| c["name"].as_str().unwrap().starts_with(run))
        );
    }
    let table = std::fs::read_to_string(out.join("table.md")).unwrap();
    assert_eq!(table.lines().count(), 5, "{table}");
    let figure = std::fs::read_to_string(out.join("reward_curves.svg")).unwrap();
    assert!(figure.contains("highway-ddqn") && figure.contains("highway-reward"));
}

#[test]
fn highway_runs_write_tensorboard_event_files() {
    let out = trained_highway();
    let files: Vec<PathBuf> = std::fs::read_dir(out.join("tensorboard"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    assert_eq!(files.len(), 1, "{files:?}");
    let scalars = runner::tensorboard::read_scalars(&files[0]).unwrap();
    let lines = std::fs::read_to_string(out.join("metrics.jsonl")).unwrap();
    let returns: Vec<f64> = lines
        .lines()
        .map(|l| serde_json::from_str::<Value>(l).unwrap())
        .filter(|line| line["seed"] == 0)
        .map(|line| line["return"].as_f64().unwrap())
        .collect();
    assert!(!returns.is_empty());
    let logged: Vec<f32> = scalars
        .iter()
        .filter(|s| s.0 == "seed0/episode_return")
        .map(|s| s.2)
        .collect();
    assert_eq!(logged.len(), returns.len());
    assert!(
        logged
            .iter()
            .zip(&returns)
            .all(|(a, b)| (f64::from(*a) - b).abs() < 1e-4)
    );
}

#[test]
fn shielded_training_executes_the_shields_actions_and_the_teacher_does_not() {
    let crash_share = |mode: &str| {
        let out = Scratch::new(&format!("shield-train{mode}"));
        let result = runner()
            .args([
                "reproduce",
                "highway-ddqn",
                "--steps",
                "800",
                "--seeds",
                "1",
            ])
            .args([
                "--eval-episodes",
                "1",
                "--checkpoint-every",
                "0",
                mode,
                "0",
                "--out",
            ])
            .arg(&out)
            .output()
            .unwrap();
        assert!(matches!(result.status.code(), Some(0 | 1)), "{result:?}");
        let config = read_json(&out.join("config.json"));
        assert_eq!(
            config["shield_training"]["guard"],
            mode == "--shielded-training"
        );
        let lines = std::fs::read_to_string(out.join("metrics.jsonl")).unwrap();
        let episodes: Vec<Value> = lines
            .lines()
            .map(|l| serde_json::from_str(l).unwrap())
            .collect();
        let crashes = episodes.iter().filter(|e| e["crashed"] == true).count();
        crashes as f64 / episodes.len() as f64
    };
    // Under epsilon near 1 the agent acts almost at random: about 95% of random
    // episodes crash; behind the shield few do; the teacher changes no action.
    let guarded = crash_share("--shielded-training");
    let taught = crash_share("--shield-teacher");
    assert!(
        guarded < 0.3,
        "guarded training crashed in {guarded:.2} of episodes"
    );
    assert!(
        taught > 0.7,
        "teacher-only training crashed in {taught:.2} of episodes"
    );
}

#[test]
fn the_random_baseline_samples_the_env_s_own_actions() {
    // Without lane changes the env has 3 actions (IDLE, FASTER, SLOWER); a baseline drawing
    // from 5 would step an action that does not exist.
    let out = Scratch::new("three-actions");
    let result = runner()
        .args([
            "reproduce",
            "highway-reward",
            "--steps",
            "150",
            "--seeds",
            "1",
            "--eval-episodes",
            "2",
            "--checkpoint-every",
            "0",
        ])
        .args([
            "--env-set",
            r#"action={"type": "DiscreteMetaAction", "lateral": false}"#,
            "--set",
            "learning_starts=50",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    expect_code(&result, &[0, 1]);
    let summary = read_json(&out.join("summary.json"));
    assert_eq!(summary["metrics"]["baselines"]["random"]["episodes"], 2);
}

#[test]
fn a_dqn_run_refuses_several_controlled_vehicles_before_training() {
    let out = Scratch::new("two-controlled");
    let output = runner()
        .args(["reproduce", "highway-dqn", "--steps", "150", "--seeds", "1"])
        .args(["--env-set", "controlled_vehicles=2", "--out"])
        .arg(out.path())
        .output()
        .unwrap();
    let err = refusal(&output);
    assert!(
        err.contains("a highway DQN run") && err.contains("controlled_vehicles"),
        "{err}"
    );
}

#[test]
fn highway_best_refuses_the_dqn_only_options_with_the_reason() {
    let out = Scratch::new("best-refusals");
    // `--resume` it takes: it checkpoints after every round (`resume.rs`).
    for (extra, says) in [
        (&["--stop-after", "10"][..], "--stop-after"),
        (&["--shield-teacher", "0"][..], "--shield-teacher"),
        (&["--validate-every", "100"][..], "--validate-every"),
    ] {
        let output = runner()
            .args(["reproduce", "highway-best", "--out"])
            .arg(out.path())
            .args(extra)
            .output()
            .unwrap();
        let err = refusal(&output);
        assert!(
            err.contains(says) && err.contains("highway-best"),
            "{extra:?}: {err}"
        );
        assert!(
            !out.path().exists(),
            "{extra:?}: nothing is written before the refusal"
        );
    }
}
