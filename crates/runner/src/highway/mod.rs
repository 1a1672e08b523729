//! Experiment 3 of the study: DQN, then Double DQN, then a reshaped reward on highway-env's
//! highway-v0 (its Table 3.1 and Figure 3.3.1), evaluated also in its other traffic
//! configuration (appendix III.2) and against fixed policies; and `highway-best`, a
//! network taught by the planner ([`imitation`]).
//!
//! [`run`] reads top to bottom: configs, seeds trained one per thread, evaluation, output.
//! The run table is in [`runs`], the typed results in [`metrics`], the figures and tables
//! in [`output`].

pub mod imitation;
pub mod metrics;
pub mod output;
pub(crate) mod parallel;
pub mod runs;

use std::path::PathBuf;
use std::time::Instant;

use agent_dqn::{DqnConfig, GreedyPolicy};
use anyhow::{Context, Result, bail};
use env_highway::{CrashAndSpeed, Driving, HighwayConfig, HighwayEnv, MetaAction};
use rl_core::{Env, EnvPolicy, Episode, FnPolicy, RandomPolicy, rng_from_seed};
use safety_shield::{SafetyShield, ShieldConfig, ShieldedPolicy};
use serde_json::{Value, json};

use crate::narrate::{Narrator, say};
use crate::plot::{Series, line_chart};
use crate::report::{
    Expected, JsonLines, Summary, create_run_dir, write_atomic, write_json, write_sealed_json,
};
use crate::rollout::{Measures, play};
use crate::seeds::{self, TrainSeeds};
use crate::tensorboard::EventWriter;
use crate::train::{
    CheckpointPlan, Guard, Hooks, NoStop, Outcome, TrainObserver, TrainPlan, TrainProgress,
    Trained, Unobserved, Validation, train,
};
use imitation::Imitation;
use metrics::{Baselines, EvalConfigs, HighwayMetrics};
use runs::{DQN_VALIDATION_EPISODES, Run, ShieldTraining, Trainer};

/// The study's other configuration (appendix III.2) runs 1000 s episodes; evaluation
/// caps them here so that 100 episodes per seed stay within seconds.
pub const EVAL_CONFIG_DURATION: f64 = 200.0;
/// `vehicles_density` of the denser road an imitation run is also evaluated on.
pub const DENSE_TRAFFIC: f64 = 1.5;
/// Steps between checkpoints unless told otherwise.
pub const DEFAULT_CHECKPOINT_EVERY: u64 = 10_000;
pub use crate::MAX_EVAL_EPISODES;
/// The most seeds a run trains.
pub const MAX_SEEDS: u64 = 1024;
/// The most threads a run takes.
pub const MAX_THREADS: usize = 1024;

/// The options of a highway run as its caller gives them (the command line's `reproduce
/// highway-*`, the Python binding's keywords); [`HighwayPlan::new`] works out the rest and
/// checks them.
#[derive(Debug, Clone, PartialEq)]
pub struct HighwayOptions {
    /// The run folder (default `results/<experiment>`).
    pub out: Option<PathBuf>,
    /// Seed of the first training seed; the others follow it.
    pub seed: u64,
    /// Training seeds, trained in parallel: 1 to [`MAX_SEEDS`].
    pub seeds: u64,
    /// Training steps per seed instead of the run's number (for quick runs).
    pub steps: Option<u64>,
    /// Evaluation episodes per seed (default: 100 for the study's runs, 300 for highway-best).
    pub eval_episodes: Option<usize>,
    /// Changes to the agent's preset, each `key=value` with a JSON value (`batch_size=32`).
    pub overrides: Vec<String>,
    /// Changes to the training env's config, each `key=value` with a JSON value
    /// (`lanes_count=3`).
    pub env_overrides: Vec<String>,
    /// Checkpoint each seed every this many steps, at an episode end; 0 never.
    pub checkpoint_every: u64,
    /// Continue an interrupted run from the checkpoints in its folder.
    pub resume: bool,
    /// Stop at the first checkpoint after this step, as an interruption would (for testing
    /// resuming).
    pub stop_after: Option<u64>,
    /// Train with the safety shield, as a guard or a teacher, instead of the run's way.
    pub shield_training: Option<ShieldTraining>,
    /// Validate the greedy agent every this many steps and evaluate the best one; 0 never.
    /// DQN runs only: highway-best validates after each imitation round and refuses it.
    pub validate_every: Option<u64>,
    /// Threads to train and evaluate on, 1 to [`MAX_THREADS`] (default: one per core); the
    /// results do not depend on it.
    pub threads: Option<usize>,
}

impl HighwayOptions {
    /// The defaults (the command line's) with the run folder `out`.
    pub fn new(out: PathBuf) -> Self {
        HighwayOptions {
            out: Some(out),
            seed: 0,
            seeds: 3,
            steps: None,
            eval_episodes: None,
            overrides: Vec::new(),
            env_overrides: Vec::new(),
            checkpoint_every: DEFAULT_CHECKPOINT_EVERY,
            resume: false,
            stop_after: None,
            shield_training: None,
            validate_every: None,
            threads: None,
        }
    }

    /// The run folder: `--out`, or `results/<name>`.
    pub fn out_for(&self, name: &str) -> PathBuf {
        self.out
            .clone()
            .unwrap_or_else(|| PathBuf::from("results").join(name))
    }
}

