//! `ScenarioCore`: one env of highway-env's other scenarios (merge, roundabout, two-way,
//! u-turn), by its id, configured by a highway-env config dict in JSON.

use env_highway::scenarios::any::{self, AnyScenarioEnv};
use env_highway::scenarios::env::ScenarioInfo;
use pyo3::exceptions::PyValueError;
use pyo3::intern;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

use crate::highway::{obs_value, parse_json, space_parts};
use crate::{core_error, discrete_action, discrete_actions, value_error};
use env_highway::observation::Layout;

/// The scenario env ids.
#[pyfunction]
pub fn scenario_ids() -> Vec<&'static str> {
    any::IDS.to_vec()
}

/// The defaults of a scenario id as a highway-env config dict in JSON.
#[pyfunction]
pub fn scenario_default_config(env_id: &str) -> PyResult<String> {
    Ok(any::default_config(env_id)
        .map_err(value_error)?
        .to_string())
}

/// highway-env's `info`: `speed`, `crashed`, `action` (absent after a reset) and
/// `rewards`, the scenario's reward terms by name.
fn info_dict<'py>(py: Python<'py>, info: &ScenarioInfo) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item(intern!(py, "speed"), info.speed)?;
    d.set_item(intern!(py, "crashed"), info.crashed)?;
    if !info.agents_actions.is_empty() {
        let actions = PyTuple::new(py, &info.agents_actions)?;
        d.set_item(intern!(py, "action"), actions)?;
    } else if let Some(a) = info.action {
        d.set_item(intern!(py, "action"), a)?;
    }
    let r = PyDict::new(py);
    for (name, value) in &info.rewards {
        r.set_item(*name, *value)?;
    }
    d.set_item(intern!(py, "rewards"), r)?;
    if let Some(success) = info.is_success {
        d.set_item(intern!(py, "is_success"), success)?;
    }
    if !info.agents_rewards.is_empty() {
        let rewards = PyTuple::new(py, &info.agents_rewards)?;
        d.set_item(intern!(py, "agents_rewards"), rewards)?;
        let done = PyTuple::new(py, &info.agents_terminated)?;
        d.set_item(intern!(py, "agents_terminated"), done)?;
    }
    Ok(d)
}

/// One scenario env. The Python `rl_driving.scenarios.ScenarioEnv` wraps it.
#[pyclass(module = "rl_driving._native")]
#[derive(Debug, Clone)]
pub struct ScenarioCore {
    env: AnyScenarioEnv,
    /// How an observation crosses: its parts' shapes and dtypes (kept, as the spaces of
    /// pictures are large to build).
    layout: Layout,
}

impl ScenarioCore {
    fn with_env(env: AnyScenarioEnv) -> Self {
        let layout = env.observation_layout();
        ScenarioCore { env, layout }
    }

    fn obs<'py>(&self, py: Python<'py>, values: &[f32]) -> PyResult<Bound<'py, PyAny>> {
        obs_value(py, values, &[], &self.layout)
    }

    /// A step as Gymnasium's `(obs, reward, terminated, truncated, info)`; an error when
    /// a replayed episode asked for a draw its recording does not have.
    fn step_tuple<'py>(
        &self,
        py: Python<'py>,
        step: rl_core::Step<Vec<f32>>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        if let Some(problem) = self.env.draw_problem() {
            return Err(PyValueError::new_err(format!(
                "the episode left its recording: {problem}"
            )));
        }
        let info = info_dict(py, self.env.info())?;
        (
            self.obs(py, &step.obs)?,
            step.reward,
            step.terminated,
            step.truncated,
            info,
        )
            .into_pyobject(py)
    }
}

#[pymethods]
impl ScenarioCore {
    /// The env of `env_id` with its defaults updated by a config dict in JSON.
    #[new]
    fn new(env_id: &str, config_json: &str) -> PyResult<Self> {
        let config = parse_json(config_json)?;
        let env = AnyScenarioEnv::new(env_id, &config, 0).map_err(value_error)?;
        Ok(ScenarioCore::with_env(env))
    }

    /// Update the configuration with a (partial) config dict in JSON; the scene changes at
    /// the next reset, the spaces at once.
    fn configure(&mut self, config_json: &str) -> PyResult<()> {
        let value = parse_json(config_json)?;
        self.env.configure(&value).map_err(value_error)?;
        self.layout = self.env.observation_layout();
        Ok(())
    }

