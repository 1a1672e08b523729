//! Golden replay: rebuild a recorded highway-env scene, replay its actions and compare
//! every observation, reward, flag and vehicle state with the reference.

use rl_core::Env;
use rl_core::golden::{Comparer, close};
use serde_json::{Map, Value, json};

use crate::config::HighwayConfig;
use crate::env::HighwayEnv;
use crate::error::{Error, Result};
use crate::road::RoadNetwork;
use crate::scene::{vehicle_state_json, vehicles_from_json};

/// Absolute tolerance on float64 state after accumulation, and on float32 observations.
pub const ABS_TOL: f64 = 1e-6;
/// Relative tolerance on floats.
pub const REL_TOL: f64 = 1e-9;

/// The result of replaying one golden document (the shared shape, with a JSON document).
pub type Replay = rl_core::golden::Replay<Value>;

/// Whether a document is a highway golden trace (a scene, its config and steps) of
/// highway-v0 or highway-fast-v0 (or of no `env_id`, recorded before ids were written).
pub fn recognises(doc: &Value) -> bool {
    let highway = |id: &str| matches!(id, "highway-v0" | "highway-fast-v0");
    doc.get("env_id")
        .and_then(Value::as_str)
        .is_none_or(highway)
        && doc.get("vehicles").is_some_and(Value::is_array)
        && doc.get("steps").is_some_and(Value::is_array)
        && doc.get("config").is_some_and(Value::is_object)
        && doc.get("initial_obs").is_some()
}

/// Compares a recorded number with `got` to [`ABS_TOL`] and [`REL_TOL`]; a recorded value
/// that is not a number is an error naming the field.
pub(crate) fn float(
    cmp: &mut Comparer,
    location: &str,
    field: impl Fn() -> String,
    expected: &Value,
    got: f64,
) -> Result<()> {
    let e = expected
        .as_f64()
        .ok_or_else(|| Error::Golden(format!("{location}: {} is not a number", field())))?;
    cmp.check(
        close(got, e, ABS_TOL, REL_TOL),
        || location.to_string(),
        field,
        format_args!("{e:?}"),
        format_args!("{got:?}"),
    );
    Ok(())
}

/// Compares a recorded value with `got` exactly (numbers by value, whatever their JSON form).
pub(crate) fn exact(
    cmp: &mut Comparer,
    location: &str,
    field: impl FnOnce() -> String,
    expected: &Value,
    got: Value,
) {
    let same = match (expected.as_f64(), got.as_f64()) {
        (Some(a), Some(b)) => a == b,
        _ => *expected == got,
    };
    cmp.check(same, || location.to_string(), field, expected, &got);
}

/// Compares a recorded observation (nested lists) with `got` of `shape`, value by value;
/// returns `got` in the recorded nesting.
fn obs(
    cmp: &mut Comparer,
    location: &str,
    key: &str,
    expected: &Value,
    got: &[f32],
    shape: &[usize],
) -> Result<Value> {
    let flat: Vec<&Value> = flatten(expected);
    if flat.len() != got.len() {
        return Err(Error::Golden(format!(
            "{location}: `{key}` has {} values, the configured observation has {}",
            flat.len(),
            got.len()
        )));
    }
    let cols = *shape.last().unwrap_or(&1);
    for (k, (e, &g)) in flat.iter().zip(got).enumerate() {
        float(
            cmp,
            location,
            || format!("{key}[{}][{}]", k / cols, k % cols),
            e,
            g as f64,
        )?;
    }
    Ok(reshape(got, shape))
}

/// A step's `action`: an integer, or a `MultiAgentAction`'s list of them.
fn actions(v: &Value) -> Option<Vec<usize>> {
    let one = |v: &Value| v.as_u64().map(|a| a as usize);
    match v {
        Value::Array(a) => a.iter().map(one).collect(),
        other => one(other).map(|a| vec![a]),
    }
}

