//! The command line's options of each experiment, as clap parses them, and the one
//! conversion of each into the runner's options. The bounds are the runner's: it checks
//! them once, for the command line and the Python binding alike, and names the option.

use std::path::PathBuf;

#[cfg(feature = "full")]
use clap::builder::TypedValueParser as _;

use runner::taxi::TaxiOptions;
#[cfg(feature = "full")]
use runner::{
    cartpole::CartPoleOptions,
    evaluate::{EnvId, EvalPolicy, EvaluateOptions, FixedPolicy},
    highway::{DEFAULT_CHECKPOINT_EVERY, HighwayOptions, runs::ShieldTraining},
    intersection::IntersectionOptions,
    planner::{DEFAULT_BUDGETS, PlannerOptions},
    scenarios::ScenariosOptions,
};

/// Options of `reproduce taxi`.
#[derive(Debug, Clone, clap::Args)]
pub struct TaxiArgs {
    /// The run folder.
    #[arg(long, default_value = "results/taxi")]
    pub out: PathBuf,
    /// Seed of the training run; evaluation uses seeds derived from it.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Training episodes (the study's 100,000 unless changed, for smoke runs).
    #[arg(long)]
    pub episodes: Option<usize>,
    /// Evaluation episodes per agent (the study's 100).
    #[arg(long, default_value_t = 100)]
    pub eval_episodes: usize,
}

impl TaxiArgs {
    /// The run's options.
    pub fn options(&self) -> TaxiOptions {
        TaxiOptions {
            out: self.out.clone(),
            seed: self.seed,
            episodes: self.episodes,
            eval_episodes: self.eval_episodes,
        }
    }
}

/// Options of `reproduce cartpole`.
#[cfg(feature = "full")]
#[derive(Debug, Clone, clap::Args)]
pub struct CartPoleArgs {
    /// The run folder.
    #[arg(long, default_value = "results/cartpole")]
    pub out: PathBuf,
    /// Seed of the run.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Training episodes at most (the study's 1000 unless changed).
    #[arg(long)]
    pub episodes: Option<usize>,
    /// Final greedy evaluation episodes.
    #[arg(long, default_value_t = 100)]
    pub eval_episodes: usize,
    /// Change one hyperparameter of the `study_cartpole()` preset (`--set batch_size=32`); repeatable.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub overrides: Vec<String>,
}

#[cfg(feature = "full")]
impl CartPoleArgs {
    /// The run's options.
    pub fn options(&self) -> CartPoleOptions {
        CartPoleOptions {
            out: self.out.clone(),
            seed: self.seed,
            episodes: self.episodes,
            eval_episodes: self.eval_episodes,
            overrides: self.overrides.clone(),
        }
    }
}

/// Options of `reproduce highway-*` and `reproduce highway`.
#[cfg(feature = "full")]
#[derive(Debug, Clone, clap::Args)]
pub struct HighwayArgs {
    /// The run folder (default `results/<experiment>`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Seed of the first training seed; the others follow it.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Training seeds, trained in parallel.
    #[arg(long, default_value_t = 3)]
    pub seeds: u64,
    /// Training steps per seed instead of the run's number (for quick runs).
    #[arg(long)]
    pub steps: Option<u64>,
    /// Evaluation episodes per seed (default: 100 for the study's runs, 300 for highway-best).
    #[arg(long)]
    pub eval_episodes: Option<usize>,
    /// Change one hyperparameter of the agent's preset (`--set batch_size=32`); repeatable.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub overrides: Vec<String>,
    /// Change one key of the training env's config, a JSON value (`--env-set lanes_count=3`); repeatable.
    #[arg(long = "env-set", value_name = "KEY=VALUE")]
    pub env_overrides: Vec<String>,
    /// Checkpoint each seed every this many steps, at an episode end; 0 never.
    #[arg(long, default_value_t = DEFAULT_CHECKPOINT_EVERY)]
    pub checkpoint_every: u64,
    /// Continue an interrupted run from the checkpoints in its folder.
    #[arg(long)]
    pub resume: bool,
    /// Stop at the first checkpoint after this step, as an interruption would (for testing --resume).
    #[arg(long, hide = true)]
    pub stop_after: Option<u64>,
    /// Train behind the safety shield, storing each vetoed action as a failing transition with this reward.
    #[arg(long, value_name = "REWARD", conflicts_with = "shield_teacher")]
    pub shielded_training: Option<f32>,
    /// Train with the shield as a teacher: the agent's actions are executed, and each one the shield judges unsafe is also stored as a failing transition with this reward.
    #[arg(long, value_name = "REWARD")]
    pub shield_teacher: Option<f32>,
    /// Validate the greedy agent every this many steps and evaluate the best one; 0 never. DQN runs only: highway-best validates after each imitation round and refuses it.
    #[arg(long)]
    pub validate_every: Option<u64>,
    /// Threads to train and evaluate on (default: one per core); the results do not depend on it.
    #[arg(long)]
    pub threads: Option<usize>,
}

