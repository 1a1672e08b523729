//! `HighwayCore`: one highway-v0 / highway-fast-v0 env, configured by a highway-env config dict in JSON.

use env_highway::observation::Layout;
use env_highway::{HighwayConfig, HighwayEnv, Info, RoadNetwork, golden, render, scene};
use numpy::{PyArray1, PyArrayMethods};
use pyo3::intern;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};
use rl_core::BoxSpace;
use rl_core::Env;
use serde_json::Value;

use crate::{core_error, discrete_action, discrete_actions, value_error};

/// The defaults of an env id (`highway-v0`, `highway-fast-v0`) as a highway-env config dict in JSON.
#[pyfunction]
pub fn highway_default_config(env_id: &str) -> PyResult<String> {
    let config = HighwayConfig::for_env_id(env_id).map_err(value_error)?;
    Ok(config.to_json().to_string())
}

/// Parse a JSON text handed over by the Python side.
pub(crate) fn parse_json(text: &str) -> PyResult<Value> {
    serde_json::from_str(text).map_err(|e| value_error(format!("not a JSON document: {e}")))
}

/// A whole configuration from a highway-env config dict: the highway-v0
/// defaults updated with every key of the dict.
pub(crate) fn config_from_json(text: &str) -> PyResult<HighwayConfig> {
    HighwayConfig::from_json(&parse_json(text)?).map_err(value_error)
}

/// Observations (`lead` of them, flat, one after the other) as numpy: one array of shape
/// `lead + shape` per part of `layout`, a (nested) tuple of them for a TupleObservation.
/// Pictures (`image` parts) cross as `uint8`, the rest as `float32`.
pub(crate) fn obs_value<'py>(
    py: Python<'py>,
    values: &[f32],
    lead: &[usize],
    layout: &Layout,
) -> PyResult<Bound<'py, PyAny>> {
    match layout {
        Layout::Part { shape, image } => obs_array(py, values, lead, shape, *image),
        Layout::Tuple(_) => {
            let rows: usize = lead.iter().product();
            let row = layout.len();
            let mut offset = 0;
            part_value(py, values, lead, rows, row, &mut offset, layout)
        }
    }
}

/// One part of a tuple observation: its values gathered from each of the `rows` rows.
fn part_value<'py>(
    py: Python<'py>,
    values: &[f32],
    lead: &[usize],
    rows: usize,
    row: usize,
    offset: &mut usize,
    layout: &Layout,
) -> PyResult<Bound<'py, PyAny>> {
    match layout {
        Layout::Part { shape, image } => {
            let n = layout.len();
            let mut gathered = Vec::with_capacity(rows * n);
            for r in 0..rows {
                let start = r * row + *offset;
                gathered.extend_from_slice(&values[start..start + n]);
            }
            *offset += n;
            obs_array(py, &gathered, lead, shape, *image)
        }
        Layout::Tuple(parts) => {
            let items = parts
                .iter()
                .map(|part| part_value(py, values, lead, rows, row, offset, part))
                .collect::<PyResult<Vec<_>>>()?;
            Ok(PyTuple::new(py, items)?.into_any())
        }
    }
}

/// Observations of one part (`rows` of `shape` each, flat) as one numpy array of shape
/// `lead + shape`.
fn obs_array<'py>(
    py: Python<'py>,
    values: &[f32],
    lead: &[usize],
    shape: &[usize],
    image: bool,
) -> PyResult<Bound<'py, PyAny>> {
    let full: Vec<usize> = lead.iter().chain(shape).copied().collect();
    if image {
        // The values are whole numbers in [0, 255]: adding 2^23 puts such a number in the
        // low bits of the f32's mantissa, read without a per-value saturating conversion.
        let bytes: Vec<u8> = values
            .iter()
            .map(|&v| (v + 8_388_608.0).to_bits() as u8)
            .collect();
        Ok(PyArray1::from_vec(py, bytes).reshape(full)?.into_any())
    } else {
        Ok(PyArray1::from_slice(py, values).reshape(full)?.into_any())
    }
}

/// An observation space as Python builds it: `(low, high, shape, dtype)` for a
/// `gymnasium.spaces.Box`, or `("tuple", [parts])` for a `Tuple`; `low` and `high` are
/// the flat space's, from `offset` on.
fn layout_space<'py>(
    py: Python<'py>,
    space: &BoxSpace,
    layout: &Layout,
    offset: &mut usize,
) -> PyResult<Bound<'py, PyAny>> {
    match layout {
        Layout::Part { shape, image } => {
            let n = layout.len();
            let range = *offset..*offset + n;
            *offset += n;
            let low =
                PyArray1::from_slice(py, &space.low()[range.clone()]).reshape(shape.clone())?;
            let high = PyArray1::from_slice(py, &space.high()[range]).reshape(shape.clone())?;
            let dtype = if *image { "uint8" } else { "float32" };
            Ok((low, high, shape.clone(), dtype)
                .into_pyobject(py)?
                .into_any())
        }
        Layout::Tuple(parts) => {
            let items = parts
                .iter()
                .map(|part| layout_space(py, space, part, offset))
                .collect::<PyResult<Vec<_>>>()?;
            Ok(("tuple", items).into_pyobject(py)?.into_any())
        }
    }
}