/// Compares a step's `agents_rewards` and `agents_terminated` (recorded with several
/// controlled vehicles) with each controlled vehicle's, and emits ours.
fn agents(
    cmp: &mut Comparer,
    env: &HighwayEnv,
    step: &Value,
    loc: &str,
    out: &mut Value,
) -> Result<()> {
    let (Some(rewards), Some(ends)) = (step.get("agents_rewards"), step.get("agents_terminated"))
    else {
        return Ok(());
    };
    let (got_rewards, got_ends) = (env.agents_rewards(), env.agents_terminated());
    let (Some(rewards), Some(ends)) = (rewards.as_array(), ends.as_array()) else {
        return Err(Error::Golden(format!(
            "{loc}: `agents_rewards` and `agents_terminated` must be lists"
        )));
    };
    if rewards.len() != got_rewards.len() || ends.len() != got_ends.len() {
        return Err(Error::Golden(format!(
            "{loc}: {} agents' rewards and {} ends recorded for {} controlled vehicles",
            rewards.len(),
            ends.len(),
            got_rewards.len()
        )));
    }
    for (k, (e, &g)) in rewards.iter().zip(&got_rewards).enumerate() {
        float(cmp, loc, || format!("agents_rewards[{k}]"), e, g)?;
    }
    for (k, (e, &g)) in ends.iter().zip(&got_ends).enumerate() {
        exact(cmp, loc, || format!("agents_terminated[{k}]"), e, json!(g));
    }
    out["agents_rewards"] = json!(got_rewards);
    out["agents_terminated"] = json!(got_ends);
    Ok(())
}

pub(crate) fn flatten(v: &Value) -> Vec<&Value> {
    match v {
        Value::Array(a) => a.iter().flat_map(flatten).collect(),
        other => vec![other],
    }
}

fn reshape(flat: &[f32], shape: &[usize]) -> Value {
    if shape.len() <= 1 {
        return json!(flat.iter().map(|&x| x as f64).collect::<Vec<_>>());
    }
    let inner: usize = shape[1..].iter().product();
    Value::Array(
        flat.chunks(inner)
            .map(|c| reshape(c, &shape[1..]))
            .collect(),
    )
}

pub(crate) fn get<'a>(v: &'a Value, key: &str, location: &str) -> Result<&'a Value> {
    v.get(key)
        .ok_or_else(|| Error::Golden(format!("{location}: missing `{key}`")))
}

/// The configuration a golden file was recorded with: the defaults of its `env_id`
/// (highway-v0 when absent) updated with `config`, `observation_config` and `action_config`.
pub fn config_of(doc: &Value) -> Result<HighwayConfig> {
    let base = match doc.get("env_id").and_then(Value::as_str) {
        Some(id) => HighwayConfig::for_env_id(id)?,
        None => HighwayConfig::highway_v0(),
    };
    let mut map: Map<String, Value> = get(doc, "config", "document")?
        .as_object()
        .ok_or_else(|| Error::Golden("`config` must be an object".into()))?
        .clone();
    if let Some(o) = doc.get("observation_config") {
        map.insert("observation".into(), o.clone());
    }
    if let Some(a) = doc.get("action_config") {
        map.insert("action".into(), a.clone());
    }
    base.updated(&Value::Object(map))
}

