//! The one DQN training loop (CartPole and every highway run), checkpointed at episode
//! boundaries so that a resumed run ends exactly where an uninterrupted one would.
//!
//! What differs between experiments comes in through [`Hooks`]: a guard between the
//! agent's proposal and the env (the safety shield), what counts as a crash, and a stop
//! rule (CartPole stops once solved). Whoever watches the run (a progress bar, a metrics
//! file, a sweep) implements [`TrainObserver`]; it also hears each checkpoint written.
//!
//! Every episode `k` of a seed starts from `reset(Some(seeds.episode(k)))`, so the only
//! state that crosses an episode boundary is the agent's (networks, optimiser, replay memory,
//! counters), the generator the loop draws from, and the loop's own counters. A checkpoint
//! holds exactly these, written into a fresh folder that is then renamed into place: an
//! interruption at any moment leaves either the previous checkpoint or the new one, whole.

use std::collections::VecDeque;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::Instant;

use agent_dqn::{Dqn, DqnConfig, GreedyPolicy, QNetwork, Transition};
use anyhow::{Context, Result, bail};
use rl_core::{BoxSpace, Discrete, Env, Rng, Step, StepObserver, rng_from_seed};
use serde::{Deserialize, Serialize};
use serde_json::Value;

use crate::narrate::{Narrator, Progress};
use crate::report::{read_sealed_json, with_suffix, write_sealed_json};
use crate::rollout::{self, Measured};
use crate::seeds::TrainSeeds;

/// What the loop writes beside the agent's checkpoint.
const TRAINER_FILE: &str = "trainer.json";
/// Identifies the trainer file's layout.
const TRAINER_FORMAT: &str = "experiments-trainer-v1";

/// Where and how often to checkpoint.
#[derive(Debug, Clone)]
pub struct CheckpointPlan {
    /// The seed's checkpoint folder.
    pub dir: PathBuf,
    /// Checkpoint at the first episode end after every this many steps (and at the end).
    pub every: u64,
    /// Continue from the checkpoint in `dir` if there is one.
    pub resume: bool,
    /// Stop (as if interrupted) at the first checkpoint at or after this step.
    pub stop_after: Option<u64>,
}

/// Greedy validation episodes during training; the best-scoring network is kept.
#[derive(Debug, Clone)]
pub struct Validation {
    /// Validate at the first episode end after every this many steps (and at the end).
    pub every: u64,
    /// Episodes per validation, reset from `first_seed`, `first_seed + 1`, ...
    pub episodes: usize,
    /// Reset seed of the first validation episode (kept apart from training and test seeds).
    pub first_seed: u64,
}

/// The best validation so far.
#[derive(Debug, Clone)]
pub struct Best {
    /// Training step of the validation.
    pub step: u64,
    /// Its mean greedy return.
    pub score: f64,
    /// The online network then.
    pub network: QNetwork,
}

/// One training run of one seed.
#[derive(Debug, Clone)]
pub struct TrainPlan {
    /// Where the run draws from: the network's initialisation, the loop's generator, the
    /// episodes' resets.
    pub seeds: TrainSeeds,
    /// Environment steps to train.
    pub steps: u64,
    /// Stop after this many episodes, if the steps last that long.
    pub max_episodes: Option<u64>,
    /// Checkpointing, if any.
    pub checkpoint: Option<CheckpointPlan>,
    /// What else must match for a checkpoint to be resumed (the run's name and env config).
    pub context: Value,
    /// When the guard judges the agent's proposal unsafe, also store it as a failing
    /// (terminal) transition with this reward, so the agent learns what was vetoed.
    pub veto_reward: Option<f32>,
    /// Validation, if any.
    pub validation: Option<Validation>,
    /// The network a fresh run starts from (online and target alike), such as one
    /// imitated from the planner; `None` initialises one from the seeds.
    pub start_from: Option<QNetwork>,
}

/// One finished training episode.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EpisodeRecord {
    /// Training step at the episode's end.
    pub step: u64,
    /// Undiscounted return.
    #[serde(rename = "return")]
    pub ret: f64,
    /// Whether it ended in a crash (the env's own flag).
    pub crashed: bool,
    /// Length in steps.
    pub length: u64,
}