/// highway-env's `info`: `speed`, `crashed`, `action` (absent after a reset) and
/// `rewards`, the dict of reward terms.
pub(crate) fn info_dict<'py>(py: Python<'py>, info: &Info) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item(intern!(py, "speed"), info.speed)?;
    d.set_item(intern!(py, "crashed"), info.crashed)?;
    if let Some(a) = info.action {
        d.set_item(intern!(py, "action"), a)?;
    }
    let r = PyDict::new(py);
    r.set_item(
        intern!(py, "collision_reward"),
        info.rewards.collision_reward,
    )?;
    r.set_item(
        intern!(py, "right_lane_reward"),
        info.rewards.right_lane_reward,
    )?;
    r.set_item(
        intern!(py, "high_speed_reward"),
        info.rewards.high_speed_reward,
    )?;
    r.set_item(intern!(py, "on_road_reward"), info.rewards.on_road_reward)?;
    d.set_item(intern!(py, "rewards"), r)?;
    Ok(d)
}

/// `info` of `env`: [`info_dict`]'s keys, with several controlled vehicles each one's
/// `agents_rewards` and `agents_terminated` (tuples in their order; this project's
/// addition to highway-v0), and with a `MultiAgentAction` the tuple of actions as `action`.
fn env_info<'py>(py: Python<'py>, env: &HighwayEnv) -> PyResult<Bound<'py, PyDict>> {
    let d = info_dict(py, env.info())?;
    if !env.agents_actions().is_empty() {
        let actions = PyTuple::new(py, env.agents_actions())?;
        d.set_item(intern!(py, "action"), actions)?;
    }
    if env.controlled().len() > 1 {
        let rewards = PyTuple::new(py, env.agents_rewards())?;
        d.set_item(intern!(py, "agents_rewards"), rewards)?;
        let done = PyTuple::new(py, env.agents_terminated())?;
        d.set_item(intern!(py, "agents_terminated"), done)?;
    }
    Ok(d)
}

/// A picture as numpy's `(height, width, 3)` `uint8` array.
pub(crate) fn frame_array(py: Python<'_>, frame: render::Frame) -> PyResult<Bound<'_, PyAny>> {
    let shape = [frame.height as usize, frame.width as usize, 3];
    Ok(PyArray1::from_vec(py, frame.pixels)
        .reshape(shape)?
        .into_any())
}

/// An observation space and the layout its env keeps, as Python builds the space: see
/// [`layout_space`].
pub(crate) fn space_parts<'py>(
    py: Python<'py>,
    space: &BoxSpace,
    layout: &Layout,
) -> PyResult<Bound<'py, PyAny>> {
    layout_space(py, space, layout, &mut 0)
}

/// The env built from a scene document: a golden file (its `config`,
/// `observation_config` and `action_config` over the defaults of its `env_id`)
/// or `{"vehicles": [...]}` alone, which keeps `config`.
pub(crate) fn env_from_scene(doc: &Value, config: &HighwayConfig) -> PyResult<HighwayEnv> {
    let vehicles = doc
        .get("vehicles")
        .ok_or_else(|| value_error("scene: needs `vehicles`, the list of the scene's vehicles"))?;
    let config = if doc.get("config").is_some() {
        golden::config_of(doc).map_err(value_error)?
    } else {
        config.clone()
    };
    let network = RoadNetwork::highway(config.lanes_count);
    let vehicles = scene::vehicles_from_json(vehicles, &network).map_err(value_error)?;
    HighwayEnv::from_scene(config, vehicles).map_err(value_error)
}

/// One highway env. The Python `rl_driving.HighwayEnv` wraps it.
#[pyclass(module = "rl_driving._native")]
#[derive(Debug, Clone)]
pub struct HighwayCore {
    env: HighwayEnv,
    /// How an observation crosses: its parts' shapes and dtypes.
    layout: Layout,
}

impl HighwayCore {
    fn with_env(env: HighwayEnv) -> Self {
        let layout = env.observation_layout();
        HighwayCore { env, layout }
    }

    fn obs<'py>(&self, py: Python<'py>, values: &[f32]) -> PyResult<Bound<'py, PyAny>> {
        obs_value(py, values, &[], &self.layout)
    }

    /// Gymnasium's `(obs, reward, terminated, truncated, info)` of a step.
    fn step_tuple<'py>(
        &self,
        py: Python<'py>,
        step: rl_core::Step<Vec<f32>>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        (
            self.obs(py, &step.obs)?,
            step.reward,
            step.terminated,
            step.truncated,
            env_info(py, &self.env)?,
        )
            .into_pyobject(py)
    }
}

#[pymethods]
impl HighwayCore {
    /// A new env from a whole highway-env config dict in JSON.
    #[new]
    fn new(config_json: &str) -> PyResult<Self> {
        let env = HighwayEnv::new(config_from_json(config_json)?).map_err(value_error)?;
        Ok(Self::with_env(env))
    }