/// The highway-env config keys that define the reward.
pub const REWARD_KEYS: &[&str] = &[
    "collision_reward",
    "right_lane_reward",
    "high_speed_reward",
    "lane_change_reward",
    "reward_speed_range",
    "normalize_reward",
];

/// The env configs of a run: training, highway-v0's default reward, the study's other
/// traffic, and the further ones an imitation run is evaluated on.
#[derive(Debug, Clone, PartialEq)]
pub struct EnvConfigs {
    /// Training, with the run's reward.
    pub train: HighwayConfig,
    /// The training config under highway-v0's default reward.
    pub default_reward: HighwayConfig,
    /// The study's other traffic (appendix III.2).
    pub other_traffic: HighwayConfig,
    /// highway-fast-v0 with the run's observation.
    pub highway_fast: HighwayConfig,
    /// The training config with `vehicles_density` 1.5.
    pub dense: HighwayConfig,
}

impl EnvConfigs {
    /// `--env-set` reward keys change training only; the others (observation, traffic) also
    /// the evaluation configs, which must show the agent what it was trained to read. The
    /// keys are routed as `--set`'s are ([`crate::overrides::route`]); the values are read
    /// by [`HighwayConfig::updated`], whose errors name the key and what it allows.
    fn new(run: &Run, env_overrides: &[String]) -> Result<Self> {
        let base = HighwayConfig::highway_v0().updated(&run.env_changes)?;
        let Value::Object(mut env_keys) = base.to_json() else {
            bail!("the env config is not an object")
        };
        let reward_keys: serde_json::Map<String, Value> = REWARD_KEYS
            .iter()
            .filter_map(|key| env_keys.remove_entry(*key))
            .collect();
        let [env_changes, reward_changes] = crate::overrides::route(
            "--env-set",
            env_overrides,
            [("", &env_keys), ("reward (training only)", &reward_keys)],
        )?;
        let default_reward = base.updated(&Value::Object(env_changes))?;
        let train = default_reward
            .clone()
            .updated(&run.reward_changes)?
            .updated(&Value::Object(reward_changes))?;
        let other_traffic = default_reward.clone().updated(&json!({
            "lanes_count": 3, "vehicles_count": 50, "vehicles_density": 1.0, "duration": EVAL_CONFIG_DURATION}))?;
        let observation = json!({"observation": default_reward.to_json()["observation"].clone()});
        let highway_fast = HighwayConfig::highway_fast_v0().updated(&observation)?;
        let dense = train
            .clone()
            .updated(&json!({"vehicles_density": DENSE_TRAFFIC}))?;
        // Every config derives from these two.
        for config in [&train, &default_reward] {
            config.require_one_controlled("a highway DQN run")?;
        }
        Ok(EnvConfigs {
            train,
            default_reward,
            other_traffic,
            highway_fast,
            dense,
        })
    }
}

/// The safety shield between the agent and the env during training, as a guard (its
/// replacement is executed) or a teacher (it only judges the agent's proposal).
#[derive(Debug, Clone)]
struct ShieldGuard {
    shield: SafetyShield,
    mode: Option<ShieldTraining>,
}

impl Guard<HighwayEnv> for ShieldGuard {
    fn check(&mut self, env: &HighwayEnv, proposed: usize) -> (usize, bool) {
        match self.mode {
            None => (proposed, false),
            Some(ShieldTraining { guard: true, .. }) => {
                let executed = self.shield.act(env, proposed);
                (executed, executed != proposed)
            }
            Some(ShieldTraining { guard: false, .. }) => {
                (proposed, !self.shield.assess(env, proposed).safe)
            }
        }
    }
}

/// Plays `episodes` episodes of `policy` in `config` from the seeds after `seed`.
fn evaluate_in(
    config: &HighwayConfig,
    policy: &mut impl EnvPolicy<HighwayEnv>,
    episodes: usize,
    seed: u64,
) -> Result<Vec<Episode<Driving>>> {
    let mut env = HighwayEnv::new(config.clone())?;
    let mut rng = rng_from_seed(seed);
    play(&mut env, policy, episodes, seed, &mut rng, CrashAndSpeed)
}

/// Like [`evaluate_in`], with every action passed through a fresh safety shield first;
/// also returns the share of decisions the shield changed.
fn evaluate_shielded(
    config: &HighwayConfig,
    policy: &mut GreedyPolicy,
    episodes: usize,
    seed: u64,
) -> Result<(Vec<Episode<Driving>>, f64)> {
    let mut shielded = ShieldedPolicy::new(policy, SafetyShield::new(ShieldConfig::default())?);
    let outcomes = evaluate_in(config, &mut shielded, episodes, seed)?;
    Ok((outcomes, shielded.shield.stats().intervention_rate()))
}

