//! `rl_driving._native`: the environments of the workspace as Python classes.
//!
//! The binding is thin: it converts at the boundary (JSON config dicts to
//! configs, numpy arrays to and from slices) and calls the library crates; no
//! simulation logic lives here. Saved agents (`AgentCore`) load through `agent-dqn`, with
//! its checks. `train_highway` runs one seed of the runner's highway training
//! (`experiments`) with the GIL released. The pure-Python package `rl_driving` (in
//! `python/`) wraps these classes into Gymnasium envs and vector envs.
//!
//! Errors cross as Python exceptions with the Rust message: `ValueError` for a
//! bad value (a config, an action out of range), `TypeError` for a wrong type,
//! `RuntimeError` for a call out of order. A vector step releases the GIL and
//! steps its envs on a rayon thread pool.

use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;

mod agent;
mod cartpole;
mod highway;
mod scenario;
mod scenario_vector;
mod taxi;
mod train;
mod vector;

/// A Rust error as a Python `ValueError` with the same message.
pub(crate) fn value_error(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// An error of the environment contract as a Python exception: `RuntimeError`
/// for a step before the first reset, `ValueError` for the rest (a bad action).
pub(crate) fn core_error(e: rl_core::Error) -> PyErr {
    match e {
        rl_core::Error::NotReset => {
            PyRuntimeError::new_err("step called before reset: call reset() first")
        }
        other => PyValueError::new_err(other.to_string()),
    }
}

/// An action given from Python as a discrete action index of a space of `n`
/// actions: any integer, range-checked here so that a negative or too large
/// one is a `ValueError` naming the space.
pub(crate) fn discrete_action(action: i64, n: usize) -> PyResult<usize> {
    if action < 0 || action as u64 >= n as u64 {
        return Err(PyValueError::new_err(format!(
            "invalid action {action}: the action space is Discrete({n})"
        )));
    }
    Ok(action as usize)
}

/// One action per agent from Python, each checked as [`discrete_action`].
pub(crate) fn discrete_actions(actions: Vec<i64>, n: usize) -> PyResult<Vec<usize>> {
    actions.into_iter().map(|a| discrete_action(a, n)).collect()
}

/// A seed from Python: a non-negative integer below 2^64.
pub(crate) fn seed(seed: Option<i128>) -> PyResult<Option<u64>> {
    seed.map(|s| {
        u64::try_from(s).map_err(|_| {
            PyValueError::new_err(format!(
                "invalid seed {s}: a seed is an integer in [0, 2^64)"
            ))
        })
    })
    .transpose()
}

/// The module `rl_driving._native`.
#[pymodule]
#[pyo3(name = "_native")]
fn native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<highway::HighwayCore>()?;
    m.add_class::<scenario::ScenarioCore>()?;
    m.add_class::<vector::HighwayVecCore>()?;
    m.add_class::<scenario_vector::ScenarioVecCore>()?;
    m.add_class::<cartpole::CartPoleCore>()?;
    m.add_class::<cartpole::CartPoleVecCore>()?;
    m.add_class::<taxi::TaxiCore>()?;
    m.add_class::<agent::AgentCore>()?;
    m.add_function(wrap_pyfunction!(highway::highway_default_config, m)?)?;
    m.add_function(wrap_pyfunction!(scenario::scenario_ids, m)?)?;
    m.add_function(wrap_pyfunction!(scenario::scenario_default_config, m)?)?;
    m.add_function(wrap_pyfunction!(train::train_highway, m)?)?;
    m.add_function(wrap_pyfunction!(train::run_names, m)?)?;
    m.add_function(wrap_pyfunction!(train::highway_metric_paths, m)?)?;
    m.add_function(wrap_pyfunction!(train::line_chart, m)?)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use pyo3::exceptions::{PyRuntimeError, PyValueError};

    fn message(e: &PyErr) -> String {
        Python::attach(|py| e.value(py).to_string())
    }

    #[test]
    fn errors_cross_as_the_python_exceptions_the_docs_name() {
        Python::initialize();
        Python::attach(|py| {
            let e = discrete_action(5, 5).unwrap_err();
            assert!(e.is_instance_of::<PyValueError>(py));
            assert_eq!(
                message(&e),
                "invalid action 5: the action space is Discrete(5)"
            );
            assert!(discrete_action(-1, 5).is_err());
            assert_eq!(discrete_action(4, 5).unwrap(), 4);
            let e = core_error(rl_core::Error::NotReset);
            assert!(e.is_instance_of::<PyRuntimeError>(py));
            assert!(seed(Some(-1)).is_err());
            assert!(seed(Some(1 << 64)).is_err());
            assert_eq!(seed(Some((1 << 64) - 1)).unwrap(), Some(u64::MAX));
        });
    }

    #[test]
    fn a_bad_config_is_a_value_error_naming_the_key() {
        Python::initialize();
        let e = highway::config_from_json(r#"{"lanes_count": 0}"#).unwrap_err();
        Python::attach(|py| assert!(e.is_instance_of::<PyValueError>(py)));
        assert!(message(&e).contains("lanes_count"), "{}", message(&e));
        let e = highway::config_from_json("{").unwrap_err();
        assert!(
            message(&e).starts_with("not a JSON document"),
            "{}",
            message(&e)
        );
        let e = vector::autoreset_mode("sometimes").unwrap_err();
        assert!(message(&e).contains("next_step, same_step, disabled"));
    }

    /// `train_highway` with `dry_run`: only the options' checks.
    fn check_training(experiment: &str, set_json: &str, env_set_json: &str) -> PyResult<String> {
        Python::attach(|py| {
            train::train_highway(
                py,
                experiment,
                "unused".into(),
                0,
                None,
                set_json,
                env_set_json,
                false,
                0,
                None,
                1,
                None,
                true,
            )
        })
    }

    #[test]
    fn changes_cross_as_json_objects_and_a_bad_one_is_a_value_error_naming_the_key() {
        Python::initialize();
        for experiment in train::run_names() {
            check_training(experiment, "{}", "{}").unwrap();
        }
        check_training(
            "highway-ddqn",
            r#"{"learning_rate": 1e-4, "double_q": false}"#,
            r#"{"lanes_count": 3, "reward_speed_range": [15, 20]}"#,
        )
        .unwrap();
        for (set_json, env_set_json, says) in [
            (
                r#"{"learning_rat": 1}"#,
                "{}",
                "unknown config key `learning_rat`",
            ),
            (r#"{"a=b": 1}"#, "{}", "set: `a=b` is not a config key"),
            ("{}", r#"{"lane_count": 3}"#, "lane_count"),
            ("{}", "[3]", "env_set must be a JSON object"),
        ] {
            let e = check_training("highway-ddqn", set_json, env_set_json).unwrap_err();
            Python::attach(|py| assert!(e.is_instance_of::<PyValueError>(py)));
            assert!(message(&e).contains(says), "{}", message(&e));
        }
        let e = check_training("highway-fast", "{}", "{}").unwrap_err();
        assert_eq!(
            message(&e),
            format!(
                "unknown experiment `highway-fast`; the known ones are: {}",
                train::run_names().join(", ")
            )
        );
    }

    #[test]
    fn vector_env_errors_cross_as_value_or_runtime_errors() {
        Python::initialize();
        Python::attach(|py| {
            let e = vector::vec_error(vec_env::Error::NotReset);
            assert!(e.is_instance_of::<PyRuntimeError>(py));
            let e = vector::vec_error(vec_env::check_memory(1 << 40, 1 << 20).unwrap_err());
            assert!(e.is_instance_of::<PyValueError>(py));
            assert!(
                message(&e).contains("the limit is 4.0 GiB"),
                "{}",
                message(&e)
            );
            let e = vector::vec_error(vec_env::Error::Core(rl_core::Error::NotReset));
            assert!(e.is_instance_of::<PyRuntimeError>(py));
        });
    }
}