#[cfg(feature = "full")]
impl HighwayArgs {
    /// The run's options; `--shielded-training` and `--shield-teacher` (which clap lets
    /// through one at a time) are the one choice of how the shield trains.
    pub fn options(&self) -> HighwayOptions {
        let shield_training = match (self.shielded_training, self.shield_teacher) {
            (Some(veto_reward), _) => Some(ShieldTraining {
                guard: true,
                veto_reward,
            }),
            (None, Some(veto_reward)) => Some(ShieldTraining {
                guard: false,
                veto_reward,
            }),
            (None, None) => None,
        };
        HighwayOptions {
            out: self.out.clone(),
            seed: self.seed,
            seeds: self.seeds,
            steps: self.steps,
            eval_episodes: self.eval_episodes,
            overrides: self.overrides.clone(),
            env_overrides: self.env_overrides.clone(),
            checkpoint_every: self.checkpoint_every,
            resume: self.resume,
            stop_after: self.stop_after,
            shield_training,
            validate_every: self.validate_every,
            threads: self.threads,
        }
    }
}

/// Options of `reproduce highway-planner`.
#[cfg(feature = "full")]
#[derive(Debug, Clone, clap::Args)]
pub struct PlannerArgs {
    /// The run folder.
    #[arg(long, default_value = "results/highway-planner")]
    pub out: PathBuf,
    /// Seed of the run: the evaluation episodes start at its evaluation seed.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Evaluation episodes per budget.
    #[arg(long, default_value_t = 300)]
    pub episodes: u64,
    /// The budgets in env steps per decision, comma-separated (each 5 to 1,000,000).
    #[arg(long, value_delimiter = ',', default_values_t = DEFAULT_BUDGETS)]
    pub budgets: Vec<usize>,
}

#[cfg(feature = "full")]
impl PlannerArgs {
    /// The run's options.
    pub fn options(&self) -> PlannerOptions {
        PlannerOptions {
            out: self.out.clone(),
            seed: self.seed,
            episodes: self.episodes,
            budgets: self.budgets.clone(),
        }
    }
}

/// Options of `reproduce scenarios`.
#[cfg(feature = "full")]
#[derive(Debug, Clone, clap::Args)]
pub struct ScenariosArgs {
    /// The run folder.
    #[arg(long, default_value = "results/scenarios")]
    pub out: PathBuf,
    /// Seed of the run: the episodes start at its evaluation seed.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Episodes per id and policy.
    #[arg(long, default_value_t = runner::scenarios::DEFAULT_EPISODES)]
    pub episodes: u64,
    /// The planner's budget in env steps per decision (5 to 1,000,000).
    #[arg(long, default_value_t = runner::scenarios::DEFAULT_BUDGET)]
    pub budget: usize,
    /// The scenario ids to play, comma-separated; every one by default.
    #[arg(long, value_delimiter = ',')]
    pub ids: Vec<String>,
}

#[cfg(feature = "full")]
impl ScenariosArgs {
    /// The run's options.
    pub fn options(&self) -> ScenariosOptions {
        ScenariosOptions {
            out: self.out.clone(),
            seed: self.seed,
            episodes: self.episodes,
            budget: self.budget,
            ids: self.ids.clone(),
        }
    }
}

