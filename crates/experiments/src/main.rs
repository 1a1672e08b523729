//! The command-line runner behind `cargo xtask`: `reproduce`, `golden` and `evaluate`.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Result, bail};
use clap::{Parser, Subcommand};
use experiments::{EXPERIMENTS, cartpole, evaluate, golden, highway, report, taxi};

#[derive(Parser, Debug)]
#[command(
    name = "cargo xtask",
    about = "Reproduce the study's experiments and check them."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Reproduce one of the study's experiments and check it against data/expected/.
    Reproduce {
        /// The experiment (`taxi`, ...); an unknown name lists the known ones.
        experiment: String,
        /// The run folder (default `results/<experiment>`).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Seed of the run.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Training episodes instead of the study's number (for quick runs).
        #[arg(long)]
        episodes: Option<usize>,
        /// Evaluation episodes per agent.
        #[arg(long, default_value_t = 100)]
        eval_episodes: usize,
        /// Training steps instead of the study's number (highway runs).
        #[arg(long)]
        steps: Option<u64>,
        /// Training seeds, trained in parallel (highway runs).
        #[arg(long, default_value_t = 3)]
        seeds: usize,
        /// Change one hyperparameter of the experiment's preset (`--set batch_size=32`); repeatable.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        overrides: Vec<String>,
    },
    /// Replay golden trace files through the Rust environments.
    Golden {
        /// The golden files.
        files: Vec<PathBuf>,
        /// Also write what the Rust environments produced, in the input's shape, into this folder.
        #[arg(long)]
        emit: Option<PathBuf>,
    },
    /// Run a fixed policy on an environment and write a JSON summary.
    Evaluate {
        /// The environment.
        #[arg(long)]
        env: String,
        /// `random`, `idle` or `actions:A,B,C` (the last action repeated).
        #[arg(long)]
        policy: String,
        /// Episodes to play.
        #[arg(long, default_value_t = 100)]
        episodes: usize,
        /// Seed of the first episode.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// An environment config as a JSON object.
        #[arg(long)]
        config: Option<PathBuf>,
        /// Where to write the summary (printed to stdout as well).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Write an animated GIF of the first episode (highway envs).
        #[arg(long)]
        gif: Option<PathBuf>,
    },
}

fn main() -> ExitCode {
    match run(Cli::parse()) {
        Ok(code) => code,
        Err(err) => {
            eprintln!("error: {err:#}");
            ExitCode::from(2)
        }
    }
}

fn run(cli: Cli) -> Result<ExitCode> {
    let passed = match cli.command {
        Command::Reproduce {
            experiment,
            out,
            seed,
            episodes,
            eval_episodes,
            overrides,
            steps,
            seeds,
        } => {
            let out = out.unwrap_or_else(|| PathBuf::from("results").join(&experiment));
            let summary = match experiment.as_str() {
                "cartpole" => cartpole::run(&cartpole::CartPoleArgs {
                    out,
                    seed,
                    episodes,
                    eval_episodes,
                    overrides,
                })?,
                name @ ("highway-dqn" | "highway-ddqn" | "highway-reward") => {
                    let run = highway::runs()
                        .into_iter()
                        .find(|r| r.name == name)
                        .expect("listed above");
                    let args = highway::HighwayArgs {
                        out,
                        seed,
                        seeds,
                        steps,
                        eval_episodes,
                        overrides,
                    };
                    highway::run(&run, &args)?
                }
                "highway" => highway::run_all(&highway::HighwayArgs {
                    out,
                    seed,
                    seeds,
                    steps,
                    eval_episodes,
                    overrides,
                })?,
                "taxi" if !overrides.is_empty() => {
                    bail!("`--set` is not available for taxi: its preset is the study's Table 1.1")
                }
                "taxi" => taxi::run(&taxi::TaxiArgs {
                    out,
                    seed,
                    episodes,
                    eval_episodes,
                })?,
                other => {
                    let known: Vec<String> = EXPERIMENTS
                        .iter()
                        .map(|(n, about)| format!("  {n:<14} {about}"))
                        .collect();
                    bail!(
                        "unknown experiment `{other}`; the experiments are:\n{}",
                        known.join("\n")
                    )
                }
            };
            summary.passed
        }
        Command::Golden { files, emit } => golden::run(&files, emit.as_deref())? == 0,
        Command::Evaluate {
            env,
            policy,
            episodes,
            seed,
            config,
            out,
            gif,
        } => {
            let parsed = policy.parse().map_err(anyhow::Error::msg)?;
            let summary = evaluate::run(&evaluate::EvaluateArgs {
                env,
                policy: parsed,
                policy_text: policy,
                episodes,
                seed,
                config,
                gif,
            })?;
            println!("{}", serde_json::to_string_pretty(&summary)?);
            if let Some(path) = out {
                report::write_json(&path, &summary)?;
            }
            true
        }
    };
    Ok(if passed {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}
