//! The planner as a teacher: imitation with data aggregation (DAgger, Ross, Gordon and
//! Bagnell 2011) of [`highway_planner::Planner`] by a Q-network that sees only the
//! observation.
//!
//! Round 0 lets the planner drive and records what it saw; every later round lets the
//! network drive (the planner takes over a step with probability `teacher_share^round`),
//! and the planner labels every state the network visits. Each label is the planner's
//! value of every action ([`highway_planner::Plan::values`]; an action the env does not
//! offer, such as LANE_LEFT in the leftmost lane, does what IDLE does and gets IDLE's
//! value), or only its chosen action; after each round the network is fitted to all the
//! labels so far ([`agent_dqn::Supervised`]), then validated greedily, and the best
//! validated network is kept.
//!
//! The planner knows the scene's exact future, so it drives at 30 m/s through gaps that
//! only exact prediction makes safe; a network that imitates it a step late crashes. So
//! the teacher keeps margins: it takes the best-valued action among those after which a
//! safety shield with wider margins than the default finds a safe continuation
//! ([`safety_shield::SafetyShield::assess`]), and the value labels of the other actions are
//! lowered by a penalty. `docs/reproduction.md` has the measurements behind this.
//!
//! Episodes of a round are played on every thread at once, each from its own reset seed
//! and generator, with the network fixed for the round, so the result does not depend on
//! the number of threads.
//!
//! The envs the planner can teach on are the [`Classroom`]s: highway-v0's own
//! [`HighwayEnv`], where the teacher may keep the shield's margins, and any scenario's
//! [`AnyScenarioEnv`] (the intersection's `reproduce intersection-best`), where the planner
//! teaches alone.

use std::time::Instant;

use std::path::{Path, PathBuf};

use agent_dqn::{DqnConfig, GreedyPolicy, LabelSet, QNetwork, Supervised, Targets};
use anyhow::{Context, Result, bail};
use env_highway::scenarios::any::{AnyScenarioEnv, ScenarioDriving};
use env_highway::{CrashAndSpeed, Driving, HighwayEnv, MetaAction};
use highway_planner::{Plannable, Planner, PlannerConfig};
use rand::RngExt;
use rl_core::{
    BoxSpace, Discrete, Env, EnvPolicy, Episode, Policy, Rng, StepObserver, play_episode,
    rng_from_seed,
};
use safety_shield::{SafetyShield, ShieldConfig};
use serde::{Deserialize, Serialize};

use crate::report::{read_sealed_json, write_sealed_json};
use crate::rollout::{Measures, play};
use crate::seeds::{self, TrainSeeds};
use crate::train::{BEST_FILE, Best, EpisodeRecord, replace_checkpoint, save_best};

/// How a run imitates the planner: the run's DQN config gives the network (layers,
/// dueling, initialisation) and the batch size.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Imitation {
    /// Rounds of collection and fitting; each collects about `steps / rounds` labels.
    pub rounds: usize,
    /// The planner's budget per label \[env steps\] (`PlannerConfig::with_budget`).
    pub teacher_budget: usize,
    /// The planner drives a step of round `k` with probability `teacher_share^k`.
    pub teacher_share: f64,
    /// Gradient steps after each round.
    pub updates_per_round: usize,
    /// Adam's learning rate.
    pub learning_rate: f32,
    /// What the network learns from the planner.
    pub labels: Labels,
    /// The margins the teacher keeps: among the actions after which the safety shield's
    /// look-ahead keeps at least this bumper gap \[m\] ...
    pub margin_gap: f64,
    /// ... and this time-to-collision \[s\], it takes the one the planner values most
    /// (any action, when none keeps them).
    pub margin_ttc: f64,
    /// Each action that breaks the margins has its value label lowered by this much, so
    /// the network learns to keep them too.
    pub unsafe_penalty: f64,
    /// The futures each label is planned in: 1, the env's own (the planner knows what the
    /// env will draw); more, as many copies whose draws ([`Classroom::other_future`]) are
    /// fresh, the values averaged, so that the label does not count on what no observation
    /// shows (a vehicle about to be spawned, the way one will turn).
    #[serde(default = "one_future")]
    pub futures: usize,
}

fn one_future() -> usize {
    1
}

/// The most futures per label.
pub const MAX_FUTURES: usize = 64;

/// What the network is fitted to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Labels {
    /// The planner's value of every action (mean squared error).
    Values,
    /// The planner's action (cross-entropy).
    Actions,
}

