//! `HighwayVecCore`: N highway envs stepped together on a thread pool, into preallocated buffers.
//!
//! Each env is an independent [`HighwayEnv`]; a vector step releases the GIL,
//! steps every env in parallel (each writes only its own slice of the
//! buffers) and then hands the buffers to numpy, as fresh arrays or as the
//! same arrays every step (`copy=False` on the Python side).

use env_highway::{HighwayConfig, HighwayEnv, Info};
use numpy::{PyArray1, PyArrayMethods, PyReadonlyArray1, PyUntypedArrayMethods};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyTuple;
use rayon::prelude::*;
use rl_core::Env;

use crate::highway::{config_from_json, obs_array, obs_is_image, parse_json};
use crate::value_error;

/// The least simulation (vehicles times frames over all envs) that a call hands to
/// the thread pool: about 100 us of work at 0.12 us per vehicle-frame. Smaller
/// batches (highway-fast-v0 below 8 envs) step on the calling thread.
const PARALLEL_MIN_WORK: usize = 800;
/// The least simulation per pool task, in vehicle-frames: one env of highway-fast-v0
/// (tasks of 4 envs balanced worse at 8 envs).
const PARALLEL_TASK_WORK: usize = 100;

/// When an env whose episode ended is reset (Gymnasium's `AutoresetMode`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Autoreset {
    /// On the next step, whose action it ignores (the default).
    NextStep,
    /// Within the step that ended it; the final observation and info go in `info`.
    SameStep,
    /// Never: the caller resets the envs it chooses (`reset_mask`).
    Disabled,
}

impl Autoreset {
    pub(crate) fn parse(name: &str) -> PyResult<Self> {
        match name {
            "next_step" | "NextStep" => Ok(Autoreset::NextStep),
            "same_step" | "SameStep" => Ok(Autoreset::SameStep),
            "disabled" | "Disabled" => Ok(Autoreset::Disabled),
            other => Err(PyValueError::new_err(format!(
                "unknown autoreset_mode `{other}`; allowed: next_step, same_step, disabled"
            ))),
        }
    }
}

/// What a reset hands each env: the env, its observation slot, results and
/// autoreset state, and its seed and mask entry.
type ResetItem<'a> = (
    (
        ((&'a mut HighwayEnv, &'a mut [f32]), &'a mut Lane),
        (&'a mut bool, &'a mut u64),
    ),
    (&'a Option<u64>, &'a bool),
);

/// What a step hands each env: the env, its observation and final-observation
/// slots, results and autoreset state, and its action.
type StepItem<'a> = (
    (
        (
            ((&'a mut HighwayEnv, &'a mut [f32]), &'a mut [f32]),
            &'a mut Lane,
        ),
        (&'a mut bool, &'a mut u64),
    ),
    &'a i64,
);

/// The scalar results of one env in one step.
#[derive(Debug, Clone, Copy, Default)]
struct Lane {
    reward: f64,
    terminated: bool,
    truncated: bool,
    /// The info returned for this env: of the step, or of the reset that followed it.
    info: Info,
    /// The env's episode ended in this step and it was reset (`SAME_STEP`): `info`
    /// is the reset's, `final_info` the step's.
    ended: bool,
    final_info: Info,
}

/// N highway envs with one configuration. The Python `rl_driving.HighwayVectorEnv` wraps it.
#[pyclass(module = "rl_driving._native")]
#[derive(Debug)]
pub struct HighwayVecCore {
    envs: Vec<HighwayEnv>,
    mode: Autoreset,
    /// The env's last step ended its episode (`NEXT_STEP`: reset it on the next step).
    pending: Vec<bool>,
    /// The envs have been reset at least once.
    ready: bool,
    /// Truncate an episode after this many steps (Gymnasium's `TimeLimit`), if set.
    max_episode_steps: Option<u64>,
    /// Steps since each env's last reset.
    elapsed: Vec<u64>,
    shape: Vec<usize>,
    obs_len: usize,
    image: bool,
    obs: Vec<f32>,
    final_obs: Vec<f32>,
    lanes: Vec<Lane>,
    /// `None`: rayon's global pool.
    pool: Option<rayon::ThreadPool>,
}

impl HighwayVecCore {
    fn assemble(
        envs: Vec<HighwayEnv>,
        mode: Autoreset,
        max_episode_steps: Option<u64>,
        pool: Option<rayon::ThreadPool>,
    ) -> Self {
        let n = envs.len();
        let shape = envs[0].observation_space().shape().to_vec();
        let obs_len = shape.iter().product();
        let image = obs_is_image(envs[0].config());
        HighwayVecCore {
            envs,
            mode,
            pending: vec![false; n],
            ready: false,
            max_episode_steps,
            elapsed: vec![0; n],
            shape,
            obs_len,
            image,
            obs: vec![0.0; n * obs_len],
            final_obs: vec![0.0; n * obs_len],
            lanes: vec![Lane::default(); n],
            pool,
        }
    }

