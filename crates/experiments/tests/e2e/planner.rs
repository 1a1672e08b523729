//! `reproduce highway-planner` and `evaluate --policy planner`: smoke runs with tiny budgets.

use crate::support::*;

#[test]
fn the_planner_smoke_run_writes_its_table_and_keeps_to_its_budgets() {
    let out = Scratch::new("planner");
    let run = runner()
        .args([
            "reproduce",
            "highway-planner",
            "--episodes",
            "3",
            "--budgets",
            "10,30",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&run.stdout);
    // 0 when every check held, 1 when one did not (three episodes prove little); never an error.
    assert!(
        matches!(run.status.code(), Some(0 | 1)),
        "{stdout}\n{}",
        stderr(&run)
    );
    let summary = read_json(&out.join("summary.json"));
    assert_eq!(summary["experiment"], "highway-planner");
    let m = &summary["metrics"];
    assert_eq!(m["episodes"], 3);
    let budgets = m["budgets"].as_array().unwrap();
    assert_eq!(budgets.len(), 2);
    for (b, budget) in budgets.iter().zip([10, 30]) {
        assert_eq!(b["budget"], budget);
        assert_eq!(b["decisions_over_budget"], 0);
        assert!(b["max_env_steps"].as_u64().unwrap() <= budget);
        assert!(b["decisions"].as_u64().unwrap() >= 3);
        assert!(b["ms_per_decision"].as_f64().unwrap() > 0.0);
    }
    assert_eq!(m["largest_budget"]["budget"], 30);
    assert!(m["always_slower"]["mean_return"].as_f64().unwrap() > 0.0);
    let table = std::fs::read_to_string(out.join("table.md")).unwrap();
    assert!(
        table.contains("| planner | 30 |") && table.contains("| always SLOWER |"),
        "{table}"
    );

    let bad = refusal(
        &runner()
            .args(["reproduce", "highway-planner", "--budgets", "3", "--out"])
            .arg(out.join("bad"))
            .output()
            .unwrap(),
    );
    assert!(
        bad.contains("budget") && bad.contains("5 to 1000000"),
        "{bad}"
    );
}

#[test]
fn evaluate_plays_the_planner_with_and_without_the_shield() {
    let dir = Scratch::new("eval-planner").created();
    for shield in [false, true] {
        let path = dir.join(format!("summary-{shield}.json"));
        let mut cmd = runner();
        cmd.args([
            "evaluate",
            "--env",
            "highway-fast-v0",
            "--policy",
            "planner:20",
            "--episodes",
            "2",
        ]);
        if shield {
            cmd.arg("--shield");
        }
        let out = cmd.arg("--out").arg(&path).output().unwrap();
        assert!(out.status.success(), "{}", stderr(&out));
        let summary = read_json(&path);
        let expected = if shield {
            "planner:20+shield"
        } else {
            "planner:20"
        };
        assert_eq!(summary["policy"], expected);
        let steps = summary["planner_env_steps_per_decision"].as_f64().unwrap();
        assert!(steps > 0.0 && steps <= 20.0, "{steps}");
        assert_eq!(summary["shield_intervention_rate"].is_f64(), shield);
    }
    let bad = refusal(
        &runner()
            .args([
                "evaluate",
                "--env",
                "highway-v0",
                "--policy",
                "planner:fast",
            ])
            .output()
            .unwrap(),
    );
    assert!(bad.contains("is not a planner budget"), "{bad}");
    let taxi = refusal(
        &runner()
            .args(["evaluate", "--env", "taxi", "--policy", "planner"])
            .output()
            .unwrap(),
    );
    assert!(taxi.contains("not defined for taxi"), "{taxi}");
}