/// What one seed's training produced.
#[derive(Debug)]
pub struct Trained {
    /// The training seed.
    pub seed: u64,
    /// The agent after the last step.
    pub agent: Dqn,
    /// Every finished episode, in order.
    pub episodes: Vec<EpisodeRecord>,
    /// Wall time of the steps trained in this process \[s\].
    pub seconds: f64,
    /// Steps trained in this process: fewer than the plan's after a resume, or when a stop
    /// rule or `max_episodes` ended the training early.
    pub steps_here: u64,
    /// The step the run resumed from, if it did.
    pub resumed_from: Option<u64>,
    /// Every validation: (step, mean greedy return).
    pub validations: Vec<(u64, f64)>,
    /// The best-scoring network, with validation.
    pub best: Option<Best>,
}

/// How [`train`] ended.
#[derive(Debug)]
pub enum Outcome {
    /// The plan's steps are done.
    Finished(Box<Trained>),
    /// Stopped at a checkpoint as the plan asked.
    Stopped {
        /// The step of the last checkpoint.
        at: u64,
    },
}

/// The loop's own state at an episode boundary.
#[derive(Debug, Serialize, Deserialize)]
struct TrainerState {
    format: String,
    seed: u64,
    steps: u64,
    context: Value,
    t: u64,
    episodes_started: u64,
    episodes: Vec<EpisodeRecord>,
    #[serde(default)]
    validations: Vec<(u64, f64)>,
    /// Step and score of the best validation; its network is `best.safetensors`.
    #[serde(default)]
    best: Option<(u64, f64)>,
}

/// Stands between the agent's proposal and the env: returns the action to execute and
/// whether the proposal was unsafe (a safety shield as a guard or as a teacher).
pub trait Guard<E> {
    /// The action executed for `proposed` in `env`'s current state, and whether
    /// `proposed` was judged unsafe.
    fn check(&mut self, env: &E, proposed: usize) -> (usize, bool);
}

/// No guard: every proposal is executed.
#[derive(Debug, Clone, Copy)]
pub struct NoGuard;

impl<E> Guard<E> for NoGuard {
    fn check(&mut self, _env: &E, proposed: usize) -> (usize, bool) {
        (proposed, false)
    }
}

/// Decides after each training episode whether training is done early.
pub trait StopRule {
    /// `true` to stop after the last of `episodes`.
    fn stop(&mut self, episodes: &[EpisodeRecord], agent: &Dqn) -> Result<bool>;
}

impl<S: StopRule + ?Sized> StopRule for &mut S {
    fn stop(&mut self, episodes: &[EpisodeRecord], agent: &Dqn) -> Result<bool> {
        (**self).stop(episodes, agent)
    }
}

/// Train the whole budget.
#[derive(Debug, Clone, Copy)]
pub struct NoStop;

impl StopRule for NoStop {
    fn stop(&mut self, _episodes: &[EpisodeRecord], _agent: &Dqn) -> Result<bool> {
        Ok(false)
    }
}

/// What an experiment changes in the loop.
#[derive(Debug)]
pub struct Hooks<G, M, S> {
    /// Between the agent's proposal and the env.
    pub guard: G,
    /// Hears every step; its record of an episode says whether it crashed (the speed it
    /// may also keep is not used here).
    pub measure: M,
    /// Whether to stop early.
    pub stop: S,
}

/// A finished training episode, as the observer hears of it.
#[derive(Debug)]
pub struct EpisodeEnd<'a> {
    /// The training seed (the agent's).
    pub seed: u64,
    /// The episode.
    pub record: &'a EpisodeRecord,
    /// The mean loss of the updates made during the episode, if any.
    pub mean_loss: Option<f64>,
    /// The agent after the episode.
    pub agent: &'a Dqn,
}

/// Hears how a training run goes; every method does nothing unless implemented.
pub trait TrainObserver {
    /// The run resumed from a checkpoint at `step`, with these episodes already done.
    fn resumed(&mut self, seed: u64, step: u64, episodes: &[EpisodeRecord]) {
        let _ = (seed, step, episodes);
    }
    /// An episode ended.
    fn episode(&mut self, end: &EpisodeEnd<'_>) -> Result<()> {
        let _ = end;
        Ok(())
    }
    /// `n` steps of an episode that the budget cut short were taken.
    fn steps(&mut self, seed: u64, n: u64) {
        let _ = (seed, n);
    }
    /// A validation at `step` scored `score`; an error stops the training.
    fn validated(&mut self, seed: u64, step: u64, score: f64) -> Result<()> {
        let _ = (seed, step, score);
        Ok(())
    }
    /// A checkpoint of `step` is complete in `dir` (and stays as it is until this returns);
    /// an error stops the training.
    fn checkpoint(&mut self, seed: u64, step: u64, dir: &Path) -> Result<()> {
        let _ = (seed, step, dir);
        Ok(())
    }
}