    /// How a call over every env runs: `None` on the calling thread (the GIL
    /// released), or `Some(min_len)` on the pool with at least `min_len` envs per
    /// task. Handing work to the pool costs tens of microseconds (waking its
    /// threads), so only batches of enough simulation go there: at least
    /// [`PARALLEL_MIN_WORK`] vehicle-frames, and [`PARALLEL_TASK_WORK`] per task,
    /// in no more than four tasks per thread (an env then stays on one thread more
    /// often; 4% faster at 256 envs than one task per env).
    fn split(&self) -> Option<usize> {
        let threads = self
            .pool
            .as_ref()
            .map_or_else(rayon::current_num_threads, |p| p.current_num_threads());
        let config = self.envs[0].config();
        let per_env = (config.frames_per_action() as usize).max(1) * (config.vehicles_count + 1);
        let work = per_env.saturating_mul(self.n());
        (threads > 1 && work >= PARALLEL_MIN_WORK).then(|| {
            PARALLEL_TASK_WORK
                .div_ceil(per_env)
                .max(self.n() / (4 * threads))
        })
    }

    /// Run `f` on this vector env's pool, or on rayon's global pool.
    fn on_pool<R: Send>(pool: &Option<rayon::ThreadPool>, f: impl FnOnce() -> R + Send) -> R {
        match pool {
            Some(p) => p.install(f),
            None => f(),
        }
    }

    fn n(&self) -> usize {
        self.envs.len()
    }

    fn f64s<'py>(&self, py: Python<'py>, f: impl Fn(&Lane) -> f64) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_iter(py, self.lanes.iter().map(f))
    }

    fn bools<'py>(&self, py: Python<'py>, f: impl Fn(&Lane) -> bool) -> Bound<'py, PyArray1<bool>> {
        PyArray1::from_iter(py, self.lanes.iter().map(f))
    }

    /// `(speed, crashed, action, has_action, rewards)` of the infos chosen by `pick`,
    /// `rewards` the four arrays of the reward terms in highway-env's order.
    fn info_arrays<'py>(
        &self,
        py: Python<'py>,
        pick: impl Fn(&Lane) -> &Info,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let speed = self.f64s(py, |l| pick(l).speed);
        let crashed = self.bools(py, |l| pick(l).crashed);
        let action = PyArray1::from_iter(
            py,
            self.lanes
                .iter()
                .map(|l| pick(l).action.map_or(0, |a| a as i64)),
        );
        let has_action = self.bools(py, |l| pick(l).action.is_some());
        let terms = (
            self.f64s(py, |l| pick(l).rewards.collision_reward),
            self.f64s(py, |l| pick(l).rewards.right_lane_reward),
            self.f64s(py, |l| pick(l).rewards.high_speed_reward),
            self.f64s(py, |l| pick(l).rewards.on_road_reward),
        );
        (speed, crashed, action, has_action, terms).into_pyobject(py)
    }
}

#[pymethods]
impl HighwayVecCore {
    /// `num_envs` envs from one whole highway-env config dict in JSON.
    /// `autoreset_mode`: `next_step`, `same_step` or `disabled`; `num_threads`:
    /// a pool of that many threads of its own, else rayon's global pool.
    #[new]
    /// `max_episode_steps`: truncate each episode after that many steps.
    #[pyo3(signature = (num_envs, config_json, autoreset_mode="next_step", num_threads=None, max_episode_steps=None))]
    fn new(
        num_envs: usize,
        config_json: &str,
        autoreset_mode: &str,
        num_threads: Option<usize>,
        max_episode_steps: Option<u64>,
    ) -> PyResult<Self> {
        if max_episode_steps == Some(0) {
            return Err(PyValueError::new_err(
                "max_episode_steps must be at least 1 (or None), got 0",
            ));
        }
        if num_envs == 0 {
            return Err(PyValueError::new_err("num_envs must be at least 1, got 0"));
        }
        let mode = Autoreset::parse(autoreset_mode)?;
        let config: HighwayConfig = config_from_json(config_json)?;
        // One env is built and validated; the others are its copies.
        let first = HighwayEnv::new(config).map_err(value_error)?;
        let envs = vec![first; num_envs];
        let pool = match num_threads {
            None => None,
            Some(0) => {
                return Err(PyValueError::new_err(
                    "num_threads must be at least 1, got 0",
                ));
            }
            Some(t) => Some(
                rayon::ThreadPoolBuilder::new()
                    .num_threads(t)
                    .build()
                    .map_err(|e| PyRuntimeError::new_err(format!("thread pool: {e}")))?,
            ),
        };
        Ok(Self::assemble(envs, mode, max_episode_steps, pool))
    }