/// The settings of one imitation run.
#[derive(Debug, Clone)]
pub struct ImitationPlan {
    /// Rounds of collection and fitting (round 0: the planner drives).
    pub rounds: usize,
    /// Episodes played per round.
    pub episodes_per_round: usize,
    /// The teacher.
    pub teacher: PlannerConfig,
    /// What the network learns from each label.
    pub labels: Labels,
    /// The planner drives a step of round `k` with probability `teacher_share^k`.
    pub teacher_share: f64,
    /// Gradient steps after each round.
    pub updates_per_round: usize,
    /// Labels per gradient step.
    pub batch_size: usize,
    /// Adam's learning rate.
    pub learning_rate: f32,
    /// Greedy validation episodes after each round.
    pub validation_episodes: usize,
    /// Margins the teacher keeps: it takes the best of the actions a shield with these
    /// settings judges safe (all, when none is), and each unsafe action's value label is
    /// lowered by `unsafe_penalty`.
    pub margins: Option<ShieldConfig>,
    /// See `margins`.
    pub unsafe_penalty: f64,
    /// The futures each label is planned in ([`Imitation::futures`]).
    pub futures: usize,
}

impl ImitationPlan {
    /// The plan of a run's [`Imitation`] settings for about `labels` labels in all, with
    /// `dqn`'s batch size, on an env whose episodes last at most `episode_steps` policy
    /// steps (40 on highway-v0): each round plays `labels / rounds / episode_steps`
    /// episodes, rounded up.
    pub fn new(im: &Imitation, dqn: &DqnConfig, labels: u64, episode_steps: u64) -> Result<Self> {
        if im.rounds == 0 {
            bail!("an imitation run needs at least one round");
        }
        let teacher = PlannerConfig::with_budget(im.teacher_budget);
        teacher.validate()?;
        if !(im.unsafe_penalty.is_finite() && im.unsafe_penalty >= 0.0) {
            bail!(
                "imitation unsafe_penalty = {}: allowed: a finite number >= 0",
                im.unsafe_penalty
            );
        }
        if !(0.0..=1.0).contains(&im.teacher_share) {
            bail!(
                "imitation teacher_share = {}: allowed: a probability in [0, 1]",
                im.teacher_share
            );
        }
        if !(im.learning_rate.is_finite() && im.learning_rate > 0.0) {
            bail!(
                "imitation learning_rate = {}: allowed: a finite number > 0",
                im.learning_rate
            );
        }
        ShieldConfig {
            min_gap: im.margin_gap,
            min_ttc: im.margin_ttc,
            ..ShieldConfig::default()
        }
        .validate()?;
        crate::count_within("imitation futures", im.futures, MAX_FUTURES)?;
        let per_round = labels.div_ceil(im.rounds as u64);
        Ok(ImitationPlan {
            rounds: im.rounds,
            episodes_per_round: per_round.div_ceil(episode_steps.max(1)).max(1) as usize,
            teacher,
            labels: im.labels,
            teacher_share: im.teacher_share,
            updates_per_round: im.updates_per_round,
            batch_size: dqn.batch_size,
            learning_rate: im.learning_rate,
            validation_episodes: ROUND_VALIDATION_EPISODES,
            margins: Some(ShieldConfig {
                min_gap: im.margin_gap,
                min_ttc: im.margin_ttc,
                ..ShieldConfig::default()
            }),
            unsafe_penalty: im.unsafe_penalty,
            futures: im.futures,
        })
    }
}

/// Greedy validation episodes after each round: the network alone plays them in
/// well under a second, so there are more than a DQN run's validations have.
pub const ROUND_VALIDATION_EPISODES: usize = 100;

/// Policy steps of an episode of `env` from a reset, its time limit as the planner counts
/// it: what [`ImitationPlan::new`] sizes a round's episodes by.
pub fn episode_steps<E: Plannable>(mut env: E) -> u64 {
    env.reset(Some(0));
    env.steps_left() as u64
}

/// An env the planner teaches on: copies it plans on, and the crash and speed record of
/// every episode.
pub trait Classroom:
    Plannable + Env<ObsSpace = BoxSpace<Vec<f32>>, ActSpace = Discrete> + Send
{
    /// What each collected and validation episode records.
    type Observer: StepObserver<Self, Record = Driving> + Copy + Send + Sync;
    /// The record keeper.
    const OBSERVER: Self::Observer;
    /// The env as the safety shield reads it, where it can (highway-v0's road): the
    /// teacher's margins need it.
    fn shield_view(&self) -> Option<&HighwayEnv>;
    /// Refuses a config of more than one controlled vehicle, naming `what` needs one.
    fn require_one_controlled(&self, what: &str) -> Result<()>;
    /// A copy of the scene whose later draws come from `seed`; `None` where the env draws
    /// nothing as it runs (highway-v0: its future is its scene's).
    fn other_future(&self, seed: u64) -> Option<Self>;
}

