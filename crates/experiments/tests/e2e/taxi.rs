//! `reproduce taxi`: the smoke run's folder and checks, and the same numbers for the same seed.

use crate::support::*;
use serde_json::Value;

#[test]
fn taxi_smoke_run_writes_the_run_folder_and_passes() {
    let out = Scratch::new("taxi");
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
    assert_eq!(summary["metrics"]["episodes_trained"], 2500);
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
        let out = Scratch::new(name);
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