/// Replay a golden document and compare everything it recorded.
pub fn replay(doc: &Value) -> Result<Replay> {
    if !recognises(doc) {
        return Err(Error::Golden(
            "not a highway trace: needs `vehicles`, `steps`, `config` and `initial_obs`".into(),
        ));
    }
    let config = config_of(doc)?;
    let network = RoadNetwork::highway(config.lanes_count);
    let vehicles = vehicles_from_json(get(doc, "vehicles", "document")?, &network)?;
    let mut env = HighwayEnv::from_scene(config, vehicles)?;
    let shape = env.observation_space().shape().to_vec();
    let mut cmp = Comparer::new();
    let mut emitted = doc.clone();
    let first = env.observe();
    emitted["initial_obs"] = obs(
        &mut cmp,
        "initial_obs",
        "initial_obs",
        get(doc, "initial_obs", "document")?,
        &first,
        &shape,
    )?;
    let steps = get(doc, "steps", "document")?
        .as_array()
        .ok_or_else(|| Error::Golden("`steps` must be a list".into()))?;
    let mut emitted_steps = Vec::with_capacity(steps.len());
    for (t, s) in steps.iter().enumerate() {
        let loc = format!("step {t}");
        let actions = actions(get(s, "action", &loc)?).ok_or_else(|| {
            Error::Golden(format!(
                "{loc}: `action` must be an integer or a list of them"
            ))
        })?;
        let step = env.step_agents(&actions).map_err(Error::Core)?;
        let mut out = s.clone();
        agents(&mut cmp, &env, s, &loc, &mut out)?;
        out["obs"] = obs(
            &mut cmp,
            &loc,
            "obs",
            get(s, "obs", &loc)?,
            &step.obs,
            &shape,
        )?;
        float(
            &mut cmp,
            &loc,
            || "reward".into(),
            get(s, "reward", &loc)?,
            step.reward,
        )?;
        exact(
            &mut cmp,
            &loc,
            || "terminated".into(),
            get(s, "terminated", &loc)?,
            json!(step.terminated),
        );
        exact(
            &mut cmp,
            &loc,
            || "truncated".into(),
            get(s, "truncated", &loc)?,
            json!(step.truncated),
        );
        out["reward"] = json!(step.reward);
        out["terminated"] = json!(step.terminated);
        out["truncated"] = json!(step.truncated);
        let info = *env.info();
        let r = info.rewards;
        let comps = [
            ("collision_reward", r.collision_reward),
            ("right_lane_reward", r.right_lane_reward),
            ("high_speed_reward", r.high_speed_reward),
            ("on_road_reward", r.on_road_reward),
        ];
        let expected_rewards = get(s, "rewards", &loc)?;
        for (name, value) in comps {
            float(
                &mut cmp,
                &loc,
                || format!("rewards.{name}"),
                get(expected_rewards, name, &loc)?,
                value,
            )?;
            out["rewards"][name] = json!(value);
        }
        float(
            &mut cmp,
            &loc,
            || "speed".into(),
            get(s, "speed", &loc)?,
            info.speed,
        )?;
        exact(
            &mut cmp,
            &loc,
            || "crashed".into(),
            get(s, "crashed", &loc)?,
            json!(info.crashed),
        );
        out["speed"] = json!(info.speed);
        out["crashed"] = json!(info.crashed);
        let expected_vehicles = get(s, "vehicles", &loc)?
            .as_array()
            .ok_or_else(|| Error::Golden(format!("{loc}: `vehicles` must be a list")))?;
        if expected_vehicles.len() != env.road().vehicles.len() {
            return Err(Error::Golden(format!(
                "{loc}: {} vehicle states for a scene of {}",
                expected_vehicles.len(),
                env.road().vehicles.len()
            )));
        }
        for (k, (e, v)) in expected_vehicles
            .iter()
            .zip(&env.road().vehicles)
            .enumerate()
        {
            let pos = get(e, "position", &loc)?;
            for c in 0..2 {
                let pe = pos.get(c).ok_or_else(|| {
                    Error::Golden(format!("{loc}: vehicles[{k}].position needs two values"))
                })?;
                float(
                    &mut cmp,
                    &loc,
                    || format!("vehicles[{k}].position[{c}]"),
                    pe,
                    v.position[c],
                )?;
            }
            float(
                &mut cmp,
                &loc,
                || format!("vehicles[{k}].heading"),
                get(e, "heading", &loc)?,
                v.heading,
            )?;
            float(
                &mut cmp,
                &loc,
                || format!("vehicles[{k}].speed"),
                get(e, "speed", &loc)?,
                v.speed,
            )?;
            exact(
                &mut cmp,
                &loc,
                || format!("vehicles[{k}].lane"),
                get(e, "lane", &loc)?,
                json!(v.lane_index.0),
            );
            exact(
                &mut cmp,
                &loc,
                || format!("vehicles[{k}].target_lane"),
                get(e, "target_lane", &loc)?,
                json!(v.target_lane_index.0),
            );
            exact(
                &mut cmp,
                &loc,
                || format!("vehicles[{k}].crashed"),
                get(e, "crashed", &loc)?,
                json!(v.crashed),
            );
        }
        out["vehicles"] =
            Value::Array(env.road().vehicles.iter().map(vehicle_state_json).collect());
        emitted_steps.push(out);
    }
    emitted["steps"] = Value::Array(emitted_steps);
    Ok(cmp.finish(emitted))
}