impl Classroom for HighwayEnv {
    type Observer = CrashAndSpeed;
    const OBSERVER: CrashAndSpeed = CrashAndSpeed;
    fn shield_view(&self) -> Option<&HighwayEnv> {
        Some(self)
    }
    fn require_one_controlled(&self, what: &str) -> Result<()> {
        Ok(self.config().require_one_controlled(what)?)
    }
    fn other_future(&self, _seed: u64) -> Option<Self> {
        None
    }
}

impl Classroom for AnyScenarioEnv {
    type Observer = ScenarioDriving;
    const OBSERVER: ScenarioDriving = ScenarioDriving;
    fn shield_view(&self) -> Option<&HighwayEnv> {
        None
    }
    fn require_one_controlled(&self, what: &str) -> Result<()> {
        Ok(AnyScenarioEnv::require_one_controlled(self, what)?)
    }
    fn other_future(&self, seed: u64) -> Option<Self> {
        let mut copy = self.clone();
        copy.reseed_draws(seed);
        Some(copy)
    }
}

/// What one imitation run produced.
#[derive(Debug)]
pub struct Imitated {
    /// The best validated network.
    pub best: Best,
    /// The network after the last round.
    pub last: QNetwork,
    /// Every collected episode (its step is the labels gathered so far at its end).
    pub episodes: Vec<EpisodeRecord>,
    /// Every validation: (labels so far, mean greedy return).
    pub validations: Vec<(u64, f64)>,
    /// Labels gathered (one per env step of collection).
    pub labels: u64,
    /// Wall time \[s\] (since the resumption, for a resumed run).
    pub seconds: f64,
    /// Of it, in collection (planner and env) \[s\].
    pub collect_seconds: f64,
    /// The labels of the checkpoint it resumed from, if it did.
    pub resumed_at: Option<u64>,
}

/// One episode's labels and outcome.
struct Collected {
    data: LabelSet,
    outcome: Episode<Driving>,
}

/// The planner's values as a full row over the env's actions, unavailable ones at IDLE's value.
fn value_row<E: Plannable>(env: &E, values: &[(usize, f64)], n: usize) -> Vec<f32> {
    let idle = env
        .meta_index(MetaAction::Idle)
        .and_then(|i| values.iter().find(|(a, _)| *a == i))
        .map_or(0.0, |&(_, v)| v);
    let mut row = vec![idle as f32; n];
    for &(a, v) in values {
        row[a] = v as f32;
    }
    row
}

/// The planner with the margins it keeps.
struct Teacher {
    planner: Planner,
    shield: Option<SafetyShield>,
    unsafe_penalty: f64,
    futures: usize,
}

impl Teacher {
    /// The planner's plan in `env`'s own future, or, with several futures, the mean of
    /// the values over copies of the scene with fresh draws (seeded from `rng`) and the
    /// best of them.
    fn plan<E: Classroom>(&self, env: &E, rng: &mut Rng) -> highway_planner::Plan {
        if self.futures == 1 {
            return self.planner.plan(env);
        }
        let k = self.futures as f64;
        // `imitate` refuses several futures on an env without draws.
        let Some(first) = env.other_future(rng.random()) else {
            return self.planner.plan(env);
        };
        let mut mean = self.planner.plan(&first);
        for v in &mut mean.values {
            v.1 /= k;
        }
        for _ in 1..self.futures {
            let Some(copy) = env.other_future(rng.random()) else {
                return self.planner.plan(env);
            };
            for (m, (a, v)) in mean.values.iter_mut().zip(self.planner.plan(&copy).values) {
                debug_assert_eq!(m.0, a, "the same scene offers the same actions");
                m.1 += v / k;
            }
        }
        let mut best = f64::NEG_INFINITY;
        for &(a, v) in &mean.values {
            if v > best {
                best = v;
                mean.action = a;
            }
        }
        mean
    }

    /// The teacher's action in `env`'s scene and its value of every available action:
    /// the plan's, or, with margins, the best-valued action that keeps them, the
    /// others' values lowered by the penalty (unchanged when no action keeps them).
    fn label<E: Classroom>(&self, env: &E, rng: &mut Rng) -> (usize, Vec<(usize, f64)>) {
        let mut plan = self.plan(env, rng);
        let mut action = plan.action;
        // `imitate` refuses margins on an env the shield cannot read.
        if let (Some(shield), Some(env)) = (&self.shield, env.shield_view()) {
            let safe: Vec<bool> = plan
                .values
                .iter()
                .map(|&(a, _)| shield.assess(env, a).safe)
                .collect();
            if safe.iter().any(|&s| s) {
                let mut best = f64::NEG_INFINITY;
                for (&(a, v), &ok) in plan.values.iter().zip(&safe) {
                    if ok && v > best {
                        best = v;
                        action = a;
                    }
                }
                for ((_, v), ok) in plan.values.iter_mut().zip(safe) {
                    if !ok {
                        *v -= self.unsafe_penalty;
                    }
                }
            }
        }
        (action, plan.values)
    }
}