/// Two observers, each told everything, the first one first.
impl<A: TrainObserver, B: TrainObserver> TrainObserver for (A, B) {
    fn resumed(&mut self, seed: u64, step: u64, episodes: &[EpisodeRecord]) {
        self.0.resumed(seed, step, episodes);
        self.1.resumed(seed, step, episodes);
    }
    fn episode(&mut self, end: &EpisodeEnd<'_>) -> Result<()> {
        self.0.episode(end)?;
        self.1.episode(end)
    }
    fn steps(&mut self, seed: u64, n: u64) {
        self.0.steps(seed, n);
        self.1.steps(seed, n);
    }
    fn validated(&mut self, seed: u64, step: u64, score: f64) -> Result<()> {
        self.0.validated(seed, step, score)?;
        self.1.validated(seed, step, score)
    }
    fn checkpoint(&mut self, seed: u64, step: u64, dir: &Path) -> Result<()> {
        self.0.checkpoint(seed, step, dir)?;
        self.1.checkpoint(seed, step, dir)
    }
}

/// Hears nothing.
#[derive(Debug, Clone, Copy, Default)]
pub struct Unobserved;

impl TrainObserver for Unobserved {}

/// How many recent episodes the training note averages.
const RECENT_EPISODES: usize = 50;

/// Training progress shared by the seeds' threads: one [`Progress`] over all their steps,
/// noted with the step rate, the episode count and the mean return of the recent episodes.
pub struct TrainProgress<'a> {
    progress: Box<dyn Progress + 'a>,
    started: Instant,
    counts: Mutex<Counts>,
}

/// What [`TrainProgress`] has counted.
#[derive(Debug, Default)]
struct Counts {
    /// Steps run in this process (a resumed seed's earlier steps are not).
    steps_here: u64,
    episodes: u64,
    recent: VecDeque<f64>,
}

impl std::fmt::Debug for TrainProgress<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("TrainProgress")
            .field("counts", &self.counts)
            .finish_non_exhaustive()
    }
}

impl<'a> TrainProgress<'a> {
    /// Progress over `total_steps` training steps, told to `narrator`.
    pub fn new(narrator: &'a dyn Narrator, total_steps: u64) -> Self {
        TrainProgress {
            progress: narrator.progress(total_steps, "steps"),
            started: Instant::now(),
            counts: Mutex::default(),
        }
    }

    /// The training is over.
    pub fn finish(&self) {
        self.progress.finish();
    }

    fn counts(&self) -> std::sync::MutexGuard<'_, Counts> {
        self.counts.lock().unwrap_or_else(|e| e.into_inner())
    }
}

/// The seeds' threads share one progress, each through its own reference.
impl TrainObserver for &TrainProgress<'_> {
    /// Counts the steps and episodes a resumed seed had already done.
    fn resumed(&mut self, _seed: u64, step: u64, episodes: &[EpisodeRecord]) {
        self.progress.advance(step);
        self.counts().episodes += episodes.len() as u64;
    }

    /// Counts a finished episode and its steps, and notes the rate and recent mean return.
    fn episode(&mut self, end: &EpisodeEnd<'_>) -> anyhow::Result<()> {
        self.progress.advance(end.record.length);
        let note = {
            let mut counts = self.counts();
            counts.steps_here += end.record.length;
            counts.episodes += 1;
            counts.recent.push_back(end.record.ret);
            if counts.recent.len() > RECENT_EPISODES {
                counts.recent.pop_front();
            }
            let mean = counts.recent.iter().sum::<f64>() / counts.recent.len() as f64;
            let rate = counts.steps_here as f64 / self.started.elapsed().as_secs_f64();
            format!(
                "{rate:.0} steps/s, {} episodes, recent return {mean:.2}",
                counts.episodes
            )
        };
        self.progress.note(&note);
        Ok(())
    }

    /// Counts the steps of an episode the budget cut short.
    fn steps(&mut self, _seed: u64, n: u64) {
        self.progress.advance(n);
        self.counts().steps_here += n;
    }
}

/// Shared by reference between the threads of several seeds.
impl TrainObserver for &Unobserved {}

