//! `reproduce all`: every experiment of the study, then `REPORT.md` with the study's figures
//! beside ours, every check, the files written, wall times and step rates.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::Result;
use serde_json::Value;

use crate::report::{Summary, create_run_dir, lookup, write_atomic, write_json};
use crate::{cartpole, highway, taxi};

/// Options of `reproduce all`: the parent folder of the runs and the shared settings.
#[derive(Debug, Clone)]
pub struct AllArgs {
    /// The parent folder (`results` by default); each experiment writes `<out>/<name>/`.
    pub out: PathBuf,
    /// Seed of every experiment.
    pub seed: u64,
    /// Evaluation episodes per agent (per seed for the highway runs).
    pub eval_episodes: usize,
    /// Training seeds of the highway runs.
    pub seeds: usize,
}

/// Runs taxi, cartpole, the three highway runs and highway-best, and writes the report.
pub fn run(args: &AllArgs) -> Result<Summary> {
    let started = Instant::now();
    create_run_dir(&args.out)?;
    let mut done: Vec<(&str, Summary)> = Vec::new();

    done.push((
        "taxi",
        taxi::run(&taxi::TaxiArgs {
            out: args.out.join("taxi"),
            seed: args.seed,
            episodes: None,
            eval_episodes: args.eval_episodes,
        })?,
    ));
    println!();
    done.push((
        "cartpole",
        cartpole::run(&cartpole::CartPoleArgs {
            out: args.out.join("cartpole"),
            seed: args.seed,
            episodes: None,
            eval_episodes: args.eval_episodes,
            overrides: Vec::new(),
        })?,
    ));
    println!();
    let highway_args = |name: &str| highway::HighwayArgs {
        seed: args.seed,
        seeds: args.seeds,
        eval_episodes: args.eval_episodes,
        ..highway::HighwayArgs::new(args.out.join(name))
    };
    done.push(("highway", highway::run_all(&highway_args("highway"))?));
    println!();
    done.push((
        "highway-best",
        highway::run(&highway::best(), &highway_args("highway-best"))?,
    ));

    let wall_seconds = started.elapsed().as_secs_f64();
    let report = render(&args.out, &done, wall_seconds);
    let path = args.out.join("REPORT.md");
    write_atomic(&path, report.as_bytes())?;
    let summary = Summary::combine("all", &done, wall_seconds);
    write_json(&args.out.join("summary.json"), &summary)?;
    println!(
        "\n{}: {} of {} experiments passed every check ({:.1} min); the report is {}",
        if summary.passed { "PASSED" } else { "FAILED" },
        done.iter().filter(|(_, s)| s.passed).count(),
        done.len(),
        wall_seconds / 60.0,
        path.display()
    );
    Ok(summary)
}

fn num(m: &Value, path: &str) -> f64 {
    lookup(m, path).and_then(Value::as_f64).unwrap_or(f64::NAN)
}

fn values(m: &Value, path: &str) -> String {
    let list: Vec<String> = lookup(m, path)
        .and_then(Value::as_array)
        .map(|a| {
            a.iter()
                .map(|v| format!("{:.2}", v.as_f64().unwrap_or(f64::NAN)))
                .collect()
        })
        .unwrap_or_default();
    format!("[{}]", list.join(", "))
}

/// The files of a run folder, relative to the report.
fn files(out: &Path, name: &str) -> String {
    let dir = out.join(name);
    let mut found: Vec<String> = std::fs::read_dir(&dir)
        .map(|entries| {
            entries
                .filter_map(|e| e.ok())
                .map(|e| {
                    let file = e.file_name().to_string_lossy().into_owned();
                    let slash = if e.path().is_dir() { "/" } else { "" };
                    format!("[`{name}/{file}{slash}`]({name}/{file})")
                })
                .collect()
        })
        .unwrap_or_default();
    found.sort();
    found.join(", ")
}

fn checks(out: &mut String, s: &Summary) {
    out.push_str("| check | value | bound | held | why |\n| --- | --- | --- | --- | --- |\n");
    for c in &s.checks {
        let value = c.value.map_or("missing".into(), |v| format!("{v:.4}"));
        let _ = writeln!(
            out,
            "| `{}` | {value} | {} | {} | {} |",
            c.name,
            c.threshold,
            if c.ok { "yes" } else { "**no**" },
            c.reason
        );
    }
}

