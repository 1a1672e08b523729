//! The command line: `reproduce <experiment>`, `golden` and `evaluate`, each experiment with
//! only the options it uses. The experiments are the [`Experiment`] enum; those that train
//! one highway run are the run table's (`highway::runs::all_runs`, which the Python binding
//! reads too), each a subcommand of its run's name (checked in the tests below).

#[cfg(feature = "full")]
use std::path::PathBuf;

use anyhow::Result;
use clap::{CommandFactory, Parser, Subcommand, error::ErrorKind};

#[cfg(feature = "full")]
use crate::all;
#[cfg(feature = "full")]
use crate::all::AllArgs;
use crate::args::TaxiArgs;
#[cfg(feature = "full")]
use crate::args::{
    CartPoleArgs, EvaluateArgs, HighwayArgs, IntersectionArgs, PlannerArgs, ScenariosArgs,
};
#[cfg(feature = "full")]
use runner::highway;
use runner::narrate::Narrator;
use runner::taxi;
#[cfg(feature = "full")]
use runner::{cartpole, evaluate, golden, intersection, planner, report, scenarios};

/// `cargo xtask <task>`.
#[derive(Parser, Debug)]
#[command(
    name = "cargo xtask",
    bin_name = "cargo xtask",
    about = "Reproduce the study's experiments and check them."
)]
pub struct Cli {
    /// The task.
    #[command(subcommand)]
    pub command: Command,
}

/// The tasks.
#[derive(Subcommand, Debug)]
pub enum Command {
    /// Reproduce one of the study's experiments and check it against data/expected/.
    Reproduce {
        /// The experiment.
        #[command(subcommand)]
        experiment: Experiment,
    },
    /// Replay golden trace files through the Rust environments.
    #[cfg(feature = "full")]
    Golden(GoldenArgs),
    /// Run a fixed policy or a saved agent on an environment and write a JSON summary.
    #[cfg(feature = "full")]
    Evaluate(EvaluateArgs),
}

/// Options of `golden`.
#[cfg(feature = "full")]
#[derive(clap::Args, Debug)]
pub struct GoldenArgs {
    /// The golden files.
    pub files: Vec<PathBuf>,
    /// Also write what the Rust environments produced, in the input's shape, into this folder.
    #[arg(long)]
    pub emit: Option<PathBuf>,
}

/// The experiments `reproduce` knows, each with its options.
#[derive(Subcommand, Debug)]
pub enum Experiment {
    /// Every experiment below, then results/REPORT.md with the study's figures beside ours.
    #[cfg(feature = "full")]
    All(AllArgs),
    /// Tabular Q-learning on Taxi-v3 against a random agent (Tables 1.1-1.3).
    Taxi(TaxiArgs),
    /// A DQN with replay and a target network on CartPole-v1 (Table 2.1).
    #[cfg(feature = "full")]
    Cartpole(CartPoleArgs),
    /// DQN on highway-v0, stable-baselines defaults without double Q, 50,000 steps (Table 3.1).
    #[cfg(feature = "full")]
    HighwayDqn(HighwayArgs),
    /// Double DQN on highway-v0, 20,000 steps.
    #[cfg(feature = "full")]
    HighwayDdqn(HighwayArgs),
    /// Double DQN with the reshaped reward on highway-v0, 10,000 steps.
    #[cfg(feature = "full")]
    HighwayReward(HighwayArgs),
    /// The three highway runs, one figure of their curves and a table of common measures.
    #[cfg(feature = "full")]
    Highway(HighwayArgs),
    /// A network taught by the planner (imitation with data aggregation) on highway-v0, evaluated with and without the safety shield.
    #[cfg(feature = "full")]
    HighwayBest(HighwayArgs),
    /// A tree-search planner on copies of highway-v0 at several budgets: the reference of exact prediction.
    #[cfg(feature = "full")]
    HighwayPlanner(PlannerArgs),
    /// Random, always IDLE and the planner on each of highway-env's other scenarios (merge, roundabout, exit, two-way, u-turn).
    #[cfg(feature = "full")]
    Scenarios(ScenariosArgs),
    /// A network reading intersection-v0's vehicles as a set (ego-attention), taught by the planner, beside the planner, random and IDLE.
    #[cfg(feature = "full")]
    IntersectionBest(IntersectionArgs),
}

impl Experiment {
    /// Runs the experiment, telling `narrator`; `true` when every check held.
    pub fn run(&self, narrator: &dyn Narrator) -> Result<bool> {
        #[cfg(feature = "full")]
        let single = |name: &str, args: &HighwayArgs| -> Result<bool> {
            let run = highway::runs::by_name(name).expect("every highway subcommand names a run");
            Ok(highway::run(&run, &args.options(), narrator)?.passed)
        };
        match self {
            #[cfg(feature = "full")]
            Experiment::All(args) => Ok(all::run(args, narrator)?.passed),
            Experiment::Taxi(args) => Ok(taxi::run(&args.options(), narrator)?.passed),
            #[cfg(feature = "full")]
            Experiment::Cartpole(args) => Ok(cartpole::run(&args.options(), narrator)?.passed),
            #[cfg(feature = "full")]
            Experiment::HighwayDqn(args) => single("highway-dqn", args),
            #[cfg(feature = "full")]
            Experiment::HighwayDdqn(args) => single("highway-ddqn", args),
            #[cfg(feature = "full")]
            Experiment::HighwayReward(args) => single("highway-reward", args),
            #[cfg(feature = "full")]
            Experiment::Highway(args) => Ok(highway::run_all(&args.options(), narrator)?.passed),
            #[cfg(feature = "full")]
            Experiment::HighwayBest(args) => single("highway-best", args),
            #[cfg(feature = "full")]
            Experiment::HighwayPlanner(args) => Ok(planner::run(&args.options(), narrator)?.passed),
            #[cfg(feature = "full")]
            Experiment::Scenarios(args) => Ok(scenarios::run(&args.options(), narrator)?.passed),
            #[cfg(feature = "full")]
            Experiment::IntersectionBest(args) => {
                Ok(intersection::run(&args.options(), narrator)?.passed)
            }
        }
    }
}

