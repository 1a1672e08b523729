//! Golden replay of an intersection episode (`tools/record_intersection.py`): the env
//! built from the recorded configuration with the reference's draws handed back in order,
//! the scene after the reset and after every step (every vehicle, spawned and removed
//! ones included, with its route, IDM exponent and yielding) and every observation,
//! reward, flag and `info` compared with the reference's.

use rl_core::golden::Comparer;
use serde_json::{Value, json};

use crate::draws::Tape;
use crate::error::{Error, Result};
use crate::golden::{Replay, exact, float, get};
use crate::network::{RoadNetwork, RouteStep};
use crate::vehicle::VehicleKind;
use crate::world::NetVehicle;

use super::env::ScenarioInfo;
use super::golden::{compare_obs, lane_json, recorded_config};
use super::intersection::Intersection;
use super::intersection_env::IntersectionEnv;

/// The intersection ids a recording may be of.
pub const IDS: &[&str] = &[
    "intersection-v0",
    "intersection-v2",
    "intersection-multi-agent-v0",
    "intersection-multi-agent-v1",
    "intersection-multi-agent-v2",
];

/// The intersection of an id.
pub fn scenario_of(id: &str) -> Option<Intersection> {
    Intersection::of_id(id)
}

/// Whether a document is an intersection recording: `kind` "intersection", a known
/// `env_id`, a `reset` and `steps`.
pub fn recognises(doc: &Value) -> bool {
    doc.get("kind").and_then(Value::as_str) == Some("intersection")
        && doc
            .get("env_id")
            .and_then(Value::as_str)
            .is_some_and(|id| IDS.contains(&id))
        && doc.get("reset").is_some_and(Value::is_object)
        && doc.get("steps").is_some_and(Value::is_array)
}

/// The env of a recording, reset on its recorded draws, with every step's draws after
/// them: stepping it with the recorded actions replays the episode.
pub fn recorded_env(doc: &Value) -> Result<IntersectionEnv> {
    if !recognises(doc) {
        return Err(Error::Golden(format!(
            "not an intersection recording: needs `kind` \"intersection\", an `env_id` among \
             {}, `reset` and `steps`",
            IDS.join(", ")
        )));
    }
    let scenario =
        scenario_of(doc["env_id"].as_str().unwrap_or_default()).expect("recognised above");
    let config = recorded_config(scenario.default_config(), doc)?;
    let mut tape = Tape::from_json(get(&doc["reset"], "draws", "reset")?, "reset")?;
    for (t, s) in doc["steps"].as_array().into_iter().flatten().enumerate() {
        let at = format!("step {t}");
        tape.extend(Tape::from_json(get(s, "draws", &at)?, &at)?.into_draws());
    }
    IntersectionEnv::replaying(scenario, config, tape)
}

fn route_json(network: &RoadNetwork, route: &Option<Vec<RouteStep>>) -> Value {
    match route {
        None => Value::Null,
        Some(steps) => Value::Array(
            steps
                .iter()
                .map(|s| json!([network.name(s.from), network.name(s.to), s.id]))
                .collect(),
        ),
    }
}

/// A vehicle as the recorder writes it (`with_yield(vehicle_json(v))`), for comparing.
fn vehicle_json(network: &RoadNetwork, v: &NetVehicle) -> Value {
    let mut out = json!({
        "kind": match v.kind {
            VehicleKind::Mdp => "MDPVehicle",
            VehicleKind::Idm => "IDMVehicle",
        },
        "position": v.position,
        "heading": v.heading,
        "speed": v.speed,
        "lane_index": lane_json(network, v.lane_index),
        "target_lane_index": lane_json(network, v.target_lane_index),
        "target_speed": v.target_speed,
        "route": route_json(network, &v.route),
        "crashed": v.crashed,
        "is_yielding": v.yielding.is_some(),
    });
    match v.kind {
        VehicleKind::Idm => {
            out["timer"] = json!(v.timer);
            out["delta"] = json!(v.delta);
        }
        VehicleKind::Mdp => out["speed_index"] = json!(v.speed_index),
    }
    out
}

/// Compares the recorded vehicles and controlled places with the env's.
fn compare_scene(cmp: &mut Comparer, at: &str, rec: &Value, env: &IntersectionEnv) -> Result<()> {
    let world = env.world();
    let recorded = get(rec, "vehicles", at)?
        .as_array()
        .ok_or_else(|| Error::Golden(format!("{at}: `vehicles` must be a list")))?;
    exact(
        cmp,
        at,
        || "vehicle count".into(),
        &json!(recorded.len()),
        json!(world.vehicles.len()),
    );
    exact(
        cmp,
        at,
        || "controlled".into(),
        get(rec, "controlled", at)?,
        json!(env.controlled()),
    );
    for (k, (e, v)) in recorded.iter().zip(&world.vehicles).enumerate() {
        let got = vehicle_json(&world.network, v);
        for (key, value) in got.as_object().expect("an object") {
            let expected = get(e, key, at)?;
            let field = || format!("vehicles[{k}].{key}");
            match (key.as_str(), value) {
                ("position", p) => {
                    for c in 0..2 {
                        let f = || format!("vehicles[{k}].position[{c}]");
                        float(cmp, at, f, &expected[c], p[c].as_f64().unwrap_or(f64::NAN))?;
                    }
                }
                (_, Value::Number(n)) if !matches!(key.as_str(), "speed_index") => {
                    float(cmp, at, field, expected, n.as_f64().unwrap_or(f64::NAN))?;
                }
                _ => exact(cmp, at, field, expected, value.clone()),
            }
        }
    }
    Ok(())
}

