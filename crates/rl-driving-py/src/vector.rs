//! `HighwayVecCore`: a `vec_env::VecEnv` of highway envs, its buffers handed to numpy.
//!
//! The vector env (autoreset modes, time limit, thread split, action checks) is
//! `vec_env::VecEnv`; this file converts at the boundary: numpy actions in, the GIL
//! released around each call, observation, reward, flag and info arrays out.

use env_highway::observation::Layout;
use env_highway::{HighwayEnv, Info};
use numpy::{PyArray1, PyReadonlyArray1};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyTuple;
use rl_core::Env;
use vec_env::{AutoresetMode, Lane, VecEnv, VecOptions};

use crate::highway::{config_from_json, obs_value, parse_json};
use crate::value_error;

/// A vector env's error as a Python exception: `RuntimeError` for a call out of order
/// (a step before the reset, a first reset with a mask) or a pool that did not start,
/// `ValueError` for the rest (a size over budget, a bad action, seeds or mask).
pub(crate) fn vec_error(e: vec_env::Error) -> PyErr {
    match e {
        vec_env::Error::NotReset
        | vec_env::Error::FirstResetMasked
        | vec_env::Error::ThreadPool(_) => PyRuntimeError::new_err(e.to_string()),
        vec_env::Error::Core(e) => crate::core_error(e),
        other => PyValueError::new_err(other.to_string()),
    }
}

/// An autoreset mode by Gymnasium's name, as Python gives it.
pub(crate) fn autoreset_mode(name: &str) -> PyResult<AutoresetMode> {
    name.parse().map_err(vec_error)
}

/// One `f64` per env, from its lane of results.
pub(crate) fn f64s<'py, I>(
    py: Python<'py>,
    lanes: &[Lane<I>],
    f: impl Fn(&Lane<I>) -> f64,
) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_iter(py, lanes.iter().map(f))
}

/// One `bool` per env, from its lane of results.
pub(crate) fn bools<'py, I>(
    py: Python<'py>,
    lanes: &[Lane<I>],
    f: impl Fn(&Lane<I>) -> bool,
) -> Bound<'py, PyArray1<bool>> {
    PyArray1::from_iter(py, lanes.iter().map(f))
}

/// The actions of a step as the envs take them, refused when one is negative (outside every
/// discrete space: no `usize` to hand on).
pub(crate) fn checked_actions(given: &[i64], space: String, out: &mut Vec<usize>) -> PyResult<()> {
    if let Some(index) = given.iter().position(|&a| a < 0) {
        return Err(vec_error(vec_env::Error::InvalidAction {
            index,
            action: given[index].to_string(),
            space,
        }));
    }
    out.clear();
    out.extend(given.iter().map(|&a| a as usize));
    Ok(())
}

/// An env type whose vector env crosses into Python: the arrays of its infos, of the
/// lanes' `info` or (`final_infos`) their `final_info`.
pub(crate) trait InfoArrays:
    vec_env::BatchEnv<Obs = Vec<f32>, Action = usize, ActSpace = rl_core::Discrete>
{
    fn info_arrays<'py>(
        py: Python<'py>,
        lanes: &[Lane<Self::Info>],
        final_infos: bool,
    ) -> PyResult<Bound<'py, PyTuple>>;
}

/// How a vector env's observations cross: the layout of one.
pub(crate) struct ObsShape<'a> {
    pub layout: &'a Layout,
}

/// Resets `vec` with the GIL released: `(obs, infos)`.
pub(crate) fn reset_parts<'py, E: InfoArrays>(
    py: Python<'py>,
    vec: &mut VecEnv<E>,
    seeds: Vec<Option<u64>>,
    mask: Option<Vec<bool>>,
    obs: ObsShape<'_>,
) -> PyResult<Bound<'py, PyTuple>> {
    py.detach(|| vec.reset(&seeds, mask.as_deref()))
        .map_err(vec_error)?;
    let lead = [vec.num_envs()];
    let array = obs_value(py, vec.obs(), &lead, obs.layout)?;
    (array, E::info_arrays(py, vec.lanes(), false)?).into_pyobject(py)
}

/// Steps `vec` with the GIL released: `(obs, rewards, terminated, truncated, infos,
/// final)`, `final` `None` or, when some episode ended in `same_step` mode, `(ended,
/// final_obs, final_infos)`. `buffer` holds the actions as the envs take them.
pub(crate) fn step_parts<'py, E: InfoArrays>(
    py: Python<'py>,
    vec: &mut VecEnv<E>,
    actions: &[i64],
    buffer: &mut Vec<usize>,
    obs: ObsShape<'_>,
) -> PyResult<Bound<'py, PyTuple>> {
    let space = vec.envs()[0].action_space().to_string();
    checked_actions(actions, space, buffer)?;
    py.detach(|| vec.step(buffer)).map_err(vec_error)?;
    let lanes = vec.lanes();
    let lead = [vec.num_envs()];
    let array = obs_value(py, vec.obs(), &lead, obs.layout)?;
    let rewards = f64s(py, lanes, |l| l.reward);
    let terminated = bools(py, lanes, |l| l.terminated);
    let truncated = bools(py, lanes, |l| l.truncated);
    let infos = E::info_arrays(py, lanes, false)?;
    let final_part = if vec.any_ended() {
        let ended = bools(py, lanes, |l| l.ended);
        let final_obs = obs_value(py, vec.final_obs(), &lead, obs.layout)?;
        Some((ended, final_obs, E::info_arrays(py, lanes, true)?))
    } else {
        None
    };
    (array, rewards, terminated, truncated, infos, final_part).into_pyobject(py)
}