/// Trains a fresh agent (or resumes one) on the env `make_env` builds, for `plan.steps`
/// steps (or `plan.max_episodes` episodes, or until `hooks.stop` says so), telling
/// `observer` as it goes.
pub fn train<E, O, G, M, S>(
    config: &DqnConfig,
    make_env: impl Fn() -> Result<E>,
    plan: &TrainPlan,
    hooks: Hooks<G, M, S>,
    observer: &mut impl TrainObserver,
) -> Result<Outcome>
where
    E: Env<Obs = O, Action = usize, ObsSpace = BoxSpace<O>, ActSpace = Discrete>,
    O: rl_core::FloatArray + AsRef<[f32]> + Clone,
    G: Guard<E>,
    M: StepObserver<E>,
    M::Record: Measured,
    S: StopRule,
{
    let Hooks {
        mut guard,
        mut measure,
        mut stop,
    } = hooks;
    let seed = plan.seeds.agent;
    let started = Instant::now();
    let mut env = make_env()?;
    let resumed = match &plan.checkpoint {
        Some(c) if c.resume => load(&c.dir, plan)?,
        _ => None,
    };
    let resumed_from = resumed.as_ref().map(|(_, _, s, _)| s.t);
    let (mut agent, mut rng, mut state, mut best) = match resumed {
        Some(found) => found,
        None => {
            let mut config = config.clone();
            config.seed = seed;
            let obs_dim = env.observation_space().flat_dim();
            let mut agent = Dqn::new(config, obs_dim, env.action_space().n)?;
            if let Some(network) = &plan.start_from {
                agent.set_networks(network.clone())?;
            }
            agent.set_total_timesteps(plan.steps)?;
            let state = TrainerState {
                format: TRAINER_FORMAT.into(),
                seed,
                steps: plan.steps,
                context: plan.context.clone(),
                t: 0,
                episodes_started: 0,
                episodes: Vec::new(),
                validations: Vec::new(),
                best: None,
            };
            (agent, rng_from_seed(plan.seeds.generator), state, None)
        }
    };
    if let Some(t) = resumed_from {
        observer.resumed(seed, t, &state.episodes);
    }
    let start_t = state.t;
    let every = plan
        .checkpoint
        .as_ref()
        .map_or(u64::MAX, |c| c.every.max(1));
    let mut next_checkpoint = (state.t / every + 1).saturating_mul(every);
    let validate_every = plan
        .validation
        .as_ref()
        .map_or(u64::MAX, |v| v.every.max(1));
    let mut next_validation = (state.t / validate_every + 1).saturating_mul(validate_every);
    let mut validation_env = match plan.validation {
        Some(_) => Some(make_env()?),
        None => None,
    };
    let max_episodes = plan.max_episodes.unwrap_or(u64::MAX);
    let mut stopped = false;
    while state.t < plan.steps && state.episodes_started < max_episodes && !stopped {
        let mut obs = env.reset(Some(plan.seeds.episode(state.episodes_started)));
        state.episodes_started += 1;
        let (mut ret, mut length) = (0.0, 0);
        let mut record = measure.start(&env);
        let (mut loss_sum, mut losses) = (0.0f64, 0u64);
        loop {
            let proposed = agent.act(obs.as_ref(), &mut rng)?;
            let (action, vetoed) = guard.check(&env, proposed);
            if vetoed && let Some(reward) = plan.veto_reward {
                agent.remember(obs.as_ref(), proposed, reward, obs.as_ref(), true)?;
            }
            let step = env.step(action)?;
            let transition = Transition {
                obs: obs.as_ref(),
                action,
                reward: step.reward as f32,
                next_obs: step.obs.as_ref(),
                terminated: step.terminated,
                truncated: step.truncated,
            };
            if let Some(stats) = agent.observe(transition, &mut rng)? {
                loss_sum += f64::from(stats.loss);
                losses += 1;
            }
            state.t += 1;
            length += 1;
            ret += step.reward;
            measure.after_step(&mut record, &env, &action, &step);
            if step.done() {
                let record = EpisodeRecord {
                    step: state.t,
                    ret,
                    crashed: record.crashed(),
                    length,
                };
                state.episodes.push(record);
                observer.episode(&EpisodeEnd {
                    seed,
                    record: &record,
                    mean_loss: (losses > 0).then(|| loss_sum / losses as f64),
                    agent: &agent,
                })?;
                stopped = stop.stop(&state.episodes, &agent)?;
                break;
            }
            if state.t == plan.steps {
                observer.steps(seed, length);
                break;
            }
            obs = step.obs;
        }
        if let (Some(v), Some(venv)) = (&plan.validation, validation_env.as_mut())
            && (state.t >= next_validation || state.t == plan.steps)
        {
            let score = validate(venv, &agent, v)?;
            state.validations.push((state.t, score));
            observer.validated(seed, state.t, score)?;
            if best.as_ref().is_none_or(|b: &Best| score > b.score) {
                best = Some(Best {
                    step: state.t,
                    score,
                    network: agent.network().clone(),
                });
                state.best = Some((state.t, score));
            }
            next_validation = (state.t / validate_every + 1).saturating_mul(validate_every);
        }
        if let Some(c) = &plan.checkpoint
            && (state.t >= next_checkpoint || state.t == plan.steps)
        {
            if let Err(err) = save(&c.dir, &agent, &rng, &state, best.as_ref()) {
                // A checkpoint that could not be written whole (a full disk) must not keep
                // the space its part took; the previous one in `c.dir` is untouched.
                let _ = std::fs::remove_dir_all(with_suffix(&c.dir, ".tmp"));
                return Err(err);
            }
            observer.checkpoint(seed, state.t, &c.dir)?;
            next_checkpoint = (state.t / every + 1).saturating_mul(every);
            if c.stop_after.is_some_and(|s| state.t >= s) && state.t < plan.steps {
                return Ok(Outcome::Stopped { at: state.t });
            }
        }
    }
    Ok(Outcome::Finished(Box::new(Trained {
        seed,
        agent,
        episodes: state.episodes,
        seconds: started.elapsed().as_secs_f64(),
        steps_here: state.t - start_t,
        resumed_from,
        validations: state.validations,
        best,
    })))
}