/// Trains every seed of `plan` by DQN, on the plan's threads; each seed is deterministic
/// on its own.
fn train_seeds<W>(
    plan: &HighwayPlan,
    shield_training: Option<ShieldTraining>,
    validate_every: Option<u64>,
    watcher: &W,
    narrator: &dyn Narrator,
) -> Result<(Vec<Trained>, f64)>
where
    W: Sync + ?Sized,
    for<'w> &'w W: TrainObserver,
{
    let (dqn, train_env, seeds, steps) = (&plan.dqn, &plan.envs.train, &plan.seeds, plan.steps);
    let progress = TrainProgress::new(narrator, steps * seeds.len() as u64);
    let threads = plan.threads.min(seeds.len());
    let context = json!({"experiment": plan.run.name, "env": train_env.to_json(), "dqn": dqn,
                         "shield_training": shield_training.map(|s| format!("{s:?}"))});
    let plan_of = |seed: u64| TrainPlan {
        seeds: TrainSeeds::highway(seed),
        steps,
        max_episodes: None,
        checkpoint: (plan.checkpoints.every > 0).then(|| CheckpointPlan {
            dir: plan.checkpoint_dir(seed),
            every: plan.checkpoints.every,
            resume: plan.checkpoints.resume,
            stop_after: plan.checkpoints.stop_after,
        }),
        context: context.clone(),
        veto_reward: shield_training.map(|s| s.veto_reward),
        validation: validate_every.map(|every| Validation {
            every,
            episodes: DQN_VALIDATION_EPISODES,
            first_seed: seeds::highway_validation(seed),
        }),
        start_from: None,
    };
    let guard = ShieldGuard {
        shield: SafetyShield::new(ShieldConfig::default())?,
        mode: shield_training,
    };
    let started = Instant::now();
    let outcomes = parallel::train_seeds(seeds, threads, |seed, failed| {
        let hooks = Hooks {
            guard: guard.clone(),
            measure: CrashAndSpeed,
            stop: NoStop,
        };
        let mut observer = parallel::UnlessFailed {
            inner: (&progress, watcher),
            failed,
        };
        train(
            dqn,
            || Ok(HighwayEnv::new(train_env.clone())?),
            &plan_of(seed),
            hooks,
            &mut observer,
        )
    });
    let seconds = started.elapsed().as_secs_f64();
    progress.finish();
    let mut trained = Vec::new();
    for outcome in outcomes? {
        match outcome {
            Outcome::Finished(t) => trained.push(*t),
            Outcome::Stopped { at } => bail!(
                "stopped at the checkpoint of step {at}, as --stop-after asked; continue with --resume"
            ),
        }
    }
    trained.sort_by_key(|r| r.seed);
    Ok((trained, seconds))
}

/// Trains every seed by imitation of the planner, one seed after the other, each
/// collecting on `threads` threads; `watcher` hears each round's validation and the
/// checkpoint written after it.
fn imitate_seeds<W>(
    plan: &HighwayPlan,
    im: &Imitation,
    rounds: &imitation::ImitationPlan,
    watcher: &W,
    narrator: &dyn Narrator,
) -> Result<(Vec<Trained>, f64)>
where
    W: Sync + ?Sized,
    for<'w> &'w W: TrainObserver,
{
    let (dqn, train_env, threads) = (&plan.dqn, &plan.envs.train, plan.threads);
    let probe = HighwayEnv::new(train_env.clone())?;
    let obs_dim = probe.observation_space().shape().iter().product::<usize>();
    let n_actions = probe.action_space().n;
    let started = Instant::now();
    let mut trained = Vec::new();
    let context = json!({"experiment": plan.run.name, "env": train_env.to_json(), "dqn": dqn,
                         "imitation": im, "labels": plan.steps});
    for &seed in &plan.seeds {
        let agent = agent_dqn::Dqn::new(dqn.clone(), obs_dim, n_actions)?;
        let checkpoints = (plan.checkpoints.every > 0).then(|| imitation::RoundCheckpoints {
            dir: plan.checkpoint_dir(seed),
            resume: plan.checkpoints.resume,
            context: context.clone(),
        });
        let out = imitation::imitate(
            agent.network().clone(),
            || Ok(HighwayEnv::new(train_env.clone())?),
            rounds,
            seed,
            threads,
            checkpoints.as_ref(),
            |round, labels, m, secs| {
                let mut watcher = watcher;
                watcher.validated(seed, labels as u64, m.mean_return)?;
                say!(
                    narrator,
                    "  seed {seed}, round {}/{}: validation return {:.2}, crashes {:.1}%, {:.1} m/s ({secs:.0} s)",
                    round + 1,
                    rounds.rounds,
                    m.mean_return,
                    100.0 * m.crash_rate,
                    m.mean_speed
                );
                if let Some(c) = &checkpoints {
                    watcher.checkpoint(seed, labels as u64, &c.dir)?;
                }
                Ok(())
            },
        )?;
        let mut agent = agent;
        agent.set_networks(out.last)?;
        trained.push(Trained {
            seed,
            agent,
            episodes: out.episodes,
            seconds: out.seconds,
            steps_here: out.labels - out.resumed_at.unwrap_or(0),
            resumed_from: out.resumed_at,
            validations: out.validations,
            best: Some(out.best),
        });
    }
    Ok((trained, started.elapsed().as_secs_f64()))
}

/// Everything the evaluation of the trained seeds gathers.
#[derive(Default)]
struct Evaluations {
    eval: Vec<Episode<Driving>>,
    eval_per_seed: Vec<Measures>,
    eval_shielded: Vec<Episode<Driving>>,
    interventions: Vec<f64>,
    eval_default: Vec<Episode<Driving>>,
    eval_default_shielded: Vec<Episode<Driving>>,
    eval_other: Vec<Episode<Driving>>,
    random: Vec<Episode<Driving>>,
    idle: Vec<Episode<Driving>>,
    slower: Vec<Episode<Driving>>,
    eval_fast: Vec<Episode<Driving>>,
    eval_dense: Vec<Episode<Driving>>,
}

