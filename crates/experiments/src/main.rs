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
        /// Change one key of the training env's config, a JSON value (`--env-set lanes_count=3`; highway runs); repeatable.
        #[arg(long = "env-set", value_name = "KEY=VALUE")]
        env_overrides: Vec<String>,
        /// Checkpoint each seed every this many steps, at an episode end; 0 never (highway runs).
        #[arg(long, default_value_t = highway::DEFAULT_CHECKPOINT_EVERY)]
        checkpoint_every: u64,
        /// Continue an interrupted run from the checkpoints in its folder (highway runs).
        #[arg(long)]
        resume: bool,
        /// Stop at the first checkpoint after this step, as an interruption would (for testing --resume).
        #[arg(long, hide = true)]
        stop_after: Option<u64>,
        /// Train behind the safety shield, storing each vetoed action as a failing transition with this reward (highway runs).
        #[arg(long, value_name = "REWARD", conflicts_with = "shield_teacher")]
        shielded_training: Option<f32>,
        /// Train with the shield as a teacher: the agent's actions are executed, and each one the shield judges unsafe is also stored as a failing transition with this reward (highway runs).
        #[arg(long, value_name = "REWARD")]
        shield_teacher: Option<f32>,
        /// Validate the greedy agent every this many steps and evaluate the best one; 0 never (highway runs; highway-best validates every 5,000).
        #[arg(long)]
        validate_every: Option<u64>,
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
        #[arg(long, required_unless_present = "agent", conflicts_with = "agent")]
        policy: Option<String>,
        /// A saved DQN agent (a `model_seed*` folder of a run) to play greedily.
        #[arg(long)]
        agent: Option<PathBuf>,
        /// Pass every action through the safety shield (highway envs).
        #[arg(long)]
        shield: bool,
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

fn unknown_experiment(name: &str) -> String {
    let known: Vec<String> = EXPERIMENTS
        .iter()
        .map(|(n, about)| format!("  {n:<14} {about}"))
        .collect();
    format!(
        "unknown experiment `{name}`; the experiments are:\n{}",
        known.join("\n")
    )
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
            env_overrides,
            checkpoint_every,
            resume,
            stop_after,
            shielded_training,
            shield_teacher,
            validate_every,
        } => {
            let shield_training = match (shielded_training, shield_teacher) {
                (Some(veto_reward), _) => Some(highway::ShieldTraining {
                    guard: true,
                    veto_reward,
                }),
                (None, Some(veto_reward)) => Some(highway::ShieldTraining {
                    guard: false,
                    veto_reward,
                }),
                (None, None) => None,
            };
            let default_out = if experiment == "all" {
                PathBuf::from("results")
            } else {
                PathBuf::from("results").join(&experiment)
            };
            let out = out.unwrap_or(default_out);
            let summary = match experiment.as_str() {
                "all" => experiments::all::run(&experiments::all::AllArgs {
                    out,
                    seed,
                    eval_episodes,
                    seeds,
                })?,
                "cartpole" => cartpole::run(&cartpole::CartPoleArgs {
                    out,
                    seed,
                    episodes,
                    eval_episodes,
                    overrides,
                })?,
                name if name.starts_with("highway") => {
                    let args = highway::HighwayArgs {
                        out,
                        seed,
                        seeds,
                        steps,
                        eval_episodes,
                        overrides,
                        env_overrides,
                        checkpoint_every,
                        resume,
                        stop_after,
                        shield_training,
                        validate_every,
                    };
                    match name {
                        "highway" => highway::run_all(&args)?,
                        "highway-best" => highway::run(&highway::best(), &args)?,
                        _ => match highway::runs().into_iter().find(|r| r.name == name) {
                            Some(run) => highway::run(&run, &args)?,
                            None => bail!("{}", unknown_experiment(name)),
                        },
                    }
                }
                "taxi" if !overrides.is_empty() => {
                    bail!("`--set` is not available for taxi: its preset is the study's Table 1.1")
                }
                "taxi" => taxi::run(&taxi::TaxiArgs {
                    out,
                    seed,
                    episodes,
                    eval_episodes,
                })?,
                other => bail!("{}", unknown_experiment(other)),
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
            agent,
            shield,
        } => {
            let (parsed, text) = match (&policy, &agent) {
                (Some(p), _) => (p.parse().map_err(anyhow::Error::msg)?, p.clone()),
                (None, Some(dir)) => (
                    evaluate::FixedPolicy::Idle,
                    format!("agent:{}", dir.display()),
                ),
                (None, None) => bail!("give --policy or --agent"),
            };
            let text = if shield {
                format!("{text}+shield")
            } else {
                text
            };
            let summary = evaluate::run(&evaluate::EvaluateArgs {
                env,
                policy: parsed,
                policy_text: text,
                agent,
                shield,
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