impl Command {
    /// Runs the task, telling `narrator`; `true` when it passed (every check held, every
    /// golden file matched).
    pub fn run(&self, narrator: &dyn Narrator) -> Result<bool> {
        match self {
            Command::Reproduce { experiment } => experiment.run(narrator),
            #[cfg(feature = "full")]
            Command::Golden(args) => {
                Ok(golden::run(&args.files, args.emit.as_deref(), narrator)? == 0)
            }
            #[cfg(feature = "full")]
            Command::Evaluate(args) => {
                let summary = evaluate::run(&args.options()?, narrator)?;
                println!("{}", serde_json::to_string_pretty(&summary)?);
                if let Some(path) = &args.out {
                    report::write_json(path, &summary)?;
                }
                Ok(true)
            }
        }
    }
}

/// The experiments with what each reproduces, one per line, as `reproduce --help` lists them.
pub fn experiment_list() -> String {
    let cli = Cli::command();
    let reproduce = cli
        .find_subcommand("reproduce")
        .expect("reproduce is a subcommand");
    reproduce
        .get_subcommands()
        .filter(|c| c.get_name() != "help")
        .map(|c| {
            let about = c.get_about().map(|a| a.to_string()).unwrap_or_default();
            format!("  {:<16} {about}", c.get_name())
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// The long options an experiment takes, for an error that names them.
fn options_of(experiment: &str) -> Option<String> {
    let cli = Cli::command();
    let command = cli
        .find_subcommand("reproduce")?
        .find_subcommand(experiment)?;
    let options: Vec<String> = command
        .get_arguments()
        .filter(|a| !a.is_hide_set())
        .filter_map(|a| a.get_long().map(|l| format!("--{l}")))
        .filter(|l| l != "--help")
        .collect();
    Some(options.join(", "))
}

/// An error and its causes on one line, outermost first, each joined by `: `. A cause whose
/// text its wrapper already ends with (a file error that prints the system's reason and also
/// reports it as its source) is said once.
pub fn error_line(err: &anyhow::Error) -> String {
    let mut line = String::new();
    for cause in err.chain() {
        let text = cause.to_string();
        if line.ends_with(&text) {
            continue;
        }
        if !line.is_empty() {
            line.push_str(": ");
        }
        line.push_str(&text);
    }
    line
}

/// What the command line says instead of a task: help, or an error, and the exit code.
#[derive(Debug)]
pub struct Refusal {
    /// The text to print.
    pub text: String,
    /// The process's exit code (0 for help).
    pub code: u8,
}

/// Parses the command line, turning clap's errors about experiments into ours: an unknown
/// experiment lists the known ones, an option an experiment does not use names the
/// experiment and its options.
pub fn parse(args: Vec<String>) -> std::result::Result<Cli, Refusal> {
    let err = match Cli::try_parse_from(&args) {
        Ok(cli) => return Ok(cli),
        Err(err) => err,
    };
    let reproducing = args.get(1).is_some_and(|a| a == "reproduce");
    let experiment = args.get(2).cloned().unwrap_or_default();
    let rendered = err.render().to_string();
    let text = match err.kind() {
        ErrorKind::InvalidSubcommand if reproducing => format!(
            "error: unknown experiment `{experiment}`; the experiments are:\n{}",
            experiment_list()
        ),
        ErrorKind::UnknownArgument if reproducing => match options_of(&experiment) {
            Some(options) => format!(
                "{}\n`reproduce {experiment}` takes only: {options}",
                rendered.trim_end()
            ),
            None => rendered,
        },
        _ => rendered,
    };
    Err(Refusal {
        text,
        code: u8::try_from(err.exit_code()).unwrap_or(2),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[cfg(feature = "full")]
    #[test]
    fn every_highway_run_is_the_subcommand_of_its_name_and_no_other_is() {
        let cli = Cli::command();
        let reproduce = cli.find_subcommand("reproduce").unwrap();
        for run in highway::runs::all_runs() {
            assert!(
                reproduce.find_subcommand(run.name).is_some(),
                "{}",
                run.name
            );
        }
        // The subcommands that take a highway run's options are the runs (and `highway`,
        // the study's three together), no other.
        let ids = |c: &clap::Command| -> Vec<String> {
            c.get_arguments().map(|a| a.get_id().to_string()).collect()
        };
        let highway_options = ids(&<HighwayArgs as clap::Args>::augment_args(
            clap::Command::new("highway-run"),
        ));
        let single: Vec<&str> = reproduce
            .get_subcommands()
            .filter(|c| ids(c) == highway_options)
            .map(|c| c.get_name())
            .filter(|name| *name != "highway")
            .collect();
        let runs: Vec<&str> = highway::runs::all_runs().iter().map(|r| r.name).collect();
        assert_eq!(single, runs);
    }

    #[test]
    fn an_error_line_says_each_cause_once() {
        let full = std::io::Error::from(std::io::ErrorKind::StorageFull);
        let reason = full.to_string();
        let err = anyhow::Error::from(rl_io::Error::new("writing", "/run/a.tmp", full))
            .context("writing a checkpoint in /run");
        assert_eq!(
            error_line(&err),
            format!("writing a checkpoint in /run: writing /run/a.tmp: {reason}")
        );
        let plain = anyhow::anyhow!("no such file").context("reading x");
        assert_eq!(error_line(&plain), "reading x: no such file");
    }
}