/// The sum of every reward it hears, over all episodes.
#[derive(Debug)]
struct RewardSum(f64);

impl<E: Env> StepObserver<E> for RewardSum {
    type Record = ();
    fn start(&mut self, _env: &E) {}
    fn after_step(&mut self, _: &mut (), _: &E, _: &E::Action, step: &Step<E::Obs>) {
        self.0 += step.reward;
    }
}

/// The mean return of greedy episodes from the validation seeds.
fn validate<E>(env: &mut E, agent: &Dqn, v: &Validation) -> Result<f64>
where
    E: Env<Action = usize>,
    E::Obs: AsRef<[f32]>,
{
    // One running sum over every step of every episode, the order the score has always
    // been added in (a sum of per-episode sums can differ in the last bit).
    let mut total = RewardSum(0.0);
    let mut greedy = GreedyPolicy::new(agent.network().clone());
    // The greedy policy draws nothing; the generator, seeded from the first validation
    // seed as an imitation round's validation seeds it, only fills the rollout's argument.
    rollout::play(
        env,
        &mut greedy,
        v.episodes,
        v.first_seed,
        &mut rng_from_seed(v.first_seed),
        &mut total,
    )?;
    let total = total.0;
    Ok(total / v.episodes.max(1) as f64)
}

/// The best network's file in a checkpoint.
pub(crate) const BEST_FILE: &str = "best.safetensors";

/// Writes the checkpoint into `<dir>.tmp`, then swaps it in for `dir` ([`rl_io::replace_dir`]).
fn save(
    dir: &Path,
    agent: &Dqn,
    rng: &Rng,
    state: &TrainerState,
    best: Option<&Best>,
) -> Result<()> {
    replace_checkpoint(dir, |tmp| {
        agent
            .save_checkpoint(tmp, rng)
            .with_context(|| format!("writing a checkpoint in {}", tmp.display()))?;
        if let Some(b) = best {
            save_best(tmp, b)?;
        }
        // Sealed with its checksum, as every file written for reloading is.
        write_sealed_json(&tmp.join(TRAINER_FILE), state)
    })
}

/// Writes a checkpoint with `write` into `<dir>.tmp` (emptied first: a dead run's
/// leftovers), then swaps it in for `dir` ([`rl_io::replace_dir`]).
pub(crate) fn replace_checkpoint(
    dir: &Path,
    write: impl FnOnce(&Path) -> Result<()>,
) -> Result<()> {
    let tmp = with_suffix(dir, ".tmp");
    if tmp.exists() {
        std::fs::remove_dir_all(&tmp).with_context(|| format!("removing {}", tmp.display()))?;
    }
    write(&tmp)?;
    rl_io::replace_dir(&tmp, dir)?;
    Ok(())
}