/// Options of `reproduce intersection-best`.
#[cfg(feature = "full")]
#[derive(Debug, Clone, clap::Args)]
pub struct IntersectionArgs {
    /// The run folder.
    #[arg(long, default_value = "results/intersection-best")]
    pub out: PathBuf,
    /// The first training seed; the seeds are consecutive from it.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Training seeds.
    #[arg(long, default_value_t = 3)]
    pub seeds: u64,
    /// Labels (collected policy steps) per seed.
    #[arg(long, default_value_t = runner::intersection::DEFAULT_LABELS)]
    pub labels: u64,
    /// Fresh evaluation episodes per seed, and of each fixed policy.
    #[arg(long, default_value_t = runner::intersection::DEFAULT_EVAL_EPISODES)]
    pub eval_episodes: u64,
    /// Threads (the result does not depend on it); all the CPU's by default.
    #[arg(long)]
    pub threads: Option<usize>,
    /// A change of the network's config or, for a key of the imitation (rounds,
    /// teacher_budget, teacher_share, updates_per_round, learning_rate, labels), of the
    /// imitation, as `key=value` (the value in JSON); repeatable.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub overrides: Vec<String>,
    /// Change one key of the network's env config, a JSON value (`--env-set
    /// 'observation={...}'`); repeatable. The fixed policies play the default config.
    #[arg(long = "env-set", value_name = "KEY=VALUE")]
    pub env_overrides: Vec<String>,
    /// Env steps of DQN after the imitation, from the imitated network; 0 for none.
    #[arg(long, default_value_t = 0)]
    pub finetune_steps: u64,
}

#[cfg(feature = "full")]
impl IntersectionArgs {
    /// The run's options.
    pub fn options(&self) -> IntersectionOptions {
        IntersectionOptions {
            out: self.out.clone(),
            seed: self.seed,
            seeds: self.seeds,
            labels: self.labels,
            eval_episodes: self.eval_episodes,
            threads: self.threads,
            overrides: self.overrides.clone(),
            env_overrides: self.env_overrides.clone(),
            finetune_steps: self.finetune_steps,
        }
    }
}

/// Options of `evaluate`.
#[cfg(feature = "full")]
#[derive(Debug, Clone, clap::Args)]
pub struct EvaluateArgs {
    /// The environment.
    #[arg(long, value_parser = clap::builder::PossibleValuesParser::new(EnvId::all().into_iter().map(EnvId::name))
        .try_map(|name| name.parse::<EnvId>()))]
    pub env: EnvId,
    /// `random`, `idle`, `actions:A,B,C` (the last action repeated; restarted every episode)
    /// or `planner[:BUDGET]` (highway: tree search on copies of the env, BUDGET env steps per
    /// decision, default 100).
    #[arg(long, required_unless_present = "agent", conflicts_with = "agent")]
    pub policy: Option<FixedPolicy>,
    /// A saved DQN agent (a `model_seed*` folder of a run) to play greedily.
    #[arg(long)]
    pub agent: Option<PathBuf>,
    /// Pass every action through the safety shield (highway envs).
    #[arg(long)]
    pub shield: bool,
    /// Episodes to play.
    #[arg(long, default_value_t = 100)]
    pub episodes: u64,
    /// Seed of the first episode and of the policy's generator.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// An environment config as a JSON object (a highway-env config dict for highway).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Where to write the summary (printed to stdout as well).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Write an animated GIF of the first episode (highway and scenario envs).
    #[arg(long)]
    pub gif: Option<PathBuf>,
}

#[cfg(feature = "full")]
impl EvaluateArgs {
    /// The evaluation's options: exactly one of `--policy` and `--agent` (as clap lets
    /// through) is what plays.
    pub fn options(&self) -> anyhow::Result<EvaluateOptions> {
        let policy = match (&self.agent, &self.policy) {
            (Some(dir), None) => EvalPolicy::Agent(dir.clone()),
            (None, Some(p)) => EvalPolicy::Fixed(p.clone()),
            _ => anyhow::bail!("give one of --policy and --agent"),
        };
        Ok(EvaluateOptions {
            env: self.env,
            policy,
            shield: self.shield,
            episodes: self.episodes,
            seed: self.seed,
            config: self.config.clone(),
            gif: self.gif.clone(),
        })
    }
}
