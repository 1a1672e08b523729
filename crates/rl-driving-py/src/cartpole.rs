//! `CartPoleCore` and `CartPoleVecCore`: CartPole-v1, one env or N stepped together in one loop.

use env_cartpole::{CartPole, CartPoleConfig, CartPoleVec, KinematicsIntegrator, VecStep};
use numpy::{PyArray1, PyArrayMethods, PyReadonlyArray1, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyTuple;
use rl_core::Env;
use vec_env::AutoresetMode;

use crate::{core_error, discrete_action, value_error};

fn config(
    sutton_barto_reward: bool,
    kinematics_integrator: &str,
    max_episode_steps: Option<usize>,
) -> PyResult<CartPoleConfig> {
    let kinematics_integrator: KinematicsIntegrator =
        kinematics_integrator.parse().map_err(value_error)?;
    Ok(CartPoleConfig {
        sutton_barto_reward,
        max_episode_steps,
        kinematics_integrator,
    })
}

/// One CartPole-v1 without a time limit of its own (Gymnasium's `TimeLimit` adds it).
#[pyclass(module = "rl_driving._native")]
#[derive(Debug, Clone)]
pub struct CartPoleCore {
    env: CartPole,
}

#[pymethods]
impl CartPoleCore {
    /// `gym.make("CartPole-v1", sutton_barto_reward=..., kinematics_integrator=...)`'s options.
    #[new]
    #[pyo3(signature = (sutton_barto_reward=false, kinematics_integrator="euler"))]
    fn new(sutton_barto_reward: bool, kinematics_integrator: &str) -> PyResult<Self> {
        let config = config(sutton_barto_reward, kinematics_integrator, None)?;
        Ok(CartPoleCore {
            env: CartPole::new(config),
        })
    }

    /// A new episode, the state drawn from `[low, high)` (default +-0.05).
    #[pyo3(signature = (seed=None, low=-0.05, high=0.05))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seed: Option<i128>,
        low: f64,
        high: f64,
    ) -> PyResult<Bound<'py, PyArray1<f32>>> {
        let seed = crate::seed(seed)?;
        let obs = self
            .env
            .reset_with_bounds(seed, low, high)
            .map_err(value_error)?;
        Ok(PyArray1::from_slice(py, &obs))
    }

    /// One step: `(obs, reward, terminated, truncated)`.
    fn step<'py>(&mut self, py: Python<'py>, action: i64) -> PyResult<Bound<'py, PyTuple>> {
        let action = discrete_action(action, 2)?;
        let step = self.env.step(action).map_err(core_error)?;
        (
            PyArray1::from_slice(py, &step.obs),
            step.reward,
            step.terminated,
            step.truncated,
        )
            .into_pyobject(py)
    }

    /// The float64 state `(x, x_dot, theta, theta_dot)`, `None` before the first reset.
    fn state(&self) -> Option<[f64; 4]> {
        self.env.state()
    }

    /// An exact copy.
    fn __copy__(&self) -> Self {
        self.clone()
    }

    /// An exact copy (`copy.deepcopy`).
    fn __deepcopy__(&self, _memo: &Bound<'_, PyAny>) -> Self {
        self.clone()
    }
}

/// N CartPole-v1 envs in one loop (`CartPoleVec`).
#[pyclass(module = "rl_driving._native")]
#[derive(Debug)]
pub struct CartPoleVecCore {
    vec: CartPoleVec,
    out: VecStep,
    mode: AutoresetMode,
    ready: bool,
}

#[pymethods]
impl CartPoleVecCore {
    /// `num_envs` envs truncated after `max_episode_steps` (`None`: never).
    #[new]
    #[pyo3(signature = (num_envs, max_episode_steps=Some(500), autoreset_mode="next_step", sutton_barto_reward=false, kinematics_integrator="euler"))]
    fn new(
        num_envs: usize,
        max_episode_steps: Option<usize>,
        autoreset_mode: &str,
        sutton_barto_reward: bool,
        kinematics_integrator: &str,
    ) -> PyResult<Self> {
        let mode = crate::vector::autoreset_mode(autoreset_mode)?;
        if mode == AutoresetMode::Disabled {
            return Err(PyValueError::new_err(
                "the CartPole vector env autoresets: use next_step or same_step",
            ));
        }
        let config = config(
            sutton_barto_reward,
            kinematics_integrator,
            max_episode_steps,
        )?;
        let vec = CartPoleVec::new(num_envs, config).map_err(value_error)?;
        Ok(CartPoleVecCore {
            out: VecStep::new(num_envs),
            vec,
            mode,
            ready: false,
        })
    }

    /// Reset every env, env `i` reseeded from `seed + i` when a seed is given.
    #[pyo3(signature = (seed=None))]
    fn reset<'py>(&mut self, py: Python<'py>, seed: Option<i128>) -> PyResult<Bound<'py, PyAny>> {
        let seed = crate::seed(seed)?;
        let obs = self.vec.reset(seed);
        self.ready = true;
        let n = obs.len();
        Ok(PyArray1::from_slice(py, obs.as_flattened())
            .reshape([n, 4])?
            .into_any())
    }

    /// Step every env: `(obs, rewards, terminated, truncated, final)`, `final`
    /// `None` or, in `same_step` mode when an episode ended, `(ended, final_obs)`.
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: PyReadonlyArray1<'py, i64>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let n = self.vec.num_envs();
        if actions.len() != n {
            return Err(PyValueError::new_err(format!(
                "expected one action per env ({n}), got {} actions",
                actions.len()
            )));
        }
        let raw = actions.as_slice()?;
        if let Some(i) = raw.iter().position(|&a| !(0..=1).contains(&a)) {
            return Err(PyValueError::new_err(format!(
                "invalid action {} for env {i}: the action space is Discrete(2)",
                raw[i]
            )));
        }
        if !self.ready {
            return Err(pyo3::exceptions::PyRuntimeError::new_err(
                "step called before reset: call reset() first",
            ));
        }
        let actions: Vec<usize> = raw.iter().map(|&a| a as usize).collect();
        let (vec, out) = (&mut self.vec, &mut self.out);
        py.detach(|| vec.step(&actions, out)).map_err(value_error)?;
        let flat = |o: &VecStep| PyArray1::from_slice(py, o.obs_flat()).reshape([n, 4]);
        let rewards = PyArray1::from_slice(py, self.out.rewards());
        let terminated = PyArray1::from_slice(py, self.out.terminated());
        let truncated = PyArray1::from_slice(py, self.out.truncated());
        let mut final_part = None;
        if self.mode == AutoresetMode::SameStep {
            let ended: Vec<bool> = (0..n)
                .map(|i| self.out.terminated()[i] || self.out.truncated()[i])
                .collect();
            if ended.iter().any(|&e| e) {
                let final_obs = flat(&self.out)?;
                self.vec
                    .reset_finished(&mut self.out)
                    .map_err(value_error)?;
                final_part = Some((PyArray1::from_vec(py, ended), final_obs));
            }
        }
        let obs = flat(&self.out)?;
        (obs, rewards, terminated, truncated, final_part).into_pyobject(py)
    }
}