/// Writes the best network into the checkpoint folder `tmp`.
pub(crate) fn save_best(tmp: &Path, best: &Best) -> Result<()> {
    best.network
        .save_safetensors(&tmp.join(BEST_FILE))
        .with_context(|| format!("writing the best network in {}", tmp.display()))
}

/// Reads the checkpoint in `dir` (or the previous one, if an interruption fell between the
/// two renames of [`save`]); `None` if there is none. A checkpoint of another run is refused.
type Resumed = (Dqn, Rng, TrainerState, Option<Best>);

fn load(dir: &Path, plan: &TrainPlan) -> Result<Option<Resumed>> {
    let Some(dir) = rl_io::recover_dir(dir)? else {
        return Ok(None);
    };
    let path = dir.join(TRAINER_FILE);
    let text = read_sealed_json(&path)?;
    let state: TrainerState = serde_json::from_str(&text)
        .with_context(|| format!("{} is not a trainer checkpoint", path.display()))?;
    let refuse = |what: &str, found: String, wanted: String| -> Result<()> {
        bail!(
            "the checkpoint in {} is of another run: its {what} is {found}, this run's is {wanted}",
            dir.display()
        )
    };
    if state.format != TRAINER_FORMAT {
        refuse("format", state.format.clone(), TRAINER_FORMAT.into())?;
    }
    if state.seed != plan.seeds.agent {
        refuse("seed", state.seed.to_string(), plan.seeds.agent.to_string())?;
    }
    if state.steps != plan.steps {
        refuse(
            "step budget",
            state.steps.to_string(),
            plan.steps.to_string(),
        )?;
    }
    if state.context != plan.context {
        refuse(
            "configuration",
            state.context.to_string(),
            plan.context.to_string(),
        )?;
    }
    let (agent, rng) = Dqn::load_checkpoint(&dir)
        .with_context(|| format!("reading the checkpoint in {}", dir.display()))?;
    if agent.steps() != state.t {
        bail!(
            "the checkpoint in {} is inconsistent: the agent has seen {} steps, the trainer {}",
            dir.display(),
            agent.steps(),
            state.t
        );
    }
    let best = match state.best {
        Some((step, score)) => {
            let mut network = agent.network().clone();
            network
                .load_safetensors(&dir.join(BEST_FILE))
                .with_context(|| format!("reading the best network in {}", dir.display()))?;
            Some(Best {
                step,
                score,
                network,
            })
        }
        None => None,
    };
    Ok(Some((agent, rng, state, best)))
}

#[cfg(test)]
mod tests {
    use env_cartpole::{CartPole, CartPoleConfig};
    use serde_json::json;

    use super::*;

    /// Stops after a fixed number of episodes.
    struct AfterEpisodes(usize);

    impl StopRule for AfterEpisodes {
        fn stop(&mut self, episodes: &[EpisodeRecord], _agent: &Dqn) -> Result<bool> {
            Ok(episodes.len() >= self.0)
        }
    }

    fn cartpole_run(max_episodes: Option<u64>, stop: impl StopRule) -> Trained {
        let plan = TrainPlan {
            seeds: TrainSeeds::cartpole(3),
            steps: 100_000,
            max_episodes,
            checkpoint: None,
            context: json!({}),
            veto_reward: None,
            validation: None,
            start_from: None,
        };
        let outcome = train(
            &DqnConfig::study_cartpole(),
            || Ok(CartPole::new(CartPoleConfig::default())),
            &plan,
            Hooks {
                guard: NoGuard,
                measure: (),
                stop,
            },
            &mut Unobserved,
        )
        .unwrap();
        let Outcome::Finished(trained) = outcome else {
            panic!("a run without checkpoints never stops at one")
        };
        *trained
    }

    #[test]
    fn steps_here_counts_the_steps_run_when_a_stop_rule_or_the_episode_cap_ends_early() {
        for trained in [
            cartpole_run(None, AfterEpisodes(3)),
            cartpole_run(Some(3), NoStop),
        ] {
            assert_eq!(trained.episodes.len(), 3);
            let lengths: u64 = trained.episodes.iter().map(|e| e.length).sum();
            assert!(lengths < 100_000, "three CartPole episodes are short");
            assert_eq!(trained.steps_here, lengths);
            assert_eq!(trained.steps_here, trained.agent.steps());
        }
    }
}