/// Evaluates every trained seed on fresh episodes: in the trained config, with and without
/// the shield, under highway-v0's default reward as a common measure, in the study's other
/// traffic, and the fixed policies beside it.
fn evaluate_seeds(
    trained: &[Trained],
    envs: &EnvConfigs,
    episodes: usize,
    further: bool,
    threads: usize,
) -> Result<Evaluations> {
    let per_seed = parallel::map_on_threads(trained.len(), threads, |i| {
        evaluate_seed(&trained[i], envs, episodes, further)
    })?;
    let mut e = Evaluations::default();
    for s in per_seed {
        e.eval_per_seed.push(Measures::of(&s.eval));
        e.eval.extend(s.eval);
        e.eval_shielded.extend(s.eval_shielded);
        e.interventions.extend(s.interventions);
        e.eval_default.extend(s.eval_default);
        e.eval_default_shielded.extend(s.eval_default_shielded);
        e.eval_other.extend(s.eval_other);
        e.random.extend(s.random);
        e.idle.extend(s.idle);
        e.slower.extend(s.slower);
        e.eval_fast.extend(s.eval_fast);
        e.eval_dense.extend(s.eval_dense);
    }
    Ok(e)
}

/// One seed's part of [`evaluate_seeds`]; where the default-reward config is the training
/// config, its episodes are the training config's, not played twice. `further` adds always
/// SLOWER, highway-fast-v0 and denser traffic (an imitation run's table).
fn evaluate_seed(
    r: &Trained,
    envs: &EnvConfigs,
    episodes: usize,
    further: bool,
) -> Result<Evaluations> {
    let probe = HighwayEnv::new(envs.train.clone())?;
    let idle_action = probe
        .action_index(MetaAction::Idle)
        .context("IDLE is always available")?;
    let slower_action = probe
        .action_index(MetaAction::Slower)
        .context("SLOWER is always available")?;
    let action_space = *probe.action_space();
    let mut greedy = GreedyPolicy::new(r.agent.network().clone());
    let s = seeds::highway_eval(r.seed);
    let mut e = Evaluations {
        eval: evaluate_in(&envs.train, &mut greedy, episodes, s)?,
        ..Evaluations::default()
    };
    let (shielded, rate) = evaluate_shielded(&envs.train, &mut greedy, episodes, s)?;
    e.eval_shielded = shielded;
    e.interventions.push(rate);
    if envs.default_reward == envs.train {
        e.eval_default = e.eval.clone();
        e.eval_default_shielded = e.eval_shielded.clone();
    } else {
        e.eval_default = evaluate_in(&envs.default_reward, &mut greedy, episodes, s)?;
        e.eval_default_shielded =
            evaluate_shielded(&envs.default_reward, &mut greedy, episodes, s)?.0;
    }
    e.eval_other = evaluate_in(&envs.other_traffic, &mut greedy, episodes, s)?;
    e.random = evaluate_in(
        &envs.train,
        &mut RandomPolicy::new(action_space),
        episodes,
        s,
    )?;
    e.idle = evaluate_in(
        &envs.train,
        &mut FnPolicy(|_: &Vec<f32>| idle_action),
        episodes,
        s,
    )?;
    if further {
        e.slower = evaluate_in(
            &envs.train,
            &mut FnPolicy(|_: &Vec<f32>| slower_action),
            episodes,
            s,
        )?;
        e.eval_fast = evaluate_in(&envs.highway_fast, &mut greedy, episodes, s)?;
        e.eval_dense = evaluate_in(&envs.dense, &mut greedy, episodes, s)?;
    }
    Ok(e)
}

/// The run's typed metrics from its trained seeds, curves and evaluations.
fn collect_metrics(
    trained: &[Trained],
    curves: &[Vec<(f64, f64)>],
    e: Evaluations,
    seeds: Vec<u64>,
    steps: u64,
    train_seconds: f64,
    selected_steps: Vec<u64>,
) -> HighwayMetrics {
    let steps_here: u64 = trained.iter().map(|r| r.steps_here).sum();
    let (first, last) = output::curve_ends(curves);
    let (eval, random, idle) = (
        Measures::of(&e.eval),
        Measures::of(&e.random),
        Measures::of(&e.idle),
    );
    HighwayMetrics {
        mean_curve: output::mean_curve(curves)
            .iter()
            .map(|&(x, m, lo, hi)| [x, m, lo, hi])
            .collect(),
        train_steps: steps,
        seeds,
        train_seconds,
        train_steps_per_second: steps_here as f64 / train_seconds,
        train_episodes: trained.iter().map(|r| r.episodes.len()).sum(),
        validations: trained.iter().map(|r| r.validations.clone()).collect(),
        selected_steps,
        first_window_mean_return: first,
        last_window_mean_return: last,
        learning_gain: last - first,
        eval,
        eval_per_seed: e.eval_per_seed,
        eval_shielded: Measures::of(&e.eval_shielded),
        shield_intervention_rate: e.interventions.iter().sum::<f64>()
            / e.interventions.len() as f64,
        shielded_speed_drop: Measures::of(&e.eval_default).mean_speed
            - Measures::of(&e.eval_default_shielded).mean_speed,
        eval_default_reward: Measures::of(&e.eval_default),
        eval_default_reward_shielded: Measures::of(&e.eval_default_shielded),
        eval_configs: EvalConfigs {
            study_appendix_iii_2: Measures::of(&e.eval_other),
            highway_fast_v0: (!e.eval_fast.is_empty()).then(|| Measures::of(&e.eval_fast)),
            dense: (!e.eval_dense.is_empty()).then(|| Measures::of(&e.eval_dense)),
        },
        eval_minus_random_return: eval.mean_return - random.mean_return,
        eval_minus_idle_return: eval.mean_return - idle.mean_return,
        baselines: Baselines {
            random,
            idle,
            slower: (!e.slower.is_empty()).then(|| Measures::of(&e.slower)),
        },
    }
}