fn render(out: &Path, done: &[(&str, Summary)], wall_seconds: f64) -> String {
    let mut r = String::new();
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let _ = writeln!(
        r,
        "# Reproduction report\n\nWritten by `cargo xtask reproduce all`: every experiment of \"An Independent \
         Study of Reinforcement Learning and Autonomous Driving\", checked against `data/expected/`. \
         {} of {} experiments passed every check; {:.1} min of wall time on {cores} cores.\n",
        done.iter().filter(|(_, s)| s.passed).count(),
        done.len(),
        wall_seconds / 60.0
    );
    r.push_str(
        "| experiment | passed | wall time [s] | training steps/s |\n| --- | --- | --- | --- |\n",
    );
    for (name, s) in done {
        let rate = match *name {
            "highway" => ["highway-dqn", "highway-ddqn", "highway-reward"]
                .iter()
                .map(|run| num(&s.metrics, &format!("{run}.train_steps_per_second")))
                .map(|v| format!("{v:.0}"))
                .collect::<Vec<_>>()
                .join(" / "),
            _ => format!("{:.0}", num(&s.metrics, "train_steps_per_second")),
        };
        let _ = writeln!(
            r,
            "| {name} | {} | {:.2} | {rate} |",
            if s.passed { "yes" } else { "**no**" },
            s.wall_seconds
        );
    }
    r.push_str(
        "\nStep rates count environment steps with their gradient updates, over all threads \
         (the highway runs train their seeds in parallel). The study's highway-env ran at 3-4 \
         steps/s, so 50,000 steps took most of a day.\n",
    );

    for (name, s) in done {
        let m = &s.metrics;
        let _ = writeln!(r, "\n## {name}\n");
        match *name {
            "taxi" => {
                r.push_str("Tables 1.2 and 1.3 of the study beside this run.\n\n| figure | study | ours |\n| --- | --- | --- |\n");
                let _ = writeln!(
                    r,
                    "| Q-values of state 328 | [-2.30, -1.97, -2.30, -2.20, -10.36, -8.56] | {} (exact optimum {}) |",
                    values(m, "q_values_state_328"),
                    values(m, "optimal_q_values_state_328")
                );
                for (label, key, study) in [
                    (
                        "Q-agent penalties per episode",
                        "q_agent.penalties_per_episode",
                        "0",
                    ),
                    (
                        "Q-agent timesteps per trip",
                        "q_agent.timesteps_per_trip",
                        "12.38",
                    ),
                    (
                        "Q-agent reward per move",
                        "q_agent.rewards_per_move",
                        "0.69",
                    ),
                    (
                        "random penalties per episode",
                        "random_agent.penalties_per_episode",
                        "920.45",
                    ),
                    (
                        "random timesteps per trip",
                        "random_agent.timesteps_per_trip",
                        "2848.14",
                    ),
                    (
                        "random reward per move",
                        "random_agent.rewards_per_move",
                        "-3.91",
                    ),
                ] {
                    let _ = writeln!(r, "| {label} | {study} | {:.2} |", num(m, key));
                }
            }
            "cartpole" => {
                r.push_str("Table 2.1's DQN; the study reports high reward consistently after about 300 episodes of 1000.\n\n| figure | study | ours |\n| --- | --- | --- |\n");
                let _ = writeln!(
                    r,
                    "| greedy return over {} fresh episodes | solved (>= 475) | {:.1} ± {:.1} |",
                    num(m, "eval_episodes"),
                    num(m, "eval_mean_return"),
                    num(m, "eval_std_return")
                );
                let _ = writeln!(
                    r,
                    "| training stopped at episode | 1000 | {} |",
                    lookup(m, "stopped_at_episode").map_or("-".into(), Value::to_string)
                );
            }
            "highway" => {
                r.push_str("Figure 3.3.1 and the study's discussion: Double DQN reaches a higher return sooner than DQN; the reshaped reward scores highest but sometimes crawls. Every agent is also measured in highway-v0's default reward, the common measure.\n\n");
                let runs: Vec<(&str, &Value)> = ["highway-dqn", "highway-ddqn", "highway-reward"]
                    .into_iter()
                    .map(|run| (run, &m[run]))
                    .collect();
                r.push_str(&highway::common_measures_table(&runs));
                let _ = writeln!(
                    r,
                    "| random policy | - | {:.2} | | {:.3} | {:.2} | | |\n| always IDLE | - | {:.2} | | {:.3} | {:.2} | | |",
                    num(m, "highway-ddqn.baselines.random.mean_return"),
                    num(m, "highway-ddqn.baselines.random.crash_rate"),
                    num(m, "highway-ddqn.baselines.random.mean_speed"),
                    num(m, "highway-ddqn.baselines.idle.mean_return"),
                    num(m, "highway-ddqn.baselines.idle.crash_rate"),
                    num(m, "highway-ddqn.baselines.idle.mean_speed"),
                );
                r.push_str("\nThe curves of the three runs: [`highway/reward_curves.svg`](highway/reward_curves.svg).\n");
            }
            _ => {
                r.push_str("This project's recommended settings (`DqnConfig::highway_recommended`), measured against its goals.\n\n| figure | goal | ours |\n| --- | --- | --- |\n");
                for (label, key, goal, digits) in [
                    (
                        "crash rate, no shield",
                        "eval_default_reward.crash_rate",
                        "<= 0.10 (rl-agents DQN: about 0.20)",
                        3,
                    ),
                    (
                        "crash rate, with the shield",
                        "eval_default_reward_shielded.crash_rate",
                        "<= 0.02",
                        3,
                    ),
                    (
                        "mean speed [m/s]",
                        "eval_default_reward.mean_speed",
                        ">= 23",
                        2,
                    ),
                    (
                        "return, default reward",
                        "eval_default_reward.mean_return",
                        "well above IDLE",
                        2,
                    ),
                    ("always-IDLE return", "baselines.idle.mean_return", "", 2),
                    (
                        "shield interventions (share of decisions)",
                        "shield_intervention_rate",
                        "",
                        3,
                    ),
                ] {
                    let _ = writeln!(r, "| {label} | {goal} | {:.digits$} |", num(m, key));
                }
                r.push_str("\nOne evaluation episode: [`highway-best/episode.gif`](highway-best/episode.gif), and with the shield [`highway-best/episode_shielded.gif`](highway-best/episode_shielded.gif).\n");
            }
        }
        r.push('\n');
        checks(&mut r, s);
        let _ = writeln!(r, "\nFiles: {}", files(out, name));
    }
    r
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::report::Check;
    use serde_json::json;

    #[test]
    fn the_report_lists_every_experiment_its_checks_and_the_failures() {
        let summary = |name: &str, ok: bool, metrics: Value| Summary {
            experiment: name.into(),
            passed: ok,
            checks: vec![Check {
                name: "eval.crash_rate".into(),
                value: Some(0.25),
                threshold: "<= 0.1".into(),
                ok,
                reason: "the reason".into(),
            }],
            wall_seconds: 12.0,
            metrics,
            extra: Default::default(),
        };
        let done = vec![
            (
                "taxi",
                summary(
                    "taxi",
                    true,
                    json!({"q_values_state_328": [2.5, 5.25], "q_agent": {"timesteps_per_trip": 13.18},
                           "train_steps_per_second": 3.0e7}),
                ),
            ),
            (
                "highway-best",
                summary(
                    "highway-best",
                    false,
                    json!({"eval_default_reward": {"crash_rate": 0.25}}),
                ),
            ),
        ];
        let text = render(Path::new("/nonexistent"), &done, 90.0);
        assert!(text.contains("1 of 2 experiments passed"), "{text}");
        assert!(text.contains("| taxi | yes | 12.00 | 30000000 |"), "{text}");
        assert!(
            text.contains("[2.50, 5.25]") && text.contains("| 13.18 |"),
            "{text}"
        );
        assert!(
            text.contains(
                "| crash rate, no shield | <= 0.10 (rl-agents DQN: about 0.20) | 0.250 |"
            ),
            "{text}"
        );
        assert!(text.contains("| **no** | the reason |"), "{text}");
        assert_eq!(text.matches("\n## ").count(), 2);
    }
}