/// The policy of a collection episode: the teacher labels every state; the network
/// drives, or the teacher with probability `teacher_drives` (always without a network).
/// Public only as the bound of [`imitate`]: it is a policy on every [`Classroom`].
pub struct Collector<'a> {
    teacher: &'a Teacher,
    network: Option<GreedyPolicy>,
    teacher_drives: f64,
    data: LabelSet,
}

impl std::fmt::Debug for Collector<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Collector")
            .field("teacher_drives", &self.teacher_drives)
            .field("labels", &self.data.actions.len())
            .finish_non_exhaustive()
    }
}

impl Collector<'_> {
    fn decide<E: Classroom>(&mut self, env: &E, obs: &[f32], rng: &mut Rng) -> usize {
        let (teacher, values) = self.teacher.label(env, rng);
        self.data.obs.extend_from_slice(obs);
        self.data
            .values
            .extend(value_row(env, &values, env.action_space().n));
        self.data.actions.push(teacher);
        match &mut self.network {
            Some(net) if !rng.random_bool(self.teacher_drives) => net.act(&obs, rng),
            _ => teacher,
        }
    }
}

// One impl per env: a generic one would overlap rl-core's impl for every `Policy`.
macro_rules! collect_on {
    ($($env:ty),*) => {$(
        impl EnvPolicy<$env> for Collector<'_> {
            fn act_in(&mut self, env: &$env, obs: &Vec<f32>, rng: &mut Rng) -> usize {
                self.decide(env, obs, rng)
            }
        }
    )*};
}
collect_on!(HighwayEnv, AnyScenarioEnv);

/// Where an imitation run keeps a checkpoint after every round, and whether it resumes
/// from the one there.
#[derive(Debug, Clone)]
pub struct RoundCheckpoints {
    /// The checkpoint folder (written beside itself and swapped in, as a DQN run's).
    pub dir: PathBuf,
    /// Continue from the checkpoint in `dir`, if there is one.
    pub resume: bool,
    /// What makes it this run's: a checkpoint of another context is refused.
    pub context: serde_json::Value,
}

/// The imitation's own file in a checkpoint (beside the fit's, `agent_dqn`'s).
const ROUNDS_FILE: &str = "imitation.json";
/// Identifies its layout.
const ROUNDS_FORMAT: &str = "experiments-imitation-v1";

/// Everything of an imitation run after a round but the fit, its labels, its generator
/// and the best network, which have files of their own. No wall-clock time: a resumed
/// run's checkpoints are the uninterrupted run's, byte for byte.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct RoundsState {
    format: String,
    seed: u64,
    context: serde_json::Value,
    #[serde(flatten)]
    rounds: Rounds,
    /// The best validation's labels and score.
    best: (u64, f64),
}

/// How far an imitation run has come: nothing at its start.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
struct Rounds {
    /// Rounds finished.
    rounds_done: usize,
    /// Collection episodes played.
    episode_index: u64,
    episodes: Vec<EpisodeRecord>,
    validations: Vec<(u64, f64)>,
}

/// Writes a round's checkpoint into `<dir>.tmp`, then swaps it in for `dir`.
fn save_round(
    dir: &Path,
    fit: &Supervised,
    data: &LabelSet,
    rng: &Rng,
    best: &Best,
    state: &RoundsState,
) -> Result<()> {
    replace_checkpoint(dir, |tmp| {
        fit.save_checkpoint(tmp, data, rng)
            .with_context(|| format!("writing a checkpoint in {}", tmp.display()))?;
        save_best(tmp, best)?;
        write_sealed_json(&tmp.join(ROUNDS_FILE), state)
    })
}

/// What a round's checkpoint restores.
type Restored = (Supervised, LabelSet, Rng, Best, Rounds);

