//! `AgentCore`: a DQN agent saved by the runner (`model_seed*/`), loaded with its checks
//! and played greedily on observations from Python.

use std::path::PathBuf;

use agent_dqn::QNetwork;
use numpy::{
    PyArray1, PyArray2, PyArrayDyn, PyArrayMethods, PyReadonlyArrayDyn, PyUntypedArrayMethods,
};
use pyo3::exceptions::{PyFileNotFoundError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use runner::evaluate::AGENT_ENV_FILE;

use crate::value_error;

/// A saved agent's network and the env config saved beside it.
#[pyclass(module = "rl_driving._native", frozen)]
#[derive(Debug)]
pub struct AgentCore {
    network: QNetwork,
    env_json: Option<String>,
}

/// A load error as a Python exception: `FileNotFoundError` for a missing file, else
/// `ValueError` with the reason (a corrupt or mismatched file, a bad checksum).
fn load_error(e: agent_dqn::Error) -> PyErr {
    match &e {
        agent_dqn::Error::Io { source, .. } if source.kind() == std::io::ErrorKind::NotFound => {
            PyFileNotFoundError::new_err(e.to_string())
        }
        _ => value_error(e),
    }
}

impl AgentCore {
    /// The observations of `obs` as rows of the network's input, checked.
    fn rows(&self, obs: &PyReadonlyArrayDyn<'_, f32>) -> PyResult<(Vec<f32>, usize)> {
        let dim = self.network.shape().obs_dim;
        // Before the copy: a broadcast array may hold far more values than memory.
        if obs.len().is_multiple_of(dim) {
            self.network
                .check_batch(obs.len() / dim)
                .map_err(value_error)?;
        }
        let flat: Vec<f32> = match obs.as_slice() {
            Ok(s) => s.to_vec(),
            Err(_) => obs.as_array().iter().copied().collect(),
        };
        if flat.is_empty() || !flat.len().is_multiple_of(dim) {
            return Err(PyValueError::new_err(format!(
                "observation of shape {:?} ({} values): the agent takes observations of {dim} values, \
                 one or a batch of them",
                obs.shape(),
                flat.len()
            )));
        }
        if let Some(bad) = flat.iter().find(|v| !v.is_finite()) {
            return Err(PyValueError::new_err(format!(
                "observation holds {bad}: the agent takes finite values"
            )));
        }
        let rows = flat.len() / dim;
        Ok((flat, rows))
    }
}

#[pymethods]
impl AgentCore {
    /// Loads the agent in folder `path` (`config.json`, `model.safetensors`, and
    /// `env.json` when there is one); a corrupt or mismatched file is refused.
    #[new]
    fn new(path: PathBuf) -> PyResult<Self> {
        let network = agent_dqn::load_network(&path).map_err(load_error)?;
        let env_path = path.join(AGENT_ENV_FILE);
        let env_json = if env_path.exists() {
            let text = std::fs::read_to_string(&env_path)
                .map_err(|e| value_error(format!("{}: {e}", env_path.display())))?;
            Some(rl_io::open_json(&env_path, text).map_err(value_error)?.text)
        } else {
            None
        };
        Ok(AgentCore { network, env_json })
    }

    /// Length of one observation.
    #[getter]
    fn obs_dim(&self) -> usize {
        self.network.shape().obs_dim
    }

    /// Number of actions.
    #[getter]
    fn n_actions(&self) -> usize {
        self.network.shape().n_actions
    }

    /// The env config the agent was trained on, as JSON (`None` when none was saved).
    fn env_config_json(&self) -> Option<String> {
        self.env_json.clone()
    }

    /// The network's shape as JSON (`obs_dim`, `n_actions`, `hidden_layers`, `dueling`,
    /// `encoder`).
    fn network_json(&self) -> PyResult<String> {
        serde_json::to_string(self.network.shape()).map_err(value_error)
    }

    /// Every weight and bias by its name in the safetensors file, in PyTorch's layout
    /// (`[out, in]` weights), as float32 arrays.
    fn tensors<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let dict = PyDict::new(py);
        for t in self.network.to_tensors() {
            let array: Bound<'py, PyArrayDyn<f32>> =
                PyArray1::from_vec(py, t.values).reshape(t.shape)?;
            dict.set_item(t.name, array)?;
        }
        Ok(dict)
    }

    /// The weights the ego gives each row of one observation through the ego attention,
    /// `(heads, rows)`; `None` for a network without one.
    fn attention<'py>(
        &self,
        py: Python<'py>,
        obs: PyReadonlyArrayDyn<'py, f32>,
    ) -> PyResult<Option<Bound<'py, PyArray2<f32>>>> {
        let (flat, rows) = self.rows(&obs)?;
        if rows != 1 {
            return Err(PyValueError::new_err(format!(
                "attention takes one observation of {} values, got {rows}",
                self.network.shape().obs_dim
            )));
        }
        let agent_dqn::Encoder::EgoAttention(encoder) = &self.network.shape().encoder else {
            return Ok(None);
        };
        let heads = encoder.heads;
        let weights = self
            .network
            .attention_weights(&flat)
            .map_err(value_error)?
            .unwrap_or_default();
        let per_head = weights.len() / heads;
        Ok(Some(
            PyArray1::from_vec(py, weights).reshape([heads, per_head])?,
        ))
    }

    /// The action values of one observation or a batch, `(rows, n_actions)`.
    fn q_values<'py>(
        &self,
        py: Python<'py>,
        obs: PyReadonlyArrayDyn<'py, f32>,
    ) -> PyResult<Bound<'py, PyArray2<f32>>> {
        let (flat, rows) = self.rows(&obs)?;
        let q = py
            .detach(|| self.network.q_values_batch(&flat, rows))
            .map_err(value_error)?;
        PyArray1::from_vec(py, q).reshape([rows, self.network.shape().n_actions])
    }

    /// The greedy action of each observation (the first of tied maxima), `(rows,)`.
    fn act<'py>(
        &self,
        py: Python<'py>,
        obs: PyReadonlyArrayDyn<'py, f32>,
    ) -> PyResult<Bound<'py, PyArray1<i64>>> {
        let (flat, rows) = self.rows(&obs)?;
        let actions = py
            .detach(|| self.network.greedy_batch(&flat, rows))
            .map_err(value_error)?;
        Ok(PyArray1::from_vec(
            py,
            actions.into_iter().map(|a| a as i64).collect(),
        ))
    }
}