/// A run's checkpoints: written every this many steps (never at 0), resumed from, and
/// (for the tests of resuming) where to stop as an interruption would.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Checkpoints {
    /// Steps between checkpoints; 0 never.
    pub every: u64,
    /// Continue from the checkpoints in the run folder.
    pub resume: bool,
    /// Stop at the first checkpoint after this step.
    pub stop_after: Option<u64>,
}

/// A highway run with every option worked out and checked, once: what [`run_plan`]
/// executes. The command line and the Python binding build it with [`HighwayPlan::new`].
#[derive(Debug, Clone)]
pub struct HighwayPlan {
    /// The run this is a plan of.
    pub run: Run,
    /// The run folder.
    pub out: PathBuf,
    /// The training seeds, in order.
    pub seeds: Vec<u64>,
    /// Training steps per seed (labels, for an imitation run).
    pub steps: u64,
    /// Evaluation episodes per seed.
    pub eval_episodes: usize,
    /// Threads to train and evaluate on.
    pub threads: usize,
    /// The agent's config (an imitation run's network and batch size).
    pub dqn: DqnConfig,
    /// The env configs.
    pub envs: EnvConfigs,
    /// How the networks are trained, with the caller's changes.
    pub trainer: Trainer,
    /// An imitation run's rounds, worked out from `trainer` once; `None` for a DQN run.
    pub rounds: Option<imitation::ImitationPlan>,
    /// Checkpoints (DQN runs; an imitation run keeps none).
    pub checkpoints: Checkpoints,
}

impl HighwayPlan {
    /// The folder of training seed `seed`'s checkpoint, DQN's or the imitation's.
    pub fn checkpoint_dir(&self, seed: u64) -> PathBuf {
        self.out.join("checkpoints").join(format!("seed{seed}"))
    }

    /// The plan of `run` under `args`, or why `args` are refused: every bound is checked
    /// here, each error names the option and what is allowed. In an imitation run a
    /// `--set` key of [`Imitation`] changes the imitation, any other the network's config.
    pub fn new(run: &Run, args: &HighwayOptions) -> Result<Self> {
        // The one check of every count, for the command line and the binding alike.
        crate::count_within("seeds", args.seeds, MAX_SEEDS)?;
        if args.steps == Some(0) {
            bail!("steps = 0: allowed: at least 1");
        }
        if let Some(n) = args.eval_episodes {
            crate::count_within("eval_episodes", n, MAX_EVAL_EPISODES)?;
        }
        if let Some(n) = args.threads {
            crate::count_within("threads", n, MAX_THREADS)?;
        }
        let steps = args.steps.unwrap_or(run.steps);
        let envs = EnvConfigs::new(run, &args.env_overrides)?;
        let (dqn, trainer, rounds) = match run.trainer {
            Trainer::Imitation(im) => {
                imitation_refusals(args)?;
                let (dqn, im) =
                    crate::overrides::apply_pair(&run.dqn, &im, "imitation", &args.overrides)?;
                dqn.validate()?;
                let rounds = imitation::ImitationPlan::new(
                    &im,
                    &dqn,
                    steps,
                    imitation::episode_steps(HighwayEnv::new(envs.train.clone())?),
                )?;
                (dqn, Trainer::Imitation(im), Some(rounds))
            }
            Trainer::Dqn {
                shield_training,
                validate_every,
            } => {
                let dqn: DqnConfig = crate::overrides::apply(&run.dqn, &args.overrides)?;
                dqn.validate()?;
                let validate_every = match args.validate_every {
                    Some(0) => None,
                    Some(every) => Some(every),
                    None => validate_every,
                };
                let shield_training = args.shield_training.or(shield_training);
                let trainer = Trainer::Dqn {
                    shield_training,
                    validate_every,
                };
                (dqn, trainer, None)
            }
        };
        let threads = args.threads.unwrap_or_else(|| {
            std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get)
        });
        Ok(HighwayPlan {
            run: run.clone(),
            out: args.out_for(run.name),
            seeds: seeds::consecutive(args.seed, args.seeds as usize).collect(),
            steps,
            eval_episodes: args.eval_episodes.unwrap_or(run.eval_episodes),
            threads,
            dqn,
            envs,
            trainer,
            rounds,
            checkpoints: Checkpoints {
                every: args.checkpoint_every,
                resume: args.resume,
                stop_after: args.stop_after,
            },
        })
    }
}