/// Compares a recorded `info` with the env's.
fn compare_info(cmp: &mut Comparer, at: &str, rec: &Value, info: &ScenarioInfo) -> Result<()> {
    float(
        cmp,
        at,
        || "info.speed".into(),
        get(rec, "speed", at)?,
        info.speed,
    )?;
    exact(
        cmp,
        at,
        || "info.crashed".into(),
        get(rec, "crashed", at)?,
        json!(info.crashed),
    );
    let rewards = get(rec, "rewards", at)?;
    let mut names: Vec<&str> = info.rewards.iter().map(|r| r.0).collect();
    names.sort_unstable();
    let recorded: Vec<&str> = rewards
        .as_object()
        .map(|m| m.keys().map(String::as_str).collect())
        .unwrap_or_default();
    if names != recorded {
        return Err(Error::Golden(format!(
            "{at}: reward terms {recorded:?}, the intersection's are {names:?}"
        )));
    }
    for (name, value) in &info.rewards {
        float(
            cmp,
            at,
            || format!("info.rewards.{name}"),
            get(rewards, name, at)?,
            *value,
        )?;
    }
    let agents = get(rec, "agents_rewards", at)?
        .as_array()
        .filter(|a| a.len() == info.agents_rewards.len())
        .ok_or_else(|| Error::Golden(format!("{at}: `agents_rewards` has one per agent")))?;
    for (k, (e, &got)) in agents.iter().zip(&info.agents_rewards).enumerate() {
        float(cmp, at, || format!("info.agents_rewards[{k}]"), e, got)?;
    }
    exact(
        cmp,
        at,
        || "info.agents_terminated".into(),
        get(rec, "agents_terminated", at)?,
        json!(info.agents_terminated),
    );
    Ok(())
}

fn check_draws(cmp: &mut Comparer, at: &str, env: &IntersectionEnv, left: usize) {
    let problem = env.draw_problem().map(str::to_string);
    cmp.check(
        problem.is_none(),
        || at.to_string(),
        || "draws".into(),
        "the recorded draws, in order",
        problem.unwrap_or_default(),
    );
    exact(
        cmp,
        at,
        || "draws left after it".into(),
        &json!(left),
        json!(env.draws_left()),
    );
}

/// Replays an intersection recording and compares everything it recorded.
pub fn replay(doc: &Value) -> Result<Replay> {
    let mut env = recorded_env(doc)?;
    let steps = doc["steps"].as_array().expect("recognised");
    let step_draws = |t: usize| steps[t]["draws"].as_array().map_or(0, Vec::len);
    let mut left: usize = (0..steps.len()).map(step_draws).sum();
    let mut cmp = Comparer::new();
    let reset = &doc["reset"];
    check_draws(&mut cmp, "reset", &env, left);
    compare_scene(&mut cmp, "reset", reset, &env)?;
    let first = env.observe();
    compare_obs(&mut cmp, "reset", get(reset, "obs", "reset")?, &first)?;
    compare_info(&mut cmp, "reset", get(reset, "info", "reset")?, env.info())?;
    let mut emitted = doc.clone();
    for (t, s) in steps.iter().enumerate() {
        let at = format!("step {t}");
        let integer = |v: &Value| {
            v.as_u64()
                .map(|a| a as usize)
                .ok_or_else(|| Error::Golden(format!("{at}: an action is an integer")))
        };
        // One action, or one per controlled vehicle (a MultiAgentAction).
        let actions: Vec<usize> = match get(s, "action", &at)? {
            Value::Array(list) => list.iter().map(integer).collect::<Result<_>>()?,
            one => vec![integer(one)?],
        };
        let step = env.step_agents(&actions).map_err(Error::Core)?;
        left -= step_draws(t);
        check_draws(&mut cmp, &at, &env, left);
        compare_obs(&mut cmp, &at, get(s, "obs", &at)?, &step.obs)?;
        let info = env.info().clone();
        // Under highway-env's MultiAgentWrapper the reward and `terminated` are each
        // vehicle's (`info`'s tuples).
        match get(s, "reward", &at)? {
            Value::Array(rewards) => {
                exact(
                    &mut cmp,
                    &at,
                    || "reward count".into(),
                    &json!(rewards.len()),
                    json!(info.agents_rewards.len()),
                );
                for (k, (e, &got)) in rewards.iter().zip(&info.agents_rewards).enumerate() {
                    float(&mut cmp, &at, || format!("reward[{k}]"), e, got)?;
                }
            }
            one => float(&mut cmp, &at, || "reward".into(), one, step.reward)?,
        }
        let terminated = match get(s, "terminated", &at)? {
            Value::Array(_) => json!(info.agents_terminated),
            _ => json!(step.terminated),
        };
        exact(
            &mut cmp,
            &at,
            || "terminated".into(),
            get(s, "terminated", &at)?,
            terminated,
        );
        exact(
            &mut cmp,
            &at,
            || "truncated".into(),
            get(s, "truncated", &at)?,
            json!(step.truncated),
        );
        compare_info(&mut cmp, &at, get(s, "info", &at)?, env.info())?;
        compare_scene(&mut cmp, &at, s, &env)?;
        let out = &mut emitted["steps"][t];
        out["obs"] = json!(step.obs.iter().map(|&x| f64::from(x)).collect::<Vec<_>>());
        out["reward"] = json!(step.reward);
        out["terminated"] = json!(step.terminated);
        out["truncated"] = json!(step.truncated);
    }
    Ok(cmp.finish(emitted))
}
