//! `evaluate`: fixed policies, highway configs, GIFs and saved agents, and bad input refused.

use std::path::Path;

use crate::support::*;
use serde_json::Value;

#[test]
fn evaluate_writes_the_summary_and_refuses_bad_input() {
    let dir = Scratch::new("eval").created();
    let path = dir.join("summary.json");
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

    for (args, message) in [
        (
            ["--env", "taxi", "--policy", "actions:1,9"],
            "action 9 does not exist in taxi: its actions are 0 to 5",
        ),
        (
            ["--env", "tax", "--policy", "random"],
            "possible values: taxi, cartpole, highway-v0, highway-fast-v0",
        ),
        (
            ["--env", "taxi", "--policy", "idle"],
            "not defined for taxi",
        ),
    ] {
        let bad = refusal(&runner().arg("evaluate").args(args).output().unwrap());
        assert!(bad.contains(message), "{bad}");
    }
}

#[test]
fn evaluate_runs_highway_with_a_config_and_names_a_bad_key() {
    let dir = Scratch::new("eval-highway");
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
    let bad = refusal(&bad);
    assert!(bad.contains("lanes_cont"), "{bad}");
}

/// The configs that once aborted the process on a failed allocation or hung it are
/// refused at once, with the key, the size they would need and the limit.
#[test]
fn configs_past_the_memory_and_work_budgets_are_refused_with_their_sizes() {
    let dir = Scratch::new("evaluate-limits").created();
    let config = dir.join("config.json");
    for (json, key, size) in [
        (
            r#"{"observation": {"type": "OccupancyGrid", "grid_step": [0.001, 0.001]}}"#,
            "observation.grid_step",
            "GiB",
        ),
        (
            r#"{"observation": {"type": "Kinematics", "vehicles_count": 1000000000000}}"#,
            "observation.vehicles_count",
            "TiB",
        ),
        (r#"{"vehicles_count": 100001}"#, "vehicles_count", "100,000"),
    ] {
        std::fs::write(&config, json).unwrap();
        let out = runner()
            .args([
                "evaluate",
                "--env",
                "highway-v0",
                "--policy",
                "idle",
                "--config",
            ])
            .arg(&config)
            .output()
            .unwrap();
        let stderr = refusal(&out);
        assert!(
            stderr.contains(key) && stderr.contains(size) && stderr.contains("limit"),
            "{json}: {stderr}"
        );
    }
}

#[test]
fn evaluate_draws_a_gif_of_a_highway_episode() {
    let dir = Scratch::new("gif");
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
fn evaluate_draws_every_frame_of_a_scenario_episode_into_a_gif() {
    let dir = Scratch::new("gif-scenario").created();
    let (gif, summary) = (dir.join("episode.gif"), dir.join("summary.json"));
    let out = runner()
        .args(["evaluate", "--env", "two-way-v0", "--policy", "idle"])
        .args(["--episodes", "1", "--seed", "0", "--gif"])
        .arg(&gif)
        .arg("--out")
        .arg(&summary)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(&std::fs::read(&gif).unwrap()[..6], b"GIF89a");
    // The GIF's episode is the evaluation's first: the reset frame and 15 per step.
    let length = read_json(&summary)["mean_length"].as_f64().unwrap() as usize;
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains(&format!("wrote {} frames", 1 + 15 * length)),
        "{stdout} ({length} steps)"
    );
}

#[test]
fn evaluate_plays_a_saved_agent_with_and_without_the_shield() {
    let out = Scratch::new("eval-agent").created();
    let agent = trained_highway().join("model_seed0");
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
        .arg(trained_highway())
        .output()
        .unwrap();
    assert_eq!(result.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&result.stderr).contains("loading the agent"));
}

/// The mean return of `actions:...` on highway-fast-v0 over `episodes` episodes from `seed`.
fn mean_return_of(policy: &str, episodes: u64, seed: u64, config: &Path) -> f64 {
    let out = runner()
        .args(["evaluate", "--env", "highway-fast-v0", "--policy", policy])
        .args([
            "--episodes",
            &episodes.to_string(),
            "--seed",
            &seed.to_string(),
        ])
        .arg("--config")
        .arg(config)
        .output()
        .unwrap();
    expect_code(&out, &[0]);
    let summary: Value = serde_json::from_slice(&out.stdout).unwrap();
    summary["mean_return"].as_f64().unwrap()
}