/// The options an imitation run cannot honour, refused with the reason.
fn imitation_refusals(args: &HighwayOptions) -> Result<()> {
    if args.stop_after.is_some() {
        bail!(
            "highway-best checkpoints after every imitation round: --stop-after applies to \
             the DQN runs only"
        );
    }
    if args.shield_training.is_some() {
        bail!(
            "highway-best's teacher is the planner: --shielded-training and --shield-teacher \
             apply to the DQN runs only"
        );
    }
    if args.validate_every.is_some() {
        bail!(
            "highway-best validates after every imitation round: --validate-every applies to the DQN runs only"
        );
    }
    Ok(())
}

/// Trains the run on every seed, evaluates and writes the run folder, telling `narrator`.
pub fn run(
    run: &Run,
    args: &HighwayOptions,
    narrator: &dyn Narrator,
) -> Result<Summary<HighwayMetrics>> {
    run_plan(&HighwayPlan::new(run, args)?, &Unobserved, narrator)
}

/// Trains, evaluates and writes the run folder of `plan`. `watcher` is told how every
/// seed's training goes (from the seed's thread: each seed trains on one), and an error
/// from it stops the run; `narrator` hears the run's account and progress.
pub fn run_plan<W>(
    plan: &HighwayPlan,
    watcher: &W,
    narrator: &dyn Narrator,
) -> Result<Summary<HighwayMetrics>>
where
    W: Sync + ?Sized,
    for<'w> &'w W: TrainObserver,
{
    let started = Instant::now();
    let run = &plan.run;
    let expected = Expected::parse(run.expected, run.name)?;
    let (out, envs, steps) = (&plan.out, &plan.envs, plan.steps);
    let _lock = create_run_dir(out)?;
    let seeds = plan.seeds.clone();
    write_json(
        &out.join("config.json"),
        &json!({"experiment": run.name, "about": run.about, "seeds": seeds, "train_steps": steps,
                "eval_episodes_per_seed": plan.eval_episodes, "env": envs.train.to_json(),
                "eval_configs": {"default": envs.default_reward.to_json(), "study_appendix_iii_2": envs.other_traffic.to_json()},
                "dqn": plan.dqn, "shield_training": plan.trainer.shield_training(),
                "imitation": plan.trainer.imitation(),
                "validate_every": plan.trainer.validate_every()}),
    )?;

    // Training.
    say!(
        narrator,
        "{}: {} ({} seeds, {steps} steps each)",
        run.name,
        run.about,
        seeds.len()
    );
    let (mut trained, train_seconds) = match (&plan.trainer, &plan.rounds) {
        (Trainer::Imitation(im), Some(rounds)) => {
            imitate_seeds(plan, im, rounds, watcher, narrator)?
        }
        (Trainer::Imitation(_), None) => {
            bail!("an imitation plan without its rounds: build the plan with HighwayPlan::new")
        }
        (
            Trainer::Dqn {
                shield_training,
                validate_every,
            },
            _,
        ) => train_seeds(plan, *shield_training, *validate_every, watcher, narrator)?,
    };
    // With validation, each seed is evaluated with its best-validated network.
    let mut selected_steps = Vec::new();
    for r in &mut trained {
        if let Some(best) = r.best.take() {
            selected_steps.push(best.step);
            r.agent.set_networks(best.network)?;
        }
    }
    let steps_here: u64 = trained.iter().map(|r| r.steps_here).sum();
    say!(
        narrator,
        "trained {} seeds x {steps} steps in {train_seconds:.1} s ({:.0} steps/s over all threads{})",
        trained.len(),
        steps_here as f64 / train_seconds,
        if trained.iter().any(|r| r.resumed_from.is_some()) {
            ", resumed from checkpoints"
        } else {
            ""
        }
    );

    // Training records, models, and evaluation on fresh seeds.
    write_training_records(out, run.name, &trained, &envs.train)?;
    let further = plan.trainer.imitation().is_some();
    let e = evaluate_seeds(&trained, envs, plan.eval_episodes, further, plan.threads)?;
    if run.gifs
        && let Some(r) = trained.first()
    {
        output::write_gifs(
            out,
            &envs.train,
            &r.agent,
            seeds::highway_eval(r.seed),
            narrator,
        )?;
        let picture = out.join(output::ATTENTION_PICTURE);
        if output::write_attention_picture(
            &picture,
            &envs.train,
            r.agent.network(),
            seeds::highway_eval(r.seed),
        )? {
            say!(
                narrator,
                "drew where the network looks in {}",
                picture.display()
            );
        }
    }

    // Output.
    let curves = output::learning_curves(&trained, steps);
    output::draw_curves(&out.join("reward_curve.svg"), run.name, &curves)?;
    let metrics = collect_metrics(
        &trained,
        &curves,
        e,
        seeds,
        steps,
        train_seconds,
        selected_steps,
    );
    let summary = Summary::new(
        run.name,
        &expected,
        metrics,
        started.elapsed().as_secs_f64(),
    )?;
    // The summary is the last file written: a run with one is complete.
    let per_seed = output::per_seed_table(&summary.metrics);
    write_atomic(&out.join("per_seed.md"), per_seed.as_bytes())?;
    write_json(&out.join("summary.json"), &summary)?;
    output::say_table(&summary.metrics, narrator);
    say!(narrator, "\nper seed:\n{per_seed}");
    summary.say_checks(narrator);
    say!(narrator, "results in {}", out.display());
    Ok(summary)
}

