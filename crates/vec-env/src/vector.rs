//! `VecEnv`: N envs of one type stepped together as Gymnasium's `SyncVectorEnv`, into buffers allocated once.

use std::fmt;

use rayon::prelude::*;
use rl_core::{Space, Step};

use crate::{AutoresetMode, BatchEnv, Error, MAX_THREADS, ObsLayout, Result, check_memory};

/// The least work a call hands to the thread pool \[ns\]: about 100 us (for highway-fast-v0,
/// 8 envs). Waking the pool's threads costs tens of microseconds, so smaller batches
/// step on the calling thread.
const PARALLEL_MIN_NANOS: u64 = 96_000;
/// The least work per pool task \[ns\]: one env of highway-fast-v0 (tasks of 4 of them
/// balanced worse at 8 envs).
const PARALLEL_TASK_NANOS: u64 = 12_000;

/// How a vector env resets and truncates its envs, and where it steps them.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct VecOptions {
    /// When an ended episode is reset.
    pub mode: AutoresetMode,
    /// Truncate each episode after this many steps (Gymnasium's `TimeLimit`), if set.
    pub max_episode_steps: Option<u64>,
    /// A pool of this many threads of its own; `None`: rayon's global pool.
    pub num_threads: Option<usize>,
}

/// The results of one env in the last reset or step, besides its observation.
#[derive(Debug, Clone, Default)]
pub struct Lane<I> {
    /// The step's reward (0 after a reset, also an autoreset).
    pub reward: f64,
    /// The episode reached a terminal state in this step.
    pub terminated: bool,
    /// The episode was cut short in this step (the env's own limit or `max_episode_steps`).
    pub truncated: bool,
    /// The info returned for this env: of the step, or of the reset that followed it.
    pub info: I,
    /// `SameStep`: the episode ended in this step and the env was reset; `info` is the
    /// reset's, `final_info` (and the env's row of the final observations) the step's.
    pub ended: bool,
    /// The info of the step that ended the episode, when `ended`.
    pub final_info: I,
}

/// N envs of one type with one configuration, stepped as Gymnasium's `SyncVectorEnv`.
///
/// * [`reset`](VecEnv::reset) resets the envs of a mask (all without one), env `i`
///   reseeded with `seeds[i]` when given; the first reset must reset them all.
/// * [`step`](VecEnv::step) checks every action, then steps each env; an ended episode
///   is reset as the [`AutoresetMode`] says, and an episode reaching `max_episode_steps`
///   is truncated.
/// * Results stay in the vector env until the next call: [`obs`](VecEnv::obs) (one row
///   per env), [`lanes`](VecEnv::lanes) (rewards, flags, infos) and, in `SameStep` mode,
///   [`final_obs`](VecEnv::final_obs).
///
/// Env `i` gives bit for bit what one env gives under the same seeds and actions,
/// whatever the thread count: each env is stepped by one thread and owns its generator.
#[derive(Debug)]
pub struct VecEnv<E: BatchEnv> {
    envs: Vec<E>,
    options: VecOptions,
    layout: ObsLayout,
    row_len: usize,
    /// The env's last step ended its episode and it has not been reset since.
    ended: Vec<bool>,
    /// Steps since each env's last reset.
    elapsed: Vec<u64>,
    /// The envs have been reset since they were built or configured.
    ready: bool,
    obs: Vec<f32>,
    final_obs: Vec<f32>,
    lanes: Vec<Lane<E::Info>>,
    /// `None`: rayon's global pool.
    pool: Option<Pool>,
}

/// A vector env's own thread pool.
struct Pool(rayon::ThreadPool);

impl fmt::Debug for Pool {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "Pool({} threads)", self.0.current_num_threads())
    }
}

/// What a reset hands each env: the env, its row, results and state, its seed and mask entry.
type ResetItem<'a, E> = (
    (
        (
            (&'a mut E, &'a mut [f32]),
            &'a mut Lane<<E as BatchEnv>::Info>,
        ),
        (&'a mut bool, &'a mut u64),
    ),
    (&'a Option<u64>, &'a bool),
);