#[test]
fn an_action_sequence_restarts_every_episode() {
    let dir = Scratch::new("actions-restart").created();
    let config = dir.join("config.json");
    std::fs::write(&config, r#"{"duration": 8, "vehicles_count": 15}"#).unwrap();
    // Three times SLOWER, then IDLE: the second of two episodes must play what it plays alone.
    let policy = "actions:4,4,4,1";
    let (first, second) = (
        mean_return_of(policy, 1, 11, &config),
        mean_return_of(policy, 1, 12, &config),
    );
    let both = mean_return_of(policy, 2, 11, &config);
    assert!(
        (both - (first + second) / 2.0).abs() < 1e-9,
        "two episodes {both}, alone {first} and {second}"
    );
    // And that differs from IDLE from the start, so the sequence mattered.
    let idle = mean_return_of("actions:1", 1, 12, &config);
    assert!((idle - second).abs() > 1e-9, "{idle} {second}");
}

#[test]
fn evaluate_plays_every_scenario_id_with_the_planner_too_and_refuses_what_it_cannot_do_there() {
    let dir = Scratch::new("eval-scenarios").created();
    for (k, id) in env_highway_ids().iter().enumerate() {
        let path = dir.join(format!("{id}.json"));
        let out = runner()
            .args([
                "evaluate",
                "--env",
                id,
                "--policy",
                "idle",
                "--episodes",
                "6",
            ])
            .args(["--seed", &k.to_string(), "--out"])
            .arg(&path)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{id}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let summary = read_json(&path);
        assert_eq!(summary["env"], *id);
        assert_eq!(summary["episodes"], 6);
        let crash_rate = summary["crash_rate"].as_f64().unwrap();
        assert!((0.0..=1.0).contains(&crash_rate), "{id}: {crash_rate}");
        assert!(summary["mean_speed"].as_f64().unwrap() > 0.0, "{id}");
        let length = summary["mean_length"].as_f64().unwrap();
        assert!((1.0..=1000.0).contains(&length), "{id}: {length}");
    }
    // The planner searches on copies of a scenario env as on highway's.
    let path = dir.join("merge-planner.json");
    let out = runner()
        .args(["evaluate", "--env", "merge-v0", "--policy", "planner:20"])
        .args(["--episodes", "2", "--out"])
        .arg(&path)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let summary = read_json(&path);
    assert_eq!(summary["policy"], "planner:20");
    let per_decision = summary["planner_env_steps_per_decision"].as_f64().unwrap();
    assert!(0.0 < per_decision && per_decision <= 20.0, "{per_decision}");
    // The planner plays one vehicle: a config that controls two is refused.
    let two = dir.join("two-controlled.json");
    std::fs::write(&two, r#"{"controlled_vehicles": 2}"#).unwrap();
    let planner_of_two = refusal(
        &runner()
            .args([
                "evaluate",
                "--env",
                "intersection-v0",
                "--policy",
                "planner:20",
                "--config",
            ])
            .arg(&two)
            .output()
            .unwrap(),
    );
    assert!(
        planner_of_two.contains("the planner") && planner_of_two.contains("controlled_vehicles"),
        "{planner_of_two}"
    );
    // An action per vehicle is not what evaluate plays.
    let multi = refusal(
        &runner()
            .args([
                "evaluate",
                "--env",
                "intersection-multi-agent-v0",
                "--policy",
                "idle",
            ])
            .output()
            .unwrap(),
    );
    assert!(multi.contains("MultiAgentAction"), "{multi}");
    // On the highway too: the planner and the shield play one vehicle, evaluate one action.
    for (policy, shield) in [("planner:20", false), ("idle", true)] {
        let mut cmd = runner();
        cmd.args([
            "evaluate",
            "--env",
            "highway-v0",
            "--policy",
            policy,
            "--config",
        ])
        .arg(&two);
        if shield {
            cmd.arg("--shield");
        }
        let refused = refusal(&cmd.output().unwrap());
        let what = if shield { "the shield" } else { "the planner" };
        assert!(
            refused.contains(what) && refused.contains("controlled_vehicles"),
            "{refused}"
        );
    }
    let each = dir.join("each-acting.json");
    std::fs::write(
        &each,
        r#"{"controlled_vehicles": 2, "action": {"type": "MultiAgentAction",
            "action_config": {"type": "DiscreteMetaAction"}}}"#,
    )
    .unwrap();
    let multi = refusal(
        &runner()
            .args([
                "evaluate",
                "--env",
                "highway-v0",
                "--policy",
                "idle",
                "--config",
            ])
            .arg(&each)
            .output()
            .unwrap(),
    );
    assert!(multi.contains("MultiAgentAction"), "{multi}");
    let bad = refusal(
        &runner()
            .args([
                "evaluate",
                "--env",
                "roundabout-v0",
                "--policy",
                "actions:7",
            ])
            .args(["--episodes", "1"])
            .output()
            .unwrap(),
    );
    assert!(
        bad.contains("action 7 does not exist in roundabout-v0"),
        "{bad}"
    );
    let shield = refusal(
        &runner()
            .args([
                "evaluate",
                "--env",
                "u-turn-v0",
                "--policy",
                "idle",
                "--shield",
            ])
            .output()
            .unwrap(),
    );
    assert!(
        shield.contains("--shield") && shield.contains("u-turn-v0"),
        "{shield}"
    );
}

/// The scenario ids `evaluate --help` lists beside the highway's.
fn env_highway_ids() -> Vec<String> {
    let help = runner().args(["evaluate", "--help"]).output().unwrap();
    let text = String::from_utf8_lossy(&help.stdout).to_string();
    let ids: Vec<String> = [
        "merge-v0",
        "roundabout-v0",
        "exit-v0",
        "two-way-v0",
        "u-turn-v1",
        "intersection-v2",
    ]
    .iter()
    .filter(|id| text.contains(*id))
    .map(|id| id.to_string())
    .collect();
    assert_eq!(ids.len(), 6, "{text}");
    ids
}