/// Each seed's episodes as JSON lines and TensorBoard scalars, and its model with the env it
/// was trained on.
fn write_training_records(
    out: &std::path::Path,
    name: &str,
    trained: &[Trained],
    train_env: &HighwayConfig,
) -> Result<()> {
    let mut metrics_lines = JsonLines::create(&out.join("metrics.jsonl"))?;
    let mut board = EventWriter::create(&out.join("tensorboard"), name)?;
    for r in trained {
        for e in &r.episodes {
            let mut line = serde_json::to_value(e).context("serialising an episode")?;
            line["seed"] = json!(r.seed);
            metrics_lines.write(&line)?;
            board.scalar(&format!("seed{}/episode_return", r.seed), e.step, e.ret)?;
            board.scalar(
                &format!("seed{}/episode_length", r.seed),
                e.step,
                e.length as f64,
            )?;
        }
        for &(step, score) in &r.validations {
            board.scalar(&format!("seed{}/validation_return", r.seed), step, score)?;
        }
        let model_dir = out.join(format!("model_seed{}", r.seed));
        r.agent.save(&model_dir).context("saving a model")?;
        write_sealed_json(
            &model_dir.join(crate::evaluate::AGENT_ENV_FILE),
            &train_env.to_json(),
        )?;
    }
    metrics_lines.finish()?;
    board.finish()?;
    Ok(())
}