impl InfoArrays for HighwayEnv {
    /// `(speed, crashed, action, has_action, rewards)`, `rewards` the four arrays of the
    /// reward terms in highway-env's order.
    fn info_arrays<'py>(
        py: Python<'py>,
        lanes: &[Lane<Info>],
        final_infos: bool,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let pick = |l: &Lane<Info>| if final_infos { l.final_info } else { l.info };
        let speed = f64s(py, lanes, |l| pick(l).speed);
        let crashed = bools(py, lanes, |l| pick(l).crashed);
        let action = PyArray1::from_iter(
            py,
            lanes.iter().map(|l| pick(l).action.map_or(0, |a| a as i64)),
        );
        let has_action = bools(py, lanes, |l| pick(l).action.is_some());
        let terms = (
            f64s(py, lanes, |l| pick(l).rewards.collision_reward),
            f64s(py, lanes, |l| pick(l).rewards.right_lane_reward),
            f64s(py, lanes, |l| pick(l).rewards.high_speed_reward),
            f64s(py, lanes, |l| pick(l).rewards.on_road_reward),
        );
        (speed, crashed, action, has_action, terms).into_pyobject(py)
    }
}

/// N highway envs with one configuration. The Python `rl_driving.HighwayVectorEnv` wraps it.
#[pyclass(module = "rl_driving._native")]
#[derive(Debug)]
pub struct HighwayVecCore {
    vec: VecEnv<HighwayEnv>,
    /// How one observation crosses: its parts' shapes and dtypes.
    layout: Layout,
    /// The actions of the last step as the envs take them, reused from step to step.
    actions: Vec<usize>,
}

impl HighwayVecCore {
    fn new_shape(&mut self) {
        let env = &self.vec.envs()[0];
        self.layout = env.observation_layout();
    }

    fn env(&self, index: usize) -> PyResult<&HighwayEnv> {
        self.vec.envs().get(index).ok_or_else(|| {
            PyValueError::new_err(format!(
                "no env {index}: the vector env has {} envs",
                self.vec.num_envs()
            ))
        })
    }
}

#[pymethods]
impl HighwayVecCore {
    /// `num_envs` envs from one whole highway-env config dict in JSON.
    /// `autoreset_mode`: `next_step`, `same_step` or `disabled`; `num_threads`:
    /// a pool of that many threads of its own, else rayon's global pool.
    /// `max_episode_steps`: truncate each episode after that many steps.
    #[new]
    #[pyo3(signature = (num_envs, config_json, autoreset_mode="next_step", num_threads=None, max_episode_steps=None))]
    fn new(
        num_envs: usize,
        config_json: &str,
        autoreset_mode: &str,
        num_threads: Option<usize>,
        max_episode_steps: Option<u64>,
    ) -> PyResult<Self> {
        let options = VecOptions {
            mode: self::autoreset_mode(autoreset_mode)?,
            max_episode_steps,
            num_threads,
        };
        let config = config_from_json(config_json)?;
        config
            .require_one_controlled("the native vector env")
            .map_err(value_error)?;
        let env = HighwayEnv::new(config).map_err(value_error)?;
        let vec = VecEnv::new(env, num_envs, options).map_err(vec_error)?;
        let mut core = HighwayVecCore {
            vec,
            layout: Layout::Tuple(Vec::new()),
            actions: Vec::new(),
        };
        core.new_shape();
        Ok(core)
    }

    /// The number of envs.
    fn num_envs(&self) -> usize {
        self.vec.num_envs()
    }

    /// Update every env's configuration with a (partial) config dict in JSON; it
    /// takes effect at the next reset, which must follow before a step.
    fn configure(&mut self, config_json: &str) -> PyResult<()> {
        let value = parse_json(config_json)?;
        let config = self.vec.envs()[0].config().clone().updated(&value);
        config
            .and_then(|c| c.require_one_controlled("the native vector env"))
            .map_err(value_error)?;
        self.vec
            .configure(|env| env.configure(&value))
            .map_err(|e| match e {
                vec_env::Error::Configure(inner) => value_error(inner),
                other => vec_error(other),
            })?;
        self.new_shape();
        Ok(())
    }

    /// The whole configuration as a highway-env config dict in JSON.
    fn config_json(&self) -> String {
        self.vec.envs()[0].config().to_json().to_string()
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
        let obs = ObsShape {
            layout: &self.layout,
        };
        reset_parts(py, &mut self.vec, seeds, mask, obs)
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
        let obs = ObsShape {
            layout: &self.layout,
        };
        step_parts(
            py,
            &mut self.vec,
            actions.as_slice()?,
            &mut self.actions,
            obs,
        )
    }

    /// The observation space of one env as `(low, high, shape, dtype)`, or `("tuple", [parts])`.
    fn single_observation_space<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        crate::highway::space_parts(py, self.vec.envs()[0].observation_space(), &self.layout)
    }

    /// The number of discrete actions of one env.
    fn action_count(&self) -> usize {
        self.vec.envs()[0].action_space().n
    }

    /// The frame of env `index`, `(H, W, 3)` `uint8`.
    fn render<'py>(&self, py: Python<'py>, index: usize) -> PyResult<Bound<'py, PyAny>> {
        let env = self.env(index)?;
        let frame = py.detach(|| env_highway::render::render(env));
        crate::highway::frame_array(py, frame)
    }

    /// The simulated time of env `index` \[s\].
    fn time(&self, index: usize) -> PyResult<f64> {
        self.vec
            .envs()
            .get(index)
            .map(HighwayEnv::time)
            .ok_or_else(|| PyValueError::new_err(format!("no env {index}")))
    }
}
