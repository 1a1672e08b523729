//! `ScenarioVecCore`: a `vec_env::VecEnv` of one scenario id's envs, its buffers handed to
//! numpy, as `HighwayVecCore` does for highway-v0.

use env_highway::observation::Layout;
use env_highway::scenarios::any::AnyScenarioEnv;
use env_highway::scenarios::env::ScenarioInfo;
use numpy::{PyArray1, PyReadonlyArray1};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyList, PyTuple};
use vec_env::{Lane, VecEnv, VecOptions};

use crate::highway::parse_json;
use crate::value_error;
use crate::vector::{
    InfoArrays, ObsShape, autoreset_mode, bools, f64s, reset_parts, step_parts, vec_error,
};

/// N envs of one scenario id with one configuration. The Python
/// `rl_driving.vector.ScenarioVectorEnv` wraps it.
#[pyclass(module = "rl_driving._native")]
#[derive(Debug)]
pub struct ScenarioVecCore {
    vec: VecEnv<AnyScenarioEnv>,
    /// How one observation crosses: its parts' shapes and dtypes.
    layout: Layout,
    actions: Vec<usize>,
}

/// `(speed, crashed, action, has_action, rewards, success, has_success, agents)`;
/// `rewards` a list of `(name, values)` in the env's order; `agents` a list with, for each
/// env, `None` or its `(agents_rewards, agents_terminated)` tuples (the intersection's).
impl InfoArrays for AnyScenarioEnv {
    fn info_arrays<'py>(
        py: Python<'py>,
        lanes: &[Lane<ScenarioInfo>],
        final_infos: bool,
    ) -> PyResult<Bound<'py, PyTuple>> {
        fn chosen(l: &Lane<ScenarioInfo>, final_infos: bool) -> &ScenarioInfo {
            if final_infos { &l.final_info } else { &l.info }
        }
        let speed = f64s(py, lanes, |l| chosen(l, final_infos).speed);
        let crashed = bools(py, lanes, |l| chosen(l, final_infos).crashed);
        let action = PyArray1::from_iter(
            py,
            lanes
                .iter()
                .map(|l| chosen(l, final_infos).action.map_or(0, |a| a as i64)),
        );
        let has_action = bools(py, lanes, |l| chosen(l, final_infos).action.is_some());
        // Every env of the vector has the same terms, in the same order; a final info is
        // empty where no episode ended.
        let names: Vec<&'static str> = lanes
            .iter()
            .map(|l| chosen(l, final_infos))
            .find(|info| !info.rewards.is_empty())
            .map_or_else(Vec::new, |info| info.rewards.iter().map(|r| r.0).collect());
        let rewards = PyList::empty(py);
        for (k, name) in names.iter().enumerate() {
            let values = f64s(py, lanes, |l| {
                chosen(l, final_infos).rewards.get(k).map_or(0.0, |r| r.1)
            });
            rewards.append((name, values))?;
        }
        let success = bools(py, lanes, |l| {
            chosen(l, final_infos).is_success == Some(true)
        });
        let has_success = bools(py, lanes, |l| chosen(l, final_infos).is_success.is_some());
        let agents = PyList::empty(py);
        for l in lanes {
            let info = chosen(l, final_infos);
            if info.agents_rewards.is_empty() {
                agents.append(py.None())?;
            } else {
                let rewards = PyTuple::new(py, &info.agents_rewards)?;
                let done = PyTuple::new(py, &info.agents_terminated)?;
                agents.append((rewards, done))?;
            }
        }
        (
            speed,
            crashed,
            action,
            has_action,
            rewards,
            success,
            has_success,
            agents,
        )
            .into_pyobject(py)
    }
}

#[pymethods]
impl ScenarioVecCore {
    /// `num_envs` envs of `env_id` from a config dict in JSON (over the id's defaults);
    /// the other arguments as `HighwayVecCore`'s.
    #[new]
    #[pyo3(signature = (env_id, num_envs, config_json, autoreset_mode="next_step", num_threads=None, max_episode_steps=None))]
    fn new(
        env_id: &str,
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
        let config = parse_json(config_json)?;
        let env = AnyScenarioEnv::new(env_id, &config, 0).map_err(value_error)?;
        env.require_one_controlled("the native vector env")
            .map_err(value_error)?;
        let layout = env.observation_layout();
        let vec = VecEnv::new(env, num_envs, options).map_err(vec_error)?;
        Ok(ScenarioVecCore {
            vec,
            layout,
            actions: Vec::new(),
        })
    }

    /// The number of envs.
    fn num_envs(&self) -> usize {
        self.vec.num_envs()
    }

    /// Update every env's configuration with a (partial) config dict in JSON; it takes
    /// effect at the next reset, which must follow before a step.
    fn configure(&mut self, config_json: &str) -> PyResult<()> {
        let value = parse_json(config_json)?;
        let mut probe = self.vec.envs()[0].clone();
        probe.configure(&value).map_err(value_error)?;
        probe
            .require_one_controlled("the native vector env")
            .map_err(value_error)?;
        self.vec
            .configure(|env| env.configure(&value))
            .map_err(|e| match e {
                vec_env::Error::Configure(inner) => value_error(inner),
                other => vec_error(other),
            })?;
        self.layout = self.vec.envs()[0].observation_layout();
        Ok(())
    }

    /// The whole configuration as a highway-env config dict in JSON.
    fn config_json(&self) -> String {
        self.vec.envs()[0].config_json().to_string()
    }

    /// Reset the envs as `HighwayVecCore.reset`; returns `(obs, infos)`.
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

    /// Step every env as `HighwayVecCore.step`: `(obs, rewards, terminated, truncated,
    /// infos, final)`.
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

    /// The observation space of one env as `(low, high, shape, dtype)`.
    fn single_observation_space<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        crate::highway::space_parts(py, self.vec.envs()[0].observation_space(), &self.layout)
    }

    /// The number of discrete actions of one env.
    fn action_count(&self) -> usize {
        self.vec.envs()[0].action_count()
    }

    /// The frame of env `index`, `(H, W, 3)` `uint8`.
    fn render<'py>(&self, py: Python<'py>, index: usize) -> PyResult<Bound<'py, PyAny>> {
        let env = self.vec.envs().get(index).ok_or_else(|| {
            PyValueError::new_err(format!(
                "no env {index}: the vector env has {} envs",
                self.vec.num_envs()
            ))
        })?;
        let frame = py.detach(|| env.render());
        crate::highway::frame_array(py, frame)
    }

    /// The simulated time of env `index` \[s\].
    fn time(&self, index: usize) -> PyResult<f64> {
        self.vec
            .envs()
            .get(index)
            .map(AnyScenarioEnv::time)
            .ok_or_else(|| PyValueError::new_err(format!("no env {index}")))
    }
}