/// What a step hands each env: the env, its row and final row, results and state, its action.
type StepItem<'a, E> = (
    (
        (
            ((&'a mut E, &'a mut [f32]), &'a mut [f32]),
            &'a mut Lane<<E as BatchEnv>::Info>,
        ),
        (&'a mut bool, &'a mut u64),
    ),
    &'a <E as rl_core::Env>::Action,
);

/// Bytes one env takes in a vector env besides itself: its rows of the observation and
/// final observation, its lane, flag and step count.
fn buffer_bytes<E: BatchEnv>(row_len: usize) -> u64 {
    let row = 2 * row_len as u64 * 4;
    row + (std::mem::size_of::<Lane<E::Info>>() + 1 + 8) as u64
}

impl<E: BatchEnv> VecEnv<E>
where
    E::Action: Sync + fmt::Debug,
    E::ActSpace: fmt::Display,
{
    /// `num_envs` copies of `env` (each with the generator `env` has: reset them with
    /// seeds). The sizes are checked first: at least one env, their memory within
    /// [`crate::MAX_BYTES`], a time limit of at least one step, 1 to [`MAX_THREADS`] threads.
    pub fn new(env: E, num_envs: usize, options: VecOptions) -> Result<Self> {
        if options.max_episode_steps == Some(0) {
            return Err(Error::ZeroTimeLimit);
        }
        let layout = env.obs_layout();
        if layout.row_len() == 0 {
            return Err(Error::EmptyObservation);
        }
        check_memory(
            num_envs,
            env.memory_bytes()
                .saturating_add(buffer_bytes::<E>(layout.row_len())),
        )?;
        let pool = match options.num_threads {
            None => None,
            Some(0) => return Err(Error::NoThreads),
            Some(t) if t > MAX_THREADS => {
                return Err(Error::TooManyThreads {
                    got: t,
                    limit: MAX_THREADS,
                });
            }
            Some(t) => Some(Pool(
                rayon::ThreadPoolBuilder::new()
                    .num_threads(t)
                    .build()
                    .map_err(|e| Error::ThreadPool(e.to_string()))?,
            )),
        };
        Ok(Self::assemble(vec![env; num_envs], options, pool))
    }

    fn assemble(envs: Vec<E>, options: VecOptions, pool: Option<Pool>) -> Self {
        let n = envs.len();
        let layout = envs[0].obs_layout();
        let row_len = layout.row_len();
        VecEnv {
            envs,
            options,
            layout,
            row_len,
            ended: vec![false; n],
            ready: false,
            elapsed: vec![0; n],
            obs: vec![0.0; n * row_len],
            final_obs: vec![0.0; n * row_len],
            lanes: vec![Lane::default(); n],
            pool,
        }
    }

    /// The number of envs.
    pub fn num_envs(&self) -> usize {
        self.envs.len()
    }

    /// Where one env's observation lies in its row.
    pub fn layout(&self) -> &ObsLayout {
        &self.layout
    }

    /// The envs, in order (for what they say of themselves: config, time, a frame).
    pub fn envs(&self) -> &[E] {
        &self.envs
    }

    /// The observations of the last reset or step, one row per env.
    pub fn obs(&self) -> &[f32] {
        &self.obs
    }

    /// `SameStep`: the final observation of each env whose lane is `ended`, one row per
    /// env (the other rows hold what an earlier step left).
    pub fn final_obs(&self) -> &[f32] {
        &self.final_obs
    }

    /// Each env's reward, flags and info of the last reset or step.
    pub fn lanes(&self) -> &[Lane<E::Info>] {
        &self.lanes
    }

    /// Some env's episode ended in the last step and was reset in it (`SameStep`).
    pub fn any_ended(&self) -> bool {
        self.lanes.iter().any(|l| l.ended)
    }

    /// Applies `change` to every env (a new configuration, taking effect at their next
    /// reset, which must follow before a step, of every env). It is tried on a copy of
    /// the first env first: refused there, no env changes; accepted, the envs of the new
    /// configuration must fit the memory budget.
    pub fn configure<Er>(
        &mut self,
        change: impl Fn(&mut E) -> std::result::Result<(), Er>,
    ) -> Result<()>
    where
        Er: std::error::Error + Send + Sync + 'static,
    {
        let mut probe = self.envs[0].clone();
        change(&mut probe).map_err(|e| Error::Configure(Box::new(e)))?;
        let row_len = probe.obs_layout().row_len();
        if row_len == 0 {
            return Err(Error::EmptyObservation);
        }
        check_memory(
            self.num_envs(),
            probe
                .memory_bytes()
                .saturating_add(buffer_bytes::<E>(row_len)),
        )?;
        for env in &mut self.envs {
            change(env).map_err(|e| Error::Configure(Box::new(e)))?;
        }
        let pool = self.pool.take();
        *self = Self::assemble(std::mem::take(&mut self.envs), self.options, pool);
        Ok(())
    }

    /// How a call over every env runs: `None` on the calling thread, or `Some(min_len)`
    /// on the pool with at least `min_len` envs per task. Only batches of at least
    /// [`PARALLEL_MIN_NANOS`] of work go to the pool, in tasks of at least
    /// [`PARALLEL_TASK_NANOS`] and no more than four tasks per thread (an env then stays
    /// on one thread more often; 4% faster at 256 highway envs than one task per env).
    fn split(&self) -> Option<usize> {
        let threads = self
            .pool
            .as_ref()
            .map_or_else(rayon::current_num_threads, |p| p.0.current_num_threads());
        let per_env = self.envs[0].step_cost().max(1);
        let work = per_env.saturating_mul(self.num_envs() as u64);
        (threads > 1 && work >= PARALLEL_MIN_NANOS).then(|| {
            (PARALLEL_TASK_NANOS.div_ceil(per_env) as usize).max(self.num_envs() / (4 * threads))
        })
    }

    /// Run `f` on this vector env's pool, or on rayon's global pool.
    fn on_pool<R: Send>(pool: &Option<Pool>, f: impl FnOnce() -> R + Send) -> R {
        match pool {
            Some(p) => p.0.install(f),
            None => f(),
        }
    }

    /// Resets the envs whose `mask` entry is true (every env without a mask), env `i`
    /// reseeded with `seeds[i]` first when it is `Some` (else from its own generator).
    /// The others keep their state, results and pending autoreset.
    ///
    /// Errors, before any env moves: `seeds` or `mask` of another length than the
    /// number of envs, a mask of no env, a first reset (or the first after
    /// [`configure`](VecEnv::configure)) that leaves some env out.
    pub fn reset(&mut self, seeds: &[Option<u64>], mask: Option<&[bool]>) -> Result<()> {
        let n = self.num_envs();
        if seeds.len() != n {
            return Err(Error::SeedCount {
                expected: n,
                got: seeds.len(),
            });
        }
        let all = vec![true; n];
        let mask = mask.unwrap_or(&all);
        if mask.len() != n {
            return Err(Error::MaskLength {
                expected: n,
                got: mask.len(),
            });
        }
        if !mask.iter().any(|&m| m) {
            return Err(Error::EmptyMask);
        }
        if !self.ready && !mask.iter().all(|&m| m) {
            return Err(Error::FirstResetMasked);
        }
        let row_len = self.row_len;
        let split = self.split();
        let (envs, obs, lanes, ended, elapsed) = (
            &mut self.envs,
            &mut self.obs,
            &mut self.lanes,
            &mut self.ended,
            &mut self.elapsed,
        );
        let reset_one =
            |((((env, row), lane), (ended, elapsed)), (seed, &on)): ResetItem<'_, E>| {
                if on {
                    E::write_obs(&env.reset(*seed), row);
                    *lane = Lane {
                        info: env.info(),
                        ..Lane::default()
                    };
                    *ended = false;
                    *elapsed = 0;
                }
            };
        match split {
            Some(min_len) => Self::on_pool(&self.pool, || {
                envs.par_iter_mut()
                    .zip(obs.par_chunks_mut(row_len))
                    .zip(lanes.par_iter_mut())
                    .zip(ended.par_iter_mut().zip(elapsed.par_iter_mut()))
                    .zip(seeds.par_iter().zip(mask.par_iter()))
                    .with_min_len(min_len)
                    .for_each(reset_one)
            }),
            None => envs
                .iter_mut()
                .zip(obs.chunks_mut(row_len))
                .zip(lanes.iter_mut())
                .zip(ended.iter_mut().zip(elapsed.iter_mut()))
                .zip(seeds.iter().zip(mask.iter()))
                .for_each(reset_one),
        }
        self.ready = true;
        Ok(())
    }

    /// Steps every env with its action.
    ///
    /// Errors, before any env moves: a step before the first reset (or the first after
    /// [`configure`](VecEnv::configure)), `actions` of another length than the number
    /// of envs, an action outside one env's action space, and with autoreset disabled a
    /// step of an env whose episode ended and that was not reset since.
    pub fn step(&mut self, actions: &[E::Action]) -> Result<()> {
        let n = self.num_envs();
        if !self.ready {
            return Err(Error::NotReset);
        }
        if actions.len() != n {
            return Err(Error::ActionCount {
                expected: n,
                got: actions.len(),
            });
        }
        let space = self.envs[0].action_space();
        if let Some(index) = actions.iter().position(|a| !space.contains(a)) {
            return Err(Error::InvalidAction {
                index,
                action: format!("{:?}", actions[index]),
                space: space.to_string(),
            });
        }
        let (row_len, mode) = (self.row_len, self.options.mode);
        if mode == AutoresetMode::Disabled
            && let Some(index) = self.ended.iter().position(|&e| e)
        {
            return Err(Error::EpisodeEnded { index });
        }
        let limit = self.options.max_episode_steps.unwrap_or(u64::MAX);
        let split = self.split();
        let (envs, obs, final_obs, lanes, ended, elapsed) = (
            &mut self.envs,
            &mut self.obs,
            &mut self.final_obs,
            &mut self.lanes,
            &mut self.ended,
            &mut self.elapsed,
        );
        let step_one =
            |(((((env, row), final_row), lane), (ended, elapsed)), action): StepItem<'_, E>| {
                if mode == AutoresetMode::NextStep && *ended {
                    E::write_obs(&env.reset(None), row);
                    *lane = Lane {
                        info: env.info(),
                        ..Lane::default()
                    };
                    *ended = false;
                    *elapsed = 0;
                    return Ok(());
                }
                let Step {
                    obs: step_obs,
                    reward,
                    terminated,
                    truncated,
                } = env.step(*action)?;
                *elapsed += 1;
                let truncated = truncated || *elapsed >= limit;
                let done = terminated || truncated;
                *lane = Lane {
                    reward,
                    terminated,
                    truncated,
                    info: env.info(),
                    ended: false,
                    final_info: E::Info::default(),
                };
                if done && mode == AutoresetMode::SameStep {
                    E::write_obs(&step_obs, final_row);
                    lane.final_info = std::mem::take(&mut lane.info);
                    lane.ended = true;
                    E::write_obs(&env.reset(None), row);
                    lane.info = env.info();
                    *elapsed = 0;
                    *ended = false;
                } else {
                    E::write_obs(&step_obs, row);
                    *ended = done;
                }
                Ok::<(), rl_core::Error>(())
            };
        let result = match split {
            Some(min_len) => Self::on_pool(&self.pool, || {
                envs.par_iter_mut()
                    .zip(obs.par_chunks_mut(row_len))
                    .zip(final_obs.par_chunks_mut(row_len))
                    .zip(lanes.par_iter_mut())
                    .zip(ended.par_iter_mut().zip(elapsed.par_iter_mut()))
                    .zip(actions.par_iter())
                    .with_min_len(min_len)
                    .try_for_each(step_one)
            }),
            None => envs
                .iter_mut()
                .zip(obs.chunks_mut(row_len))
                .zip(final_obs.chunks_mut(row_len))
                .zip(lanes.iter_mut())
                .zip(ended.iter_mut().zip(elapsed.iter_mut()))
                .zip(actions.iter())
                .try_for_each(step_one),
        };
        result.map_err(Error::from)
    }
}