/// `reproduce highway`: the three runs, each in `<out>/<run>/`, then one figure of their
/// training curves (like the study's Figure 3.3.1) and a table of the measures they share.
pub fn run_all(
    args: &HighwayOptions,
    narrator: &dyn Narrator,
) -> Result<Summary<std::collections::BTreeMap<String, HighwayMetrics>>> {
    let started = Instant::now();
    let out = args.out_for("highway");
    let _lock = create_run_dir(&out)?;
    let mut summaries = Vec::new();
    for r in runs::runs() {
        let sub = HighwayOptions {
            out: Some(out.join(r.name)),
            ..args.clone()
        };
        summaries.push((r.name, run(&r, &sub, narrator)?));
        say!(narrator);
    }

    let mut series = Vec::new();
    for (colour, (name, summary)) in summaries.iter().enumerate() {
        let curve = &summary.metrics.mean_curve;
        let mut line = Series::line(*name, curve.iter().map(|p| (p[0], p[1])).collect(), colour);
        line.band = curve.iter().map(|p| (p[0], p[2], p[3])).collect();
        series.push(line);
    }
    line_chart(
        &out.join("reward_curves.svg"),
        "highway-v0: training return per episode (mean over seeds, band from lowest to highest seed)",
        "training step",
        "episode return (each run's own reward)",
        &series,
    )?;

    let table_runs: Vec<(&str, &HighwayMetrics)> =
        summaries.iter().map(|(n, s)| (*n, &s.metrics)).collect();
    let table = output::common_measures_table(&table_runs);
    write_atomic(&out.join("table.md"), table.as_bytes())?;
    say!(narrator, "the three runs on a common measure:\n{table}");

    let summary = Summary::combine("highway", &summaries, started.elapsed().as_secs_f64());
    write_json(&out.join("summary.json"), &summary)?;
    say!(
        narrator,
        "{}: {} of 3 runs passed their checks; results in {}",
        if summary.passed { "PASSED" } else { "FAILED" },
        summaries.iter().filter(|(_, s)| s.passed).count(),
        out.display()
    );
    Ok(summary)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn with_set(items: &[&str]) -> HighwayOptions {
        HighwayOptions {
            overrides: items.iter().map(|s| s.to_string()).collect(),
            ..HighwayOptions::new(PathBuf::from("unused"))
        }
    }

    #[test]
    fn an_imitation_run_s_set_keys_change_the_imitation_or_the_network() {
        let best = runs::best();
        let c = HighwayPlan::new(
            &best,
            &with_set(&["margin_gap=8", "learning_rate=0.001", "batch_size=64"]),
        )
        .unwrap();
        let im = *c.trainer.imitation().unwrap();
        assert_eq!(im.margin_gap, 8.0);
        // A key both have is the imitation's: its learning rate is the one used.
        assert_eq!(im.learning_rate, 1e-3);
        assert_eq!(c.dqn.learning_rate, best.dqn.learning_rate);
        assert_eq!(c.dqn.batch_size, 64);
        assert_eq!(im.rounds, best.trainer.imitation().unwrap().rounds);

        let err = HighwayPlan::new(&best, &with_set(&["margin_gapp=8"]))
            .err()
            .unwrap()
            .to_string();
        assert!(
            err.contains("`margin_gapp`") && err.contains("margin_ttc"),
            "{err}"
        );
        for bad in [
            "teacher_share=1.5",
            "rounds=0",
            "learning_rate=-1",
            "margin_ttc=-2",
        ] {
            assert!(HighwayPlan::new(&best, &with_set(&[bad])).is_err(), "{bad}");
        }
    }

    #[test]
    fn a_library_caller_s_counts_are_checked_as_the_command_line_s() {
        let run = runs::by_name("highway-ddqn").unwrap();
        let base = HighwayOptions::new(PathBuf::from("unused"));
        assert!(HighwayPlan::new(&run, &base).is_ok());
        for (args, says) in [
            (
                HighwayOptions {
                    seeds: 0,
                    ..base.clone()
                },
                "seeds = 0",
            ),
            (
                HighwayOptions {
                    seeds: MAX_SEEDS + 1,
                    ..base.clone()
                },
                "seeds = 1025",
            ),
            (
                HighwayOptions {
                    steps: Some(0),
                    ..base.clone()
                },
                "steps = 0",
            ),
            (
                HighwayOptions {
                    eval_episodes: Some(0),
                    ..base.clone()
                },
                "eval_episodes = 0",
            ),
            (
                HighwayOptions {
                    eval_episodes: Some(MAX_EVAL_EPISODES + 1),
                    ..base.clone()
                },
                "eval_episodes = 100001",
            ),
            (
                HighwayOptions {
                    threads: Some(0),
                    ..base.clone()
                },
                "threads = 0",
            ),
            (
                HighwayOptions {
                    threads: Some(MAX_THREADS + 1),
                    ..base.clone()
                },
                "threads = 1025",
            ),
        ] {
            let err = HighwayPlan::new(&run, &args).unwrap_err().to_string();
            assert!(err.starts_with(says), "{err}");
        }
    }

    #[test]
    fn a_plan_works_out_the_trainer_once() {
        let run = runs::by_name("highway-ddqn").unwrap();
        let base = HighwayOptions::new(PathBuf::from("unused"));
        let plan = |args: &HighwayOptions| HighwayPlan::new(&run, args).unwrap().trainer;
        assert_eq!(plan(&base), Trainer::DQN);
        // 0 is never, as training reads it and config.json records it.
        let never = HighwayOptions {
            validate_every: Some(0),
            ..base.clone()
        };
        assert_eq!(plan(&never).validate_every(), None);
        let every = HighwayOptions {
            validate_every: Some(500),
            shield_training: Some(ShieldTraining {
                guard: false,
                veto_reward: -1.0,
            }),
            ..base.clone()
        };
        assert_eq!(
            plan(&every),
            Trainer::Dqn {
                shield_training: Some(ShieldTraining {
                    guard: false,
                    veto_reward: -1.0
                }),
                validate_every: Some(500),
            }
        );
        let p = HighwayPlan::new(&run, &base).unwrap();
        assert_eq!(
            (p.seeds, p.steps, p.eval_episodes),
            (vec![0, 1, 2], 20_000, 100)
        );
        assert!(p.rounds.is_none());
        // An imitation run's rounds are worked out with the plan, from the changed settings.
        let best = HighwayPlan::new(&runs::best(), &with_set(&["rounds=4"])).unwrap();
        let rounds = best.rounds.expect("an imitation plan has its rounds");
        assert_eq!(rounds.rounds, 4);
        assert_eq!(
            rounds.episodes_per_round as u64,
            best.steps.div_ceil(4).div_ceil(40)
        );
        assert!(p.threads >= 1);
        let best = runs::best();
        for refused in [
            HighwayOptions {
                validate_every: Some(500),
                ..base.clone()
            },
            HighwayOptions {
                shield_training: Some(ShieldTraining {
                    guard: true,
                    veto_reward: -1.0,
                }),
                ..base.clone()
            },
            HighwayOptions {
                stop_after: Some(100),
                ..base.clone()
            },
        ] {
            let err = HighwayPlan::new(&best, &refused).unwrap_err().to_string();
            assert!(err.contains("highway-best"), "{err}");
        }
    }

    #[test]
    fn a_dqn_run_s_set_keys_are_the_network_s_alone() {
        let run = runs::by_name("highway-ddqn").unwrap();
        let c = HighwayPlan::new(&run, &with_set(&["double_q=false"])).unwrap();
        assert!(!c.dqn.double_q && c.trainer.imitation().is_none());
        let err = HighwayPlan::new(&run, &with_set(&["margin_gap=8"]))
            .err()
            .unwrap()
            .to_string();
        assert!(
            err.contains("`margin_gap`") && !err.contains("of the imitation"),
            "{err}"
        );
    }

    #[test]
    fn env_set_reward_keys_change_training_alone_and_the_others_every_config() {
        let run = runs::by_name("highway-reward").unwrap();
        let items = [
            "lanes_count=3".to_string(),
            "collision_reward = -2".to_string(),
        ];
        let envs = EnvConfigs::new(&run, &items).unwrap();
        for config in [&envs.train, &envs.default_reward, &envs.dense] {
            assert_eq!(config.lanes_count, 3);
        }
        assert_eq!(envs.train.collision_reward, -2.0);
        let default = HighwayConfig::highway_v0().collision_reward;
        assert_eq!(envs.default_reward.collision_reward, default);
        assert_eq!(envs.other_traffic.collision_reward, default);

        let error =
            |item: &str| format!("{:#}", EnvConfigs::new(&run, &[item.into()]).err().unwrap());
        let err = error("lane_count=3");
        assert!(
            err.contains("unknown config key `lane_count`")
                && err.contains("lanes_count")
                && err.contains("and of the reward (training only): collision_reward"),
            "{err}"
        );
        let err = error("lanes_count=x");
        assert!(
            err.contains("`lanes_count`: must be a non-negative integer"),
            "{err}"
        );
        let err = error("collision_reward=abc");
        assert!(
            err.contains("`collision_reward`") && err.contains("f64"),
            "{err}"
        );
        let err = error("observation={\"type\": \"Pixels\"}");
        assert!(
            err.contains("`observation.type`") && err.contains("OccupancyGrid"),
            "{err}"
        );
        assert_eq!(
            error("lanes_count"),
            "`--env-set lanes_count`: expected key=value"
        );
    }
}
