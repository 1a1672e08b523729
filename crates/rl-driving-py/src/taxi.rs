//! `TaxiCore`: Taxi-v3 (Taxi-v4 with its options), with Gymnasium's `info` and ANSI render.

use env_taxi::{Taxi, TaxiConfig};
use numpy::PyArray1;
use pyo3::intern;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};
use rl_core::Env;

use crate::{core_error, discrete_action, value_error};

/// One Taxi env without a time limit of its own (Gymnasium's `TimeLimit` adds the 200 steps).
#[pyclass(module = "rl_driving._native")]
#[derive(Debug, Clone)]
pub struct TaxiCore {
    env: Taxi,
}

impl TaxiCore {
    fn info<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let info = self.env.info().map_err(core_error)?;
        let d = PyDict::new(py);
        d.set_item(intern!(py, "prob"), info.prob)?;
        let mask: Vec<i8> = info.action_mask.iter().map(|&m| m as i8).collect();
        d.set_item(intern!(py, "action_mask"), PyArray1::from_vec(py, mask))?;
        Ok(d)
    }
}

#[pymethods]
impl TaxiCore {
    /// `gym.make("Taxi-v4", is_rainy=..., fickle_passenger=...)`'s options; both off is Taxi-v3.
    #[new]
    #[pyo3(signature = (is_rainy=false, fickle_passenger=false))]
    fn new(is_rainy: bool, fickle_passenger: bool) -> Self {
        TaxiCore {
            env: Taxi::new(TaxiConfig {
                is_rainy,
                fickle_passenger,
            }),
        }
    }

    /// A new episode: `(state, info)`.
    #[pyo3(signature = (seed=None))]
    fn reset<'py>(&mut self, py: Python<'py>, seed: Option<i128>) -> PyResult<Bound<'py, PyTuple>> {
        let seed = crate::seed(seed)?;
        let state = self.env.reset(seed);
        (state, self.info(py)?).into_pyobject(py)
    }

    /// One step: `(state, reward, terminated, truncated, info)`.
    fn step<'py>(&mut self, py: Python<'py>, action: i64) -> PyResult<Bound<'py, PyTuple>> {
        let action = discrete_action(action, 6)?;
        let step = self.env.step(action).map_err(core_error)?;
        (
            step.obs,
            step.reward,
            step.terminated,
            step.truncated,
            self.info(py)?,
        )
            .into_pyobject(py)
    }

    /// Gymnasium's ANSI text of the current state.
    fn render(&self) -> PyResult<String> {
        self.env.render().map_err(value_error)
    }

    /// The current state, `None` before the first reset.
    fn state(&self) -> Option<usize> {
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