    /// The whole configuration as a highway-env config dict in JSON.
    fn config_json(&self) -> String {
        self.env.config_json().to_string()
    }

    /// A new scene: reseeded from `seed` first when given.
    #[pyo3(signature = (seed=None))]
    fn reset<'py>(&mut self, py: Python<'py>, seed: Option<i128>) -> PyResult<Bound<'py, PyAny>> {
        let seed = crate::seed(seed)?;
        let obs = py.detach(|| self.env.reset(seed));
        self.obs(py, &obs)
    }

    /// Start from a recorded scene (a `data/golden/scenario_*.json` file's JSON: `ego`,
    /// `vehicles`, `objects` and the config it was recorded with); for the intersection,
    /// a recorded episode (`data/golden/intersection_*.json`), whose draws it replays.
    fn reset_to_scene<'py>(
        &mut self,
        py: Python<'py>,
        doc_json: &str,
    ) -> PyResult<Bound<'py, PyAny>> {
        let doc = parse_json(doc_json)?;
        let env = AnyScenarioEnv::from_scene(self.env.id(), &doc).map_err(value_error)?;
        *self = ScenarioCore::with_env(env);
        let obs = self.env.observe();
        self.obs(py, &obs)
    }

    /// One policy step: `(obs, reward, terminated, truncated, info)`.
    fn step<'py>(&mut self, py: Python<'py>, action: i64) -> PyResult<Bound<'py, PyTuple>> {
        let action = discrete_action(action, self.env.action_count())?;
        let step = py.detach(|| self.env.step(action)).map_err(core_error)?;
        self.step_tuple(py, step)
    }

    /// One policy step with an action per controlled vehicle (a `MultiAgentAction`).
    fn step_agents<'py>(
        &mut self,
        py: Python<'py>,
        actions: Vec<i64>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let actions = discrete_actions(actions, self.env.action_count())?;
        let step = py
            .detach(|| self.env.step_agents(&actions))
            .map_err(core_error)?;
        self.step_tuple(py, step)
    }

    /// How many actions a step takes: one per controlled vehicle with a
    /// `MultiAgentAction`, else one.
    fn agent_count(&self) -> usize {
        self.env.agent_count()
    }

    /// The `info` of the last reset or step.
    fn info<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        info_dict(py, self.env.info())
    }

    /// The observation space as `(low, high, shape, dtype)`.
    fn observation_space<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        space_parts(py, self.env.observation_space(), &self.layout)
    }

    /// The number of actions.
    fn action_count(&self) -> usize {
        self.env.action_count()
    }

    /// Each action's label (`DiscreteMetaAction.actions`).
    fn action_labels(&self) -> Vec<&'static str> {
        self.env.action_labels()
    }

    /// The actions that change something in the current state.
    fn available_actions(&self) -> Vec<usize> {
        self.env.get_available_actions()
    }

    /// Each agent's actions that change something (one list without a
    /// `MultiAgentAction`).
    fn available_actions_per_agent(&self) -> Vec<Vec<usize>> {
        self.env.available_actions_per_agent()
    }

    /// The ego's discrete target speeds.
    fn target_speeds(&self) -> Vec<f64> {
        self.env.target_speeds().to_vec()
    }

    /// Simulated seconds since the reset.
    fn time(&self) -> f64 {
        self.env.time()
    }

    /// The current frame, `(screen_height, screen_width, 3)` `uint8`, drawn without a display.
    fn render<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let frame = py.detach(|| self.env.render());
        crate::highway::frame_array(py, frame)
    }

    /// The scene for the read-only views: vehicles, objects and lanes, as JSON.
    fn views_json(&self) -> String {
        env_highway::scenarios::views::views_json(self.env.world(), &self.env.controlled())
            .to_string()
    }

    /// An exact copy: the same scene, generator and time.
    fn __copy__(&self) -> Self {
        self.clone()
    }

    /// An exact copy (`copy.deepcopy`), as planners copy the env to look ahead.
    fn __deepcopy__(&self, _memo: &Bound<'_, PyAny>) -> Self {
        self.clone()
    }
}