/// Reads the checkpoint in `c.dir` (or the previous one, if an interruption fell between
/// the two renames of [`save_round`]); `None` if there is none. A checkpoint of another
/// run, or whose parts disagree, is refused with the reason.
fn load_round(
    c: &RoundCheckpoints,
    seed: u64,
    shape: &agent_dqn::NetworkShape,
) -> Result<Option<Restored>> {
    let Some(dir) = rl_io::recover_dir(&c.dir)? else {
        return Ok(None);
    };
    let path = dir.join(ROUNDS_FILE);
    let state: RoundsState = serde_json::from_str(&read_sealed_json(&path)?)
        .with_context(|| format!("{} is not an imitation checkpoint", path.display()))?;
    let refuse = |what: &str, found: String, wanted: String| -> Result<()> {
        bail!(
            "the checkpoint in {} is of another run: its {what} is {found}, this run's is {wanted}",
            dir.display()
        )
    };
    if state.format != ROUNDS_FORMAT {
        refuse("format", state.format.clone(), ROUNDS_FORMAT.into())?;
    }
    if state.seed != seed {
        refuse("seed", state.seed.to_string(), seed.to_string())?;
    }
    if state.context != c.context {
        refuse(
            "configuration",
            state.context.to_string(),
            c.context.to_string(),
        )?;
    }
    let (fit, data, rng) = Supervised::load_checkpoint(&dir)
        .with_context(|| format!("reading the checkpoint in {}", dir.display()))?;
    let labels = state.rounds.episodes.last().map_or(0, |e| e.step);
    if fit.network().shape() != shape || data.len() as u64 != labels {
        bail!(
            "the checkpoint in {} is inconsistent: its fit has {} labels of a {} network, its \
             rounds {labels} labels of a {shape} network",
            dir.display(),
            data.len(),
            fit.network().shape()
        );
    }
    let mut network = fit.network().clone();
    network
        .load_safetensors(&dir.join(BEST_FILE))
        .with_context(|| format!("reading the best network in {}", dir.display()))?;
    let best = Best {
        step: state.best.0,
        score: state.best.1,
        network,
    };
    Ok(Some((fit, data, rng, best, state.rounds)))
}

