//! End-to-end tests of the experiment runner, from the workspace's top-level `tests/` folder:
//! short smoke versions of each experiment, the golden replay over `data/golden/`, and the
//! runner's answers to bad input.

use std::path::{Path, PathBuf};
use std::process::Command;

use serde_json::Value;

fn runner() -> Command {
    Command::new(env!("CARGO_BIN_EXE_experiments"))
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("rl-e2e-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn read_json(path: &Path) -> Value {
    let text =
        std::fs::read_to_string(path).unwrap_or_else(|e| panic!("reading {}: {e}", path.display()));
    serde_json::from_str(&text).unwrap()
}

#[test]
fn taxi_smoke_run_writes_the_run_folder_and_passes() {
    let out = scratch("taxi");
    let status = runner()
        .args([
            "reproduce",
            "taxi",
            "--episodes",
            "2500",
            "--eval-episodes",
            "30",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&status.stdout);
    assert!(
        status.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&status.stderr)
    );
    assert!(
        stdout.contains("Table 1.2") && stdout.contains("Table 1.3"),
        "{stdout}"
    );

    let summary = read_json(&out.join("summary.json"));
    assert_eq!(summary["experiment"], "taxi");
    assert_eq!(summary["passed"], true);
    assert_eq!(summary["episodes_trained"], 2500);
    let m = &summary["metrics"];
    for agent in ["q_agent", "random_agent"] {
        for key in [
            "penalties_per_episode",
            "timesteps_per_trip",
            "rewards_per_move",
        ] {
            assert!(m[agent][key].is_f64(), "{agent}.{key} missing");
        }
    }
    assert_eq!(m["q_values_state_328"].as_array().unwrap().len(), 6);
    assert_eq!(m["optimal_q_values_state_328"].as_array().unwrap().len(), 6);
    // The exact optimum of state 328 for gamma 0.95 (REFERENCE.md): north is worth 5.21.
    assert!((m["optimal_q_values_state_328"][1].as_f64().unwrap() - 5.21).abs() < 0.005);
    assert!(m["train_steps_per_second"].as_f64().unwrap() > 0.0);
    assert!(
        summary["checks"]
            .as_array()
            .unwrap()
            .iter()
            .all(|c| c["ok"] == true)
    );

    let lines = std::fs::read_to_string(out.join("metrics.jsonl")).unwrap();
    assert_eq!(lines.lines().count(), 25, "one line per 100 episodes");
    let table = read_json(&out.join("q_table.json"));
    assert_eq!(table["num_states"], 500);
    assert!(
        std::fs::read_to_string(out.join("reward_curve.svg"))
            .unwrap()
            .starts_with("<svg")
    );
    assert_eq!(
        read_json(&out.join("config.json"))["q_learning"]["gamma"],
        0.95
    );
}

#[test]
fn same_seed_same_taxi_run() {
    let run = |name: &str| {
        let out = scratch(name);
        let status = runner()
            .args([
                "reproduce",
                "taxi",
                "--episodes",
                "300",
                "--eval-episodes",
                "5",
                "--seed",
                "9",
                "--out",
            ])
            .arg(&out)
            .output()
            .unwrap();
        // 300 episodes are too few for the checks; only the sameness matters here.
        assert!(status.status.code().is_some());
        (
            std::fs::read_to_string(out.join("metrics.jsonl")).unwrap(),
            std::fs::read_to_string(out.join("q_table.json")).unwrap(),
            read_json(&out.join("summary.json"))["metrics"].clone(),
        )
    };
    let (first, table, metrics) = run("seed-a");
    let (second, second_table, _) = run("seed-b");
    assert_eq!((&first, &table), (&second, &second_table));
    // Value stability: seed 9 pins these numbers, so a change in results is a visible decision.
    let last: Value = serde_json::from_str(first.lines().last().unwrap()).unwrap();
    assert_eq!(last["episode"], 300);
    assert_eq!(last["steps"], 540_856);
    let q = metrics["q_values_state_328"][1].as_f64().unwrap();
    assert!((q - (-0.4942236856674079)).abs() < 1e-12, "{q}");
    assert_eq!(metrics["random_agent"]["timesteps_per_trip"], 1870.2);
}

#[test]
fn unknown_experiment_lists_the_known_ones() {
    let out = runner().args(["reproduce", "taxy"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("unknown experiment `taxy`") && err.contains("taxi"),
        "{err}"
    );
}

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
    let emit = scratch("emit");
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
    let dir = scratch("tampered");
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

#[test]
fn evaluate_writes_the_summary_and_refuses_bad_input() {
    let path = scratch("eval").with_extension("json");
    let out = runner()
        .args([
            "evaluate",
            "--env",
            "taxi",
            "--policy",
            "random",
            "--episodes",
            "20",
            "--seed",
            "5",
            "--out",
        ])
        .arg(&path)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let summary = read_json(&path);
    assert_eq!(summary["episodes"], 20);
    // gym.make's 200-step limit: random trips are mostly cut there.
    let length = summary["mean_length"].as_f64().unwrap();
    assert!(length > 100.0 && length <= 200.0, "{length}");
    for key in ["mean_return", "std_return", "steps_per_second"] {
        assert!(summary[key].is_f64(), "{key}");
    }

    let bad = runner()
        .args(["evaluate", "--env", "taxi", "--policy", "actions:1,9"])
        .output()
        .unwrap();
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("invalid action 9"));
    let bad = runner()
        .args(["evaluate", "--env", "tax", "--policy", "random"])
        .output()
        .unwrap();
    assert!(String::from_utf8_lossy(&bad.stderr).contains("the envs are: taxi"));
    let bad = runner()
        .args(["evaluate", "--env", "taxi", "--policy", "idle"])
        .output()
        .unwrap();
    assert!(String::from_utf8_lossy(&bad.stderr).contains("not defined for taxi"));
}

#[test]
fn evaluate_runs_highway_with_a_config_and_names_a_bad_key() {
    let dir = scratch("eval-highway");
    std::fs::create_dir_all(&dir).unwrap();
    let config = dir.join("config.json");
    std::fs::write(
        &config,
        r#"{"lanes_count": 3, "vehicles_count": 10, "duration": 5}"#,
    )
    .unwrap();
    let out = runner()
        .args([
            "evaluate",
            "--env",
            "highway-fast-v0",
            "--policy",
            "idle",
            "--episodes",
            "3",
            "--config",
        ])
        .arg(&config)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let summary: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(summary["episodes"], 3);
    let crash_rate = summary["crash_rate"].as_f64().unwrap();
    assert!((0.0..=1.0).contains(&crash_rate));
    // IDLE at 25 m/s: the mean speed stays near the ego's start speed.
    let speed = summary["mean_speed"].as_f64().unwrap();
    assert!((15.0..=30.0).contains(&speed), "{speed}");
    // 5 s at 1 policy step per second, unless it crashed first.
    assert!(summary["mean_length"].as_f64().unwrap() <= 5.0);

    std::fs::write(&config, r#"{"lanes_cont": 3}"#).unwrap();
    let bad = runner()
        .args([
            "evaluate",
            "--env",
            "highway-v0",
            "--policy",
            "random",
            "--config",
        ])
        .arg(&config)
        .output()
        .unwrap();
    assert_eq!(bad.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&bad.stderr).contains("lanes_cont"),
        "{}",
        String::from_utf8_lossy(&bad.stderr)
    );
}

#[test]
fn cartpole_smoke_run_trains_and_writes_the_run_folder() {
    let out = scratch("cartpole");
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
        let out = scratch(name);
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

#[test]
fn evaluate_draws_a_gif_of_a_highway_episode() {
    let dir = scratch("gif");
    std::fs::create_dir_all(&dir).unwrap();
    let config = dir.join("config.json");
    std::fs::write(&config, r#"{"duration": 3, "vehicles_count": 10}"#).unwrap();
    let gif = dir.join("episode.gif");
    let out = runner()
        .args([
            "evaluate",
            "--env",
            "highway-fast-v0",
            "--policy",
            "actions:3,1,0",
            "--episodes",
            "1",
        ])
        .arg("--config")
        .arg(&config)
        .arg("--gif")
        .arg(&gif)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let bytes = std::fs::read(&gif).unwrap();
    assert_eq!(&bytes[..6], b"GIF89a");
    // A 3 s episode at 5 frames per second: the start frame plus up to 15 more.
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("wrote 16 frames") || stdout.contains("frames"),
        "{stdout}"
    );
}

#[test]
fn highway_smoke_run_trains_every_seed_and_writes_the_summary() {
    let out = scratch("highway");
    let result = runner()
        .args([
            "reproduce",
            "highway-ddqn",
            "--steps",
            "1200",
            "--seeds",
            "2",
            "--eval-episodes",
            "2",
        ])
        .args(["--set", "learning_starts=200", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&result.stdout);
    // Too short to learn: the checks may fail (exit 1), but the run itself must not error (exit 2).
    assert!(
        matches!(result.status.code(), Some(0 | 1)),
        "{stdout}\n{}",
        String::from_utf8_lossy(&result.stderr)
    );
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
        let entry = experiments::report::lookup(m, key).unwrap_or_else(|| panic!("{key} missing"));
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
    let out = scratch("highway-all");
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
    let whole = scratch("resume-whole");
    let parts = scratch("resume-parts");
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

#[test]
fn evaluate_plays_a_saved_agent_with_and_without_the_shield() {
    let out = scratch("eval-agent");
    let trained = runner()
        .args([
            "reproduce",
            "highway-ddqn",
            "--steps",
            "600",
            "--seeds",
            "1",
        ])
        .args([
            "--eval-episodes",
            "1",
            "--set",
            "learning_starts=100",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert!(matches!(trained.status.code(), Some(0 | 1)), "{trained:?}");
    let agent = out.join("model_seed0");
    for shield in [false, true] {
        let summary_path = out.join(format!("eval-{shield}.json"));
        let mut cmd = runner();
        cmd.args([
            "evaluate",
            "--env",
            "highway-v0",
            "--episodes",
            "3",
            "--agent",
        ])
        .arg(&agent)
        .arg("--out")
        .arg(&summary_path);
        if shield {
            cmd.arg("--shield");
        }
        let result = cmd.output().unwrap();
        assert!(result.status.success(), "{result:?}");
        let summary = read_json(&summary_path);
        assert_eq!(summary["episodes"], 3);
        assert!(summary["policy"].as_str().unwrap().starts_with("agent:"));
        assert_eq!(summary["shield_intervention_rate"].is_f64(), shield);
        assert!(summary["mean_speed"].as_f64().unwrap() > 10.0);
    }
    // An agent whose inputs do not fit the env's observation is refused with the reason.
    let config = out.join("grid.json");
    std::fs::write(
        &config,
        r#"{"observation": {"type": "Kinematics", "vehicles_count": 7}}"#,
    )
    .unwrap();
    let result = runner()
        .args(["evaluate", "--env", "highway-v0", "--agent"])
        .arg(&agent)
        .arg("--config")
        .arg(&config)
        .output()
        .unwrap();
    assert_eq!(result.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&result.stderr);
    assert!(
        stderr.contains("takes 25 inputs") && stderr.contains("35"),
        "{stderr}"
    );
    // A folder that holds no agent is refused too.
    let result = runner()
        .args(["evaluate", "--env", "highway-v0", "--agent"])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(result.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&result.stderr).contains("loading the agent"));
}

#[test]
fn highway_runs_write_tensorboard_event_files() {
    let out = scratch("tensorboard");
    let result = runner()
        .args([
            "reproduce",
            "highway-reward",
            "--steps",
            "500",
            "--seeds",
            "1",
        ])
        .args([
            "--eval-episodes",
            "1",
            "--set",
            "learning_starts=100",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert!(matches!(result.status.code(), Some(0 | 1)), "{result:?}");
    let files: Vec<PathBuf> = std::fs::read_dir(out.join("tensorboard"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    assert_eq!(files.len(), 1, "{files:?}");
    let scalars = experiments::tensorboard::read_scalars(&files[0]).unwrap();
    let lines = std::fs::read_to_string(out.join("metrics.jsonl")).unwrap();
    let returns: Vec<f64> = lines
        .lines()
        .map(|l| {
            serde_json::from_str::<Value>(l).unwrap()["return"]
                .as_f64()
                .unwrap()
        })
        .collect();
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
        let out = scratch(&format!("shield-train{mode}"));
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