    /// The number of envs.
    fn num_envs(&self) -> usize {
        self.n()
    }

    /// Update every env's configuration with a (partial) config dict in JSON; it
    /// takes effect at the next reset, which must follow before a step.
    fn configure(&mut self, config_json: &str) -> PyResult<()> {
        let value = parse_json(config_json)?;
        let mut first = self.envs[0].clone();
        first.configure(&value).map_err(value_error)?;
        for env in &mut self.envs {
            env.configure(&value).map_err(value_error)?;
        }
        let pool = self.pool.take();
        *self = Self::assemble(
            std::mem::take(&mut self.envs),
            self.mode,
            self.max_episode_steps,
            pool,
        );
        Ok(())
    }

    /// The whole configuration as a highway-env config dict in JSON.
    fn config_json(&self) -> String {
        self.envs[0].config().to_json().to_string()
    }

    /// Reset the envs: `seeds[i]` reseeds env `i` first (`None` keeps its
    /// generator); `mask[i]` false leaves env `i` as it is. Returns
    /// `(obs, (speed, crashed, action, has_action, rewards))`.
    #[pyo3(signature = (seeds, mask=None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seeds: Vec<Option<u64>>,
        mask: Option<Vec<bool>>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let n = self.n();
        if seeds.len() != n {
            return Err(PyValueError::new_err(format!(
                "expected one seed per env ({n}), got {}",
                seeds.len()
            )));
        }
        let mask = mask.unwrap_or_else(|| vec![true; n]);
        if mask.len() != n {
            return Err(PyValueError::new_err(format!(
                "reset_mask must have one entry per env ({n}), got {}",
                mask.len()
            )));
        }
        if !self.ready && !mask.iter().all(|&m| m) {
            return Err(PyRuntimeError::new_err(
                "the first reset must reset every env (no reset_mask)",
            ));
        }
        let obs_len = self.obs_len;
        let split = self.split();
        let (envs, obs, lanes, pending, elapsed) = (
            &mut self.envs,
            &mut self.obs,
            &mut self.lanes,
            &mut self.pending,
            &mut self.elapsed,
        );
        let pool = &self.pool;
        let reset_one = |((((env, o), lane), (pending, elapsed)), (seed, &on)): ResetItem<'_>| {
            if on {
                o.copy_from_slice(&env.reset(*seed));
                *lane = Lane {
                    info: *env.info(),
                    ..Lane::default()
                };
                *pending = false;
                *elapsed = 0;
            }
        };
        py.detach(|| match split {
            Some(min_len) => Self::on_pool(pool, || {
                envs.par_iter_mut()
                    .zip(obs.par_chunks_mut(obs_len))
                    .zip(lanes.par_iter_mut())
                    .zip(pending.par_iter_mut().zip(elapsed.par_iter_mut()))
                    .zip(seeds.par_iter().zip(mask.par_iter()))
                    .with_min_len(min_len)
                    .for_each(reset_one)
            }),
            None => envs
                .iter_mut()
                .zip(obs.chunks_mut(obs_len))
                .zip(lanes.iter_mut())
                .zip(pending.iter_mut().zip(elapsed.iter_mut()))
                .zip(seeds.iter().zip(mask.iter()))
                .for_each(reset_one),
        });
        self.ready = true;
        let n = [self.n()];
        let obs = obs_array(py, &self.obs, &n, &self.shape, self.image)?;
        (obs, self.info_arrays(py, |l| &l.info)?).into_pyobject(py)
    }

    /// Step every env with its action (an `int64` array of one action per env).
    ///
    /// Returns `(obs, rewards, terminated, truncated, infos, final)`: `infos` as
    /// from `reset`; `final` is `None`, or in `same_step` mode when some episode
    /// ended, `(ended, final_obs, final_infos)`.
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: PyReadonlyArray1<'py, i64>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let n = self.n();
        if !self.ready {
            return Err(PyRuntimeError::new_err(
                "step called before reset: call reset() first",
            ));
        }
        if actions.len() != n {
            return Err(PyValueError::new_err(format!(
                "expected one action per env ({n}), got {} actions",
                actions.len()
            )));
        }
        let actions = actions.as_slice()?;
        let count = self.envs[0].action_space().n;
        if let Some(i) = actions
            .iter()
            .position(|&a| a < 0 || a as u64 >= count as u64)
        {
            return Err(PyValueError::new_err(format!(
                "invalid action {} for env {i}: the action space is Discrete({count})",
                actions[i]
            )));
        }
        let (obs_len, mode) = (self.obs_len, self.mode);
        let limit = self.max_episode_steps.unwrap_or(u64::MAX);
        let split = self.split();
        let (envs, obs, final_obs, lanes, pending, elapsed) = (
            &mut self.envs,
            &mut self.obs,
            &mut self.final_obs,
            &mut self.lanes,
            &mut self.pending,
            &mut self.elapsed,
        );
        let pool = &self.pool;
        let step_one = |(((((env, o), fo), lane), (pending, elapsed)), &a): StepItem<'_>| {
            if mode == Autoreset::NextStep && *pending {
                o.copy_from_slice(&env.reset(None));
                *lane = Lane {
                    info: *env.info(),
                    ..Lane::default()
                };
                *pending = false;
                *elapsed = 0;
                return Ok(());
            }
            let step = env.step(a as usize)?;
            *elapsed += 1;
            let truncated = step.truncated || *elapsed >= limit;
            let done = step.terminated || truncated;
            *lane = Lane {
                reward: step.reward,
                terminated: step.terminated,
                truncated,
                info: *env.info(),
                ended: false,
                final_info: Info::default(),
            };
            if done && mode == Autoreset::SameStep {
                fo.copy_from_slice(&step.obs);
                lane.final_info = lane.info;
                lane.ended = true;
                o.copy_from_slice(&env.reset(None));
                lane.info = *env.info();
                *elapsed = 0;
            } else {
                o.copy_from_slice(&step.obs);
            }
            *pending = done;
            Ok::<(), rl_core::Error>(())
        };
        let result = py.detach(|| match split {
            Some(min_len) => Self::on_pool(pool, || {
                envs.par_iter_mut()
                    .zip(obs.par_chunks_mut(obs_len))
                    .zip(final_obs.par_chunks_mut(obs_len))
                    .zip(lanes.par_iter_mut())
                    .zip(pending.par_iter_mut().zip(elapsed.par_iter_mut()))
                    .zip(actions.par_iter())
                    .with_min_len(min_len)
                    .try_for_each(step_one)
            }),
            None => envs
                .iter_mut()
                .zip(obs.chunks_mut(obs_len))
                .zip(final_obs.chunks_mut(obs_len))
                .zip(lanes.iter_mut())
                .zip(pending.iter_mut().zip(elapsed.iter_mut()))
                .zip(actions.iter())
                .try_for_each(step_one),
        });
        result.map_err(crate::core_error)?;
        let lead = [n];
        let obs = obs_array(py, &self.obs, &lead, &self.shape, self.image)?;
        let rewards = self.f64s(py, |l| l.reward);
        let terminated = self.bools(py, |l| l.terminated);
        let truncated = self.bools(py, |l| l.truncated);
        let infos = self.info_arrays(py, |l| &l.info)?;
        let final_part = if self.lanes.iter().any(|l| l.ended) {
            let ended = self.bools(py, |l| l.ended);
            let final_obs = obs_array(py, &self.final_obs, &lead, &self.shape, self.image)?;
            let final_infos = self.info_arrays(py, |l| &l.final_info)?;
            Some((ended, final_obs, final_infos))
        } else {
            None
        };
        (obs, rewards, terminated, truncated, infos, final_part).into_pyobject(py)
    }

    /// The observation space of one env as `(low, high, shape, dtype)`.
    fn single_observation_space<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        crate::highway::space_parts(py, &self.envs[0])
    }

    /// The number of discrete actions of one env.
    fn action_count(&self) -> usize {
        self.envs[0].action_space().n
    }

    /// The frame of env `index`, `(H, W, 3)` `uint8`.
    fn render<'py>(&self, py: Python<'py>, index: usize) -> PyResult<Bound<'py, PyAny>> {
        let env = self.envs.get(index).ok_or_else(|| {
            PyValueError::new_err(format!(
                "no env {index}: the vector env has {} envs",
                self.n()
            ))
        })?;
        let frame = py.detach(|| env_highway::render::render(env));
        let shape = [frame.height as usize, frame.width as usize, 3];
        Ok(PyArray1::from_vec(py, frame.pixels)
            .reshape(shape)?
            .into_any())
    }

    /// The simulated time of env `index` \[s\].
    fn time(&self, index: usize) -> PyResult<f64> {
        self.envs
            .get(index)
            .map(HighwayEnv::time)
            .ok_or_else(|| PyValueError::new_err(format!("no env {index}")))
    }
}