/// Imitates the planner with a network starting from `network`, on envs made by
/// `make_env`; after each round's validation, checkpoints (with `checkpoints`) and calls
/// `on_round(round, labels so far, validation, seconds)`, whose error stops it.
pub fn imitate<E: Classroom>(
    network: QNetwork,
    make_env: impl Fn() -> Result<E> + Sync,
    plan: &ImitationPlan,
    seed: u64,
    threads: usize,
    checkpoints: Option<&RoundCheckpoints>,
    mut on_round: impl FnMut(usize, usize, &Measures, f64) -> Result<()>,
) -> Result<Imitated>
where
    for<'a> Collector<'a>: EnvPolicy<E>,
{
    let probe = make_env()?;
    probe.require_one_controlled("imitation of the planner")?;
    if plan.futures > 1 && probe.other_future(0).is_none() {
        bail!(
            "imitation futures = {}: this env draws nothing as it runs, so its one future is \
             the scene's; allowed: 1",
            plan.futures
        );
    }
    if plan.margins.is_some() && probe.shield_view().is_none() {
        bail!(
            "the teacher's margins are the safety shield's, which reads highway-v0's road only: \
             on this env the planner teaches without them"
        );
    }
    let started = Instant::now();
    let train_seeds = TrainSeeds::highway(seed);
    let teacher = Teacher {
        planner: Planner::new(plan.teacher)?,
        shield: plan.margins.map(SafetyShield::new).transpose()?,
        unsafe_penalty: plan.unsafe_penalty,
        futures: plan.futures,
    };
    let env_dim: usize = probe.observation_space().shape().iter().product();
    let env_actions = probe.action_space().n;
    let shape = network.shape().clone();
    if (shape.obs_dim, shape.n_actions) != (env_dim, env_actions) {
        bail!(
            "the network takes {} inputs and gives {} action values, but the env has \
             observations of {env_dim} values and {env_actions} actions",
            shape.obs_dim,
            shape.n_actions
        );
    }
    let restored = match checkpoints {
        Some(c) if c.resume => load_round(c, seed, &shape)?,
        _ => None,
    };
    let resumed_at = restored.as_ref().map(|r| r.1.len() as u64);
    let (mut fit, mut data, mut rng, mut best, done) = match restored {
        Some((fit, data, rng, best, done)) => (fit, data, rng, Some(best), done),
        None => (
            Supervised::new(network, plan.learning_rate, Some(10.0))?,
            LabelSet::default(),
            rng_from_seed(train_seeds.generator),
            None,
            Rounds::default(),
        ),
    };
    let (dim, n) = (shape.obs_dim, shape.n_actions);
    let (mut episodes, mut validations) = (done.episodes, done.validations);
    let mut collect_seconds = 0.0;
    let mut episode_index = done.episode_index;

    for round in done.rounds_done..plan.rounds {
        let t0 = Instant::now();
        let driver = (round > 0).then(|| fit.network().clone());
        let teacher_drives = plan.teacher_share.powi(round as i32);
        let first = episode_index;
        let collected = super::parallel::map_on_threads(plan.episodes_per_round, threads, |k| {
            let mut env = make_env()?;
            let e = first + k as u64;
            let mut collector = Collector {
                teacher: &teacher,
                network: driver.clone().map(GreedyPolicy::new),
                teacher_drives,
                data: LabelSet::default(),
            };
            let mut rng = rng_from_seed(train_seeds.episode_generator(e));
            let obs = env.reset(Some(train_seeds.episode(e)));
            let outcome = play_episode(
                &mut env,
                &mut collector,
                obs,
                &mut rng,
                usize::MAX,
                E::OBSERVER,
            )?;
            Ok(Collected {
                data: collector.data,
                outcome,
            })
        })?;
        episode_index += plan.episodes_per_round as u64;
        collect_seconds += t0.elapsed().as_secs_f64();
        for c in collected {
            data.obs.extend(c.data.obs);
            data.values.extend(c.data.values);
            data.actions.extend(c.data.actions);
            episodes.push(EpisodeRecord {
                step: data.actions.len() as u64,
                ret: c.outcome.episode_return,
                crashed: c.outcome.record.crashed,
                length: c.outcome.length as u64,
            });
        }

        // Fit on every label so far.
        let rows = data.actions.len();
        let batch = plan.batch_size.min(rows);
        let (mut obs, mut values, mut actions) = (
            Vec::with_capacity(batch * dim),
            Vec::with_capacity(batch * n),
            Vec::with_capacity(batch),
        );
        for _ in 0..plan.updates_per_round {
            obs.clear();
            values.clear();
            actions.clear();
            for _ in 0..batch {
                let i = rng.random_range(0..rows);
                obs.extend_from_slice(&data.obs[i * dim..(i + 1) * dim]);
                values.extend_from_slice(&data.values[i * n..(i + 1) * n]);
                actions.push(data.actions[i]);
            }
            let targets = match plan.labels {
                Labels::Values => Targets::Values(&values),
                Labels::Actions => Targets::Actions(&actions),
            };
            fit.fit(&obs, batch, targets)?;
        }

        // Validate.
        let mut env = make_env()?;
        let mut greedy = GreedyPolicy::new(fit.network().clone());
        let first_seed = seeds::highway_validation(seed);
        let outcomes = play(
            &mut env,
            &mut greedy,
            plan.validation_episodes,
            first_seed,
            &mut rng_from_seed(first_seed),
            E::OBSERVER,
        )?;
        let m = Measures::of(&outcomes);
        validations.push((rows as u64, m.mean_return));
        if best.as_ref().is_none_or(|b| m.mean_return > b.score) {
            best = Some(Best {
                step: rows as u64,
                score: m.mean_return,
                network: fit.network().clone(),
            });
        }
        if let (Some(c), Some(b)) = (checkpoints, &best) {
            let state = RoundsState {
                format: ROUNDS_FORMAT.into(),
                seed,
                context: c.context.clone(),
                rounds: Rounds {
                    rounds_done: round + 1,
                    episode_index,
                    episodes: episodes.clone(),
                    validations: validations.clone(),
                },
                best: (b.step, b.score),
            };
            save_round(&c.dir, &fit, &data, &rng, b, &state)?;
        }
        on_round(round, rows, &m, started.elapsed().as_secs_f64())?;
    }
    let Some(best) = best else {
        bail!("an imitation run needs at least one round");
    };
    Ok(Imitated {
        best,
        last: fit.into_network(),
        episodes,
        validations,
        labels: data.actions.len() as u64,
        seconds: started.elapsed().as_secs_f64(),
        collect_seconds,
        resumed_at,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use agent_dqn::{Init, NetworkShape};
    use env_highway::HighwayConfig;

    /// highway-v0's envs of `config`.
    fn highway(config: &HighwayConfig) -> impl Fn() -> Result<HighwayEnv> + Sync + '_ {
        move || Ok(HighwayEnv::new(config.clone())?)
    }

    /// An imitation on the envs of `make_env`, without checkpoints or reports.
    fn quiet<E: Classroom>(
        net: QNetwork,
        make_env: impl Fn() -> Result<E> + Sync,
        plan: &ImitationPlan,
        seed: u64,
        threads: usize,
    ) -> Result<Imitated>
    where
        for<'a> Collector<'a>: EnvPolicy<E>,
    {
        imitate(
            net,
            make_env,
            plan,
            seed,
            threads,
            None,
            |_, _, _, _| Ok(()),
        )
    }

    fn tiny() -> (QNetwork, HighwayConfig, ImitationPlan) {
        let config = HighwayConfig::highway_fast_v0();
        let shape = NetworkShape {
            obs_dim: 25,
            n_actions: 5,
            hidden_layers: vec![16],
            dueling: true,
            encoder: Default::default(),
        };
        let net = QNetwork::new(shape, Init::GlorotUniform, &mut rng_from_seed(3)).unwrap();
        let plan = ImitationPlan {
            rounds: 2,
            episodes_per_round: 3,
            teacher: PlannerConfig::with_budget(10),
            labels: Labels::Values,
            teacher_share: 0.5,
            updates_per_round: 5,
            batch_size: 8,
            learning_rate: 1e-3,
            validation_episodes: 2,
            margins: Some(ShieldConfig::default()),
            unsafe_penalty: 1.0,
            futures: 1,
        };
        (net, config, plan)
    }

    #[test]
    fn the_result_does_not_depend_on_the_threads_and_every_step_is_a_label() {
        let (net, config, plan) = tiny();
        let mut rounds = Vec::new();
        let one = imitate(
            net.clone(),
            highway(&config),
            &plan,
            7,
            1,
            None,
            |r, _, _, _| {
                rounds.push(r);
                Ok(())
            },
        )
        .unwrap();
        assert_eq!(rounds, vec![0, 1]);
        let two = quiet(net.clone(), highway(&config), &plan, 7, 2).unwrap();
        assert_eq!(one.last.params(), two.last.params());
        assert_eq!(one.validations, two.validations);
        assert_eq!(one.episodes.len(), 6);
        let steps: u64 = one.episodes.iter().map(|e| e.length).sum();
        assert_eq!(one.labels, steps);
        assert_eq!(one.episodes.last().unwrap().step, steps);
        assert_ne!(one.last.params(), net.params(), "the network was fitted");
        let other = quiet(net, highway(&config), &plan, 8, 2).unwrap();
        assert_ne!(
            one.last.params(),
            other.last.params(),
            "another seed, other scenes"
        );
    }

    #[test]
    fn a_run_stopped_after_a_round_resumes_from_its_checkpoint_to_the_same_result() {
        let (net, config, plan) = tiny();
        let plan = ImitationPlan { rounds: 3, ..plan };
        let whole = quiet(net.clone(), highway(&config), &plan, 7, 1).unwrap();
        let dir = std::env::temp_dir().join(format!("imitation-resume-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let mut checkpoints = RoundCheckpoints {
            dir: dir.join("seed7"),
            resume: false,
            context: serde_json::json!({"run": "tiny"}),
        };
        let stopped = imitate(
            net.clone(),
            highway(&config),
            &plan,
            7,
            2,
            Some(&checkpoints),
            |r, _, _, _| {
                if r == 1 { bail!("stop") } else { Ok(()) }
            },
        );
        assert!(stopped.is_err());
        checkpoints.resume = true;
        let mut heard = Vec::new();
        let resumed = imitate(
            net.clone(),
            highway(&config),
            &plan,
            7,
            1,
            Some(&checkpoints),
            |r, _, _, _| {
                heard.push(r);
                Ok(())
            },
        )
        .unwrap();
        // Round 1's checkpoint was written before its report stopped the run.
        assert_eq!(heard, vec![2]);
        assert_eq!(resumed.last.params(), whole.last.params());
        assert_eq!(resumed.best.network.params(), whole.best.network.params());
        assert_eq!(
            (resumed.best.step, resumed.best.score),
            (whole.best.step, whole.best.score)
        );
        assert_eq!(resumed.validations, whole.validations);
        assert_eq!(resumed.episodes, whole.episodes);
        assert_eq!(resumed.labels, whole.labels);
        assert_eq!(resumed.resumed_at, Some(whole.validations[1].0));

        // Another run's checkpoint is refused, naming what differs.
        let other = RoundCheckpoints {
            context: serde_json::json!({"run": "other"}),
            ..checkpoints.clone()
        };
        let err = imitate(
            net.clone(),
            highway(&config),
            &plan,
            7,
            1,
            Some(&other),
            |_, _, _, _| Ok(()),
        )
        .unwrap_err()
        .to_string();
        assert!(
            err.contains("of another run") && err.contains("configuration"),
            "{err}"
        );
        let err = imitate(
            net,
            highway(&config),
            &plan,
            8,
            1,
            Some(&checkpoints),
            |_, _, _, _| Ok(()),
        )
        .unwrap_err()
        .to_string();
        assert!(err.contains("its seed is 7"), "{err}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn the_planner_teaches_on_a_scenario_without_margins_and_refuses_them_there() {
        let intersection = || {
            Ok(AnyScenarioEnv::new(
                "intersection-v0",
                &serde_json::json!({}),
                0,
            )?)
        };
        let shape = NetworkShape {
            obs_dim: 105,
            n_actions: 3,
            hidden_layers: vec![8],
            dueling: false,
            encoder: Default::default(),
        };
        let net = QNetwork::new(shape, Init::GlorotUniform, &mut rng_from_seed(3)).unwrap();
        let (_, _, plan) = tiny();
        let err = quiet(net.clone(), intersection, &plan, 7, 1)
            .unwrap_err()
            .to_string();
        assert!(err.contains("highway-v0's road"), "{err}");
        let plan = ImitationPlan {
            margins: None,
            ..plan
        };
        let out = quiet(net.clone(), intersection, &plan, 7, 2).unwrap();
        assert_eq!(out.episodes.len(), 6);
        let steps: u64 = out.episodes.iter().map(|e| e.length).sum();
        assert_eq!(out.labels, steps);
        assert_ne!(out.last.params(), net.params(), "the network was fitted");
        let one = quiet(net.clone(), intersection, &plan, 7, 1).unwrap();
        assert_eq!(one.last.params(), out.last.params(), "whatever the threads");

        // Labels planned over fresh futures: other labels, the same whatever the threads.
        let futures = ImitationPlan { futures: 3, ..plan };
        let robust = quiet(net.clone(), intersection, &futures, 7, 2).unwrap();
        assert_ne!(robust.last.params(), out.last.params());
        let again = quiet(net, intersection, &futures, 7, 1).unwrap();
        assert_eq!(robust.last.params(), again.last.params());
        assert_eq!(robust.episodes, again.episodes);
    }

    #[test]
    fn several_futures_are_refused_on_highway_v0_whose_future_is_its_scene() {
        let (net, config, plan) = tiny();
        let plan = ImitationPlan { futures: 2, ..plan };
        let err = quiet(net, highway(&config), &plan, 7, 1)
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("futures = 2") && err.contains("allowed: 1"),
            "{err}"
        );
    }

    #[test]
    fn an_episode_lasts_the_env_s_time_limit_in_policy_steps() {
        // highway-v0: 40 s at 1 Hz; intersection-v0: 13 s at 1 Hz.
        let highway = HighwayEnv::new(HighwayConfig::highway_v0()).unwrap();
        assert_eq!(episode_steps(highway), 40);
        let fast = HighwayEnv::new(HighwayConfig::highway_fast_v0()).unwrap();
        assert_eq!(episode_steps(fast), 30);
        let intersection =
            AnyScenarioEnv::new("intersection-v0", &serde_json::json!({}), 0).unwrap();
        assert_eq!(episode_steps(intersection), 13);
    }

    #[test]
    fn unavailable_actions_get_idles_value() {
        let mut env = HighwayEnv::new(HighwayConfig::highway_fast_v0()).unwrap();
        env.reset(Some(0));
        let idle = env.action_index(MetaAction::Idle).unwrap();
        let row = value_row(&env, &[(idle, 2.5), (3, 4.0)], 5);
        assert_eq!(row[idle], 2.5);
        assert_eq!(row[3], 4.0);
        assert_eq!(row.iter().filter(|&&v| v == 2.5).count(), 4);
    }

    #[test]
    fn a_plan_of_no_rounds_is_refused() {
        let im = Imitation {
            rounds: 0,
            teacher_budget: 50,
            teacher_share: 0.5,
            updates_per_round: 1,
            learning_rate: 1e-3,
            labels: Labels::Values,
            margin_gap: 2.0,
            margin_ttc: 1.0,
            unsafe_penalty: 1.0,
            futures: 1,
        };
        let dqn = DqnConfig::highway_recommended();
        assert!(ImitationPlan::new(&im, &dqn, 1000, 40).is_err());
        let plan = ImitationPlan::new(&Imitation { rounds: 4, ..im }, &dqn, 1000, 40).unwrap();
        assert_eq!(
            plan.episodes_per_round, 7,
            "250 labels a round, 40 steps an episode"
        );
        let bad = Imitation {
            rounds: 4,
            teacher_budget: 1,
            ..im
        };
        let err = ImitationPlan::new(&bad, &dqn, 1000, 40)
            .unwrap_err()
            .to_string();
        assert!(err.contains("budget"), "{err}");
    }
}
