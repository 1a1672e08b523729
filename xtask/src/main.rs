//! The workspace's task runner: `cargo xtask <task> [args]`.
//!
//! It stays light on purpose: it compiles nothing heavy itself, it asks cargo
//! to build the experiment runner in release mode and hands the arguments over.
//!
//! Tasks:
//! - `reproduce <experiment>`: reproduce one of the study's experiments and check it.
//! - `golden <file>...`: replay golden traces through the Rust environments.
//! - `evaluate --env <env> --policy <policy> ...`: run a fixed policy and summarise it.
//! - `fuzz [TARGET] [--seconds N]`: run the fuzz targets (cargo-fuzz, nightly).

mod fuzz;

use std::process::{Command, ExitCode};

const TASKS: &[(&str, &str)] = &[
    (
        "reproduce",
        "reproduce one of the study's experiments and check it against data/expected/",
    ),
    (
        "golden",
        "replay golden trace files through the Rust environments",
    ),
    (
        "evaluate",
        "run a fixed policy or a saved agent on an environment and summarise it",
    ),
    (
        "fuzz",
        "run the fuzz targets with cargo-fuzz (needs the nightly toolchain)",
    ),
];

fn usage() -> String {
    let mut text = String::from("usage: cargo xtask <task> [args...]\n\ntasks:\n");
    for (name, about) in TASKS {
        text.push_str(&format!("  {name:<10} {about}\n"));
    }
    text.push_str("\n`cargo xtask <task> --help` shows the task's own options.");
    text
}

/// The runner's features for a task. The quick experiment builds without the runner's
/// default `full` feature, so a newcomer's first `cargo xtask reproduce taxi` compiles only
/// the Taxi crates, not the DQN kernels; every other task builds the whole runner.
fn features(args: &[String]) -> &'static [&'static str] {
    match args {
        [task, experiment, ..] if task == "reproduce" && experiment == "taxi" => {
            &["--no-default-features"]
        }
        _ => &[],
    }
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let Some(task) = args.first() else {
        eprintln!("{}", usage());
        return ExitCode::from(2);
    };
    if matches!(task.as_str(), "-h" | "--help" | "help") {
        println!("{}", usage());
        return ExitCode::SUCCESS;
    }
    if !TASKS.iter().any(|(name, _)| name == task) {
        let known: Vec<&str> = TASKS.iter().map(|(name, _)| *name).collect();
        eprintln!(
            "error: unknown task `{task}`; the tasks are: {}\n\n{}",
            known.join(", "),
            usage()
        );
        return ExitCode::from(2);
    }

    if task == "fuzz" {
        return match fuzz::main(&args[1..]) {
            Ok(()) => ExitCode::SUCCESS,
            Err((code, message)) => {
                eprintln!("error: {message}");
                ExitCode::from(code)
            }
        };
    }

    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let status = Command::new(cargo)
        .args([
            "run",
            "--release",
            "--quiet",
            "--package",
            "experiments",
            "--bin",
            "experiments",
        ])
        .args(features(&args))
        .arg("--")
        .args(&args)
        .status();
    match status {
        Ok(status) if status.success() => ExitCode::SUCCESS,
        Ok(status) => ExitCode::from(status.code().map_or(1, |c| c.clamp(1, 255) as u8)),
        Err(err) => {
            eprintln!("error: could not run cargo: {err}");
            ExitCode::from(1)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_the_quick_experiment_builds_without_the_full_runner() {
        let args = |list: &[&str]| list.iter().map(|s| s.to_string()).collect::<Vec<_>>();
        assert_eq!(
            features(&args(&["reproduce", "taxi", "--seed", "3"])),
            ["--no-default-features"]
        );
        assert!(features(&args(&["reproduce", "cartpole"])).is_empty());
        assert!(features(&args(&["reproduce", "all"])).is_empty());
        assert!(features(&args(&["evaluate", "--env", "taxi"])).is_empty());
        assert!(features(&args(&["reproduce"])).is_empty());
    }
}
