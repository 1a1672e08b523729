//! The command line: unknown experiments, options an experiment does not take, extreme seeds.

use crate::support::*;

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
fn the_unknown_experiment_message_lists_every_experiment() {
    let out = runner().args(["reproduce", "taxy"]).output().unwrap();
    let err = stderr(&out);
    for name in [
        "all",
        "taxi",
        "cartpole",
        "highway-dqn",
        "highway-ddqn",
        "highway-reward",
        "highway",
        "highway-best",
        "highway-planner",
        "scenarios",
        "intersection-best",
    ] {
        assert!(
            err.contains(&format!("\n  {name} ")),
            "{name} missing:\n{err}"
        );
    }
}

#[test]
fn an_option_the_experiment_does_not_use_is_an_error_naming_its_options() {
    for (experiment, option, value) in [
        ("taxi", "--steps", "5"),
        ("taxi", "--set", "gamma=0.5"),
        ("cartpole", "--resume", ""),
        ("all", "--env-set", "lanes_count=3"),
    ] {
        let mut cmd = runner();
        cmd.args(["reproduce", experiment, option]);
        if !value.is_empty() {
            cmd.arg(value);
        }
        let out = cmd.output().unwrap();
        assert_eq!(out.status.code(), Some(2), "{experiment} {option}");
        let err = stderr(&out);
        assert!(
            err.contains(option)
                && err.contains(&format!("`reproduce {experiment}` takes only: --out")),
            "{experiment} {option}:\n{err}"
        );
    }
    // The help lists what an experiment takes, and exits 0.
    let help = runner()
        .args(["reproduce", "taxi", "--help"])
        .output()
        .unwrap();
    assert_eq!(help.status.code(), Some(0));
    assert!(String::from_utf8_lossy(&help.stdout).contains("--eval-episodes"));
}

#[test]
fn the_largest_seed_wraps_to_the_next_seeds_instead_of_panicking() {
    let out = Scratch::new("max-seed");
    let result = runner()
        .args([
            "reproduce",
            "highway-reward",
            "--seed",
            "18446744073709551615",
            "--seeds",
            "2",
            "--steps",
            "150",
            "--eval-episodes",
            "1",
            "--checkpoint-every",
            "0",
        ])
        .args(["--set", "learning_starts=50", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    expect_code(&result, &[0, 1]);
    let summary = read_json(&out.join("summary.json"));
    assert_eq!(
        summary["metrics"]["seeds"],
        serde_json::json!([u64::MAX, 0u64])
    );
    assert_eq!(summary["metrics"]["eval"]["episodes"], 2);

    let taxi = Scratch::new("max-seed-taxi");
    let result = runner()
        .args(["reproduce", "taxi", "--seed", "18446744073709551615"])
        .args(["--episodes", "200", "--eval-episodes", "5", "--out"])
        .arg(&taxi)
        .output()
        .unwrap();
    expect_code(&result, &[0, 1]);
    let summary = read_json(&taxi.join("summary.json"));
    assert_eq!(summary["metrics"]["q_agent"]["episodes"], 5);
}

#[test]
fn a_count_out_of_range_is_refused_by_the_runner_naming_it_before_anything_is_written() {
    for (args, says) in [
        (
            &["reproduce", "highway-ddqn", "--seeds", "0"][..],
            "seeds = 0: allowed: 1 to 1024",
        ),
        (
            &["reproduce", "all", "--seeds", "1025"][..],
            "seeds = 1025: allowed: 1 to 1024",
        ),
        (
            &["reproduce", "highway-planner", "--episodes", "0"][..],
            "episodes = 0: allowed: 1 to 1000000",
        ),
        (
            &["reproduce", "taxi", "--eval-episodes", "0"][..],
            "eval_episodes = 0: allowed: 1 to 100000",
        ),
        (
            &["reproduce", "cartpole", "--eval-episodes", "0"][..],
            "eval_episodes = 0: allowed: 1 to 100000",
        ),
    ] {
        let out_dir = Scratch::new("refused-count");
        let run = out_dir.join("run");
        let result = runner().args(args).arg("--out").arg(&run).output().unwrap();
        assert_eq!(result.status.code(), Some(2), "{args:?}");
        let err = stderr(&result);
        assert!(err.contains(says), "{args:?}: {err}");
        assert!(!run.exists(), "{args:?} wrote {}", run.display());
    }
    let result = runner()
        .args([
            "evaluate",
            "--env",
            "taxi",
            "--policy",
            "random",
            "--episodes",
            "0",
        ])
        .output()
        .unwrap();
    assert_eq!(result.status.code(), Some(2));
    let err = stderr(&result);
    assert!(
        err.contains("episodes = 0: allowed: 1 to 100000000"),
        "{err}"
    );
}