    /// Update the configuration with a (partial) config dict in JSON; the scene
    /// changes at the next reset, the spaces at once.
    fn configure(&mut self, config_json: &str) -> PyResult<()> {
        let value = parse_json(config_json)?;
        self.env.configure(&value).map_err(value_error)?;
        *self = Self::with_env(self.env.clone());
        Ok(())
    }

    /// The whole configuration as a highway-env config dict in JSON.
    fn config_json(&self) -> String {
        self.env.config().to_json().to_string()
    }

    /// A new scene: reseeded from `seed` first when given.
    #[pyo3(signature = (seed=None))]
    fn reset<'py>(&mut self, py: Python<'py>, seed: Option<i128>) -> PyResult<Bound<'py, PyAny>> {
        let seed = crate::seed(seed)?;
        let obs = py.detach(|| self.env.reset(seed));
        self.obs(py, &obs)
    }

    /// Start from a recorded scene (a golden file's JSON, or `{"vehicles": [...]}`).
    fn reset_to_scene<'py>(
        &mut self,
        py: Python<'py>,
        doc_json: &str,
    ) -> PyResult<Bound<'py, PyAny>> {
        let doc = parse_json(doc_json)?;
        let env = env_from_scene(&doc, self.env.config())?;
        *self = Self::with_env(env);
        let obs = self.env.observe();
        self.obs(py, &obs)
    }

    /// One policy step: `(obs, reward, terminated, truncated, info)`.
    fn step<'py>(&mut self, py: Python<'py>, action: i64) -> PyResult<Bound<'py, PyTuple>> {
        let action = discrete_action(action, self.env.action_space().n)?;
        let step = py.detach(|| self.env.step(action)).map_err(core_error)?;
        self.step_tuple(py, step)
    }

    /// One policy step with an action per controlled vehicle (a `MultiAgentAction`).
    fn step_agents<'py>(
        &mut self,
        py: Python<'py>,
        actions: Vec<i64>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let actions = discrete_actions(actions, self.env.action_space().n)?;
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

    /// Each acting vehicle's available actions: every controlled vehicle's with a
    /// `MultiAgentAction`, else the ego's alone.
    fn available_actions_per_agent(&self) -> Vec<Vec<usize>> {
        (0..self.env.agent_count())
            .filter_map(|k| self.env.available_actions_of(k))
            .collect()
    }

    /// The `info` of the last reset or step.
    fn info<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        env_info(py, &self.env)
    }

    /// The observation space as `(low, high, shape, dtype)`, or `("tuple", [parts])`.
    fn observation_space<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        space_parts(py, self.env.observation_space(), &self.layout)
    }

    /// The number of discrete actions.
    fn action_count(&self) -> usize {
        self.env.action_space().n
    }

    /// The actions that change something now (`get_available_actions`).
    fn available_actions(&self) -> Vec<usize> {
        self.env.get_available_actions()
    }

    /// The simulated time of the episode \[s\].
    fn time(&self) -> f64 {
        self.env.time()
    }

    /// The scene as the golden files' `vehicles` list, in JSON.
    fn scene_json(&self) -> String {
        scene::road_to_json(self.env.road()).to_string()
    }

    /// The label of each action index (`DiscreteMetaAction.actions`), in index order.
    fn action_labels(&self) -> Vec<&'static str> {
        (0..self.env.action_space().n)
            .filter_map(|i| self.env.meta_action(i).map(|a| a.label()))
            .collect()
    }

    /// The scene as Python's read-only views read it, in JSON: `ego` (its place among the
    /// vehicles), `vehicles` (the scene's shape, each with `on_road`) and `lanes` (each
    /// lane's index and geometry).
    fn views_json(&self) -> String {
        let road = self.env.road();
        let vehicles: Vec<Value> = road
            .vehicles
            .iter()
            .map(|v| {
                let mut out = scene::vehicle_to_json(v);
                out["on_road"] = Value::Bool(v.on_road(&road.network));
                out
            })
            .collect();
        let line = |t: env_highway::road::LineType| match t {
            env_highway::road::LineType::None => 0,
            env_highway::road::LineType::Striped => 1,
            env_highway::road::LineType::Continuous => 2,
            env_highway::road::LineType::ContinuousLine => 3,
        };
        let lanes: Vec<Value> = road
            .network
            .lanes()
            .iter()
            .enumerate()
            .map(|(id, l)| {
                serde_json::json!({
                    "index": [env_highway::road::FROM_NODE, env_highway::road::TO_NODE, id],
                    "start": l.start,
                    "end": l.position(l.length, 0.0),
                    "width": l.width,
                    "line_types": [line(l.line_types[0]), line(l.line_types[1])],
                    "speed_limit": l.speed_limit,
                    "forbidden": l.forbidden,
                    "priority": 0,
                })
            })
            .collect();
        serde_json::json!({
            "ego": self.env.ego_index(),
            "controlled": self.env.controlled(),
            "vehicles": vehicles,
            "lanes": lanes,
        })
        .to_string()
    }

    /// The current frame, `(screen_height, screen_width, 3)` `uint8`, drawn without a display.
    fn render<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let frame = py.detach(|| render::render(&self.env));
        frame_array(py, frame)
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
