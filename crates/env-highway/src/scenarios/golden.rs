//! Golden replay of a scenario: rebuild a recorded highway-env scene (its vehicles with
//! their lanes, routes and IDM state, its road objects) on the scenario's road, replay the
//! actions and compare every observation, reward term, flag and vehicle and object state
//! with the reference (`tools/record_scenario.py` writes the files).

use rl_core::Env;
use rl_core::golden::Comparer;
use serde_json::{Map, Value, json};

use crate::config::{ScenarioConfig, ScenarioKeys};
use crate::error::{Error, Result};
use crate::golden::{Replay, exact, flatten, float, get};
use crate::network::{LaneId, NodeId, RoadNetwork, RouteStep};
use crate::objects::{ObjectKind, RoadObject};
use crate::vehicle::{Vehicle, VehicleKind};
use crate::world::NetVehicle;

use super::env::{Scenario, ScenarioEnv};
use super::exit::Exit;
use super::merge::{Merge, MergeGeneric};
use super::roundabout::{Roundabout, RoundaboutGeneric};
use super::two_way::TwoWay;
use super::u_turn::UTurn;

/// Whether this replay knows `id`: every scenario's but the intersection's, whose
/// recordings replay in [`super::intersection_golden`].
fn known(id: &str) -> bool {
    super::any::IDS.contains(&id) && super::intersection_golden::scenario_of(id).is_none()
}

/// Whether a document is a scenario trace: a known `env_id`, its scene with `objects`, and
/// steps.
pub fn recognises(doc: &Value) -> bool {
    doc.get("env_id").and_then(Value::as_str).is_some_and(known)
        && doc.get("vehicles").is_some_and(Value::is_array)
        && doc.get("objects").is_some_and(Value::is_array)
        && doc.get("steps").is_some_and(Value::is_array)
}

/// Replays a scenario trace and compares everything it recorded.
pub fn replay(doc: &Value) -> Result<Replay> {
    if !recognises(doc) {
        return Err(Error::Golden(format!(
            "not a scenario trace: needs an `env_id` among {}, `vehicles`, `objects` and `steps`",
            super::any::IDS
                .iter()
                .filter(|id| known(id))
                .copied()
                .collect::<Vec<_>>()
                .join(", ")
        )));
    }
    match doc["env_id"].as_str() {
        Some("exit-v0") => replay_with(Exit::V0, doc),
        Some("exit-v1") => replay_with(Exit::V1, doc),
        Some("merge-v0") => replay_with(Merge::V0, doc),
        Some("merge-v1") => replay_with(Merge::V1, doc),
        Some("merge-generic-v0") => replay_with(MergeGeneric::V0, doc),
        Some("merge-generic-v1") => replay_with(MergeGeneric::V1, doc),
        Some("roundabout-v0") => replay_with(Roundabout::V0, doc),
        Some("roundabout-v1") => replay_with(Roundabout::V1, doc),
        Some("roundabout-generic-v0") => replay_with(RoundaboutGeneric::V0, doc),
        Some("roundabout-generic-v1") => replay_with(RoundaboutGeneric::V1, doc),
        Some("two-way-v0") => replay_with(TwoWay, doc),
        Some("u-turn-v0") => replay_with(UTurn::V0, doc),
        Some("u-turn-v1") => replay_with(UTurn::V1, doc),
        _ => unreachable!("recognised above"),
    }
}

fn node(network: &RoadNetwork, name: &Value, location: &str) -> Result<NodeId> {
    let name = name
        .as_str()
        .ok_or_else(|| Error::Golden(format!("{location}: a node name must be a string")))?;
    network
        .node(name)
        .ok_or_else(|| Error::Golden(format!("{location}: the road has no node `{name}`")))
}

fn parts<'a>(v: &'a Value, location: &str) -> Result<&'a [Value]> {
    v.as_array()
        .filter(|a| a.len() == 3)
        .map(Vec::as_slice)
        .ok_or_else(|| Error::Golden(format!("{location}: a lane is [from, to, id]")))
}

fn lane_of(network: &RoadNetwork, v: &Value, location: &str) -> Result<LaneId> {
    let p = parts(v, location)?;
    let id = p[2]
        .as_u64()
        .ok_or_else(|| Error::Golden(format!("{location}: a lane id must be an integer")))?
        as usize;
    let lane = LaneId {
        from: node(network, &p[0], location)?,
        to: node(network, &p[1], location)?,
        id,
    };
    network.lane(lane)?;
    Ok(lane)
}

fn step_of(network: &RoadNetwork, v: &Value, location: &str) -> Result<RouteStep> {
    let p = parts(v, location)?;
    Ok(RouteStep {
        from: node(network, &p[0], location)?,
        to: node(network, &p[1], location)?,
        id: match &p[2] {
            Value::Null => None,
            id => Some(id.as_u64().ok_or_else(|| {
                Error::Golden(format!(
                    "{location}: a route's lane id is an integer or null"
                ))
            })? as usize),
        },
    })
}

pub(crate) fn number(v: &Value, key: &str, location: &str) -> Result<f64> {
    get(v, key, location)?
        .as_f64()
        .ok_or_else(|| Error::Golden(format!("{location}: `{key}` must be a number")))
}

fn flag(v: &Value, key: &str, location: &str) -> Result<bool> {
    get(v, key, location)?
        .as_bool()
        .ok_or_else(|| Error::Golden(format!("{location}: `{key}` must be true or false")))
}

pub(crate) fn pair(v: &Value, key: &str, location: &str) -> Result<[f64; 2]> {
    let a = get(v, key, location)?;
    match (
        a.get(0).and_then(Value::as_f64),
        a.get(1).and_then(Value::as_f64),
    ) {
        (Some(x), Some(y)) => Ok([x, y]),
        _ => Err(Error::Golden(format!("{location}: `{key}` is two numbers"))),
    }
}

/// A recorded vehicle (`vehicle_json` of the recorder) on `network`.
pub(crate) fn vehicle_from_json(
    network: &RoadNetwork,
    v: &Value,
    location: &str,
) -> Result<NetVehicle> {
    let kind = match get(v, "kind", location)?.as_str() {
        Some("MDPVehicle") => VehicleKind::Mdp,
        Some("IDMVehicle") => VehicleKind::Idm,
        other => {
            return Err(Error::Golden(format!(
                "{location}: vehicle kind {other:?}; allowed: MDPVehicle, IDMVehicle"
            )));
        }
    };
    let position = pair(v, "position", location)?;
    let mut out = Vehicle::new(
        kind,
        network,
        position,
        number(v, "heading", location)?,
        number(v, "speed", location)?,
    );
    out.lane_index = lane_of(network, get(v, "lane_index", location)?, location)?;
    out.target_lane_index = lane_of(network, get(v, "target_lane_index", location)?, location)?;
    out.target_speed = number(v, "target_speed", location)?;
    out.crashed = flag(v, "crashed", location)?;
    out.check_collisions = flag(v, "check_collisions", location)?;
    out.route = match get(v, "route", location)? {
        Value::Null => None,
        Value::Array(steps) => Some(
            steps
                .iter()
                .map(|s| step_of(network, s, location))
                .collect::<Result<_>>()?,
        ),
        _ => {
            return Err(Error::Golden(format!(
                "{location}: `route` is a list or null"
            )));
        }
    };
    match kind {
        VehicleKind::Idm => {
            out.timer = number(v, "timer", location)?;
            out.delta = number(v, "delta", location)?;
            out.enable_lane_change = flag(v, "enable_lane_change", location)?;
        }
        VehicleKind::Mdp => {
            out.target_speeds = get(v, "target_speeds", location)?
                .as_array()
                .and_then(|a| a.iter().map(Value::as_f64).collect::<Option<Vec<f64>>>())
                .filter(|s| s.len() >= 2)
                .ok_or_else(|| {
                    Error::Golden(format!(
                        "{location}: `target_speeds` is two numbers or more"
                    ))
                })?;
            let index = get(v, "speed_index", location)?.as_u64();
            out.speed_index = index
                .map(|i| i as usize)
                .filter(|&i| i < out.target_speeds.len())
                .ok_or_else(|| {
                    Error::Golden(format!("{location}: `speed_index` indexes target_speeds"))
                })?;
        }
    }
    Ok(out)
}

/// A recorded road object on `network`.
fn object_from_json(network: &RoadNetwork, o: &Value, location: &str) -> Result<RoadObject> {
    let kind = match get(o, "kind", location)?.as_str() {
        Some("Obstacle") => ObjectKind::Obstacle,
        Some("Landmark") => ObjectKind::Landmark,
        other => {
            return Err(Error::Golden(format!(
                "{location}: object kind {other:?}; allowed: Obstacle, Landmark"
            )));
        }
    };
    Ok(RoadObject {
        kind,
        position: pair(o, "position", location)?,
        heading: number(o, "heading", location)?,
        speed: number(o, "speed", location)?,
        lane_index: lane_of(network, get(o, "lane_index", location)?, location)?,
        crashed: flag(o, "crashed", location)?,
        hit: flag(o, "hit", location)?,
    })
}

/// `[from, to, id]` of a lane, by node name.
pub(crate) fn lane_json(network: &RoadNetwork, lane: LaneId) -> Value {
    json!([network.name(lane.from), network.name(lane.to), lane.id])
}

/// Compares a recorded observation with `got`, value by value; a recorded `null` is NaN.
pub(crate) fn compare_obs(
    cmp: &mut Comparer,
    location: &str,
    expected: &Value,
    got: &[f32],
) -> Result<()> {
    let flat = flatten(expected);
    if flat.len() != got.len() {
        return Err(Error::Golden(format!(
            "{location}: the observation has {} values, the configured one {}",
            flat.len(),
            got.len()
        )));
    }
    for (k, (e, &g)) in flat.iter().zip(got).enumerate() {
        if e.is_null() {
            cmp.check(
                g.is_nan(),
                || location.to_string(),
                || format!("obs value {k}"),
                "NaN",
                g,
            );
        } else {
            float(cmp, location, || format!("obs value {k}"), e, f64::from(g))?;
        }
    }
    Ok(())
}

/// The configuration a scenario file was recorded with: `defaults` updated by the
/// document's `config`, `observation_config` and `action_config` (those it has).
pub(crate) fn recorded_config<K: ScenarioKeys>(
    defaults: ScenarioConfig<K>,
    doc: &Value,
) -> Result<ScenarioConfig<K>> {
    let mut map: Map<String, Value> = match doc.get("config") {
        None => Map::new(),
        Some(c) => c
            .as_object()
            .ok_or_else(|| Error::Golden("`config` must be an object".into()))?
            .clone(),
    };
    for (from, to) in [
        ("observation_config", "observation"),
        ("action_config", "action"),
    ] {
        if let Some(v) = doc.get(from) {
            map.insert(to.into(), v.clone());
        }
    }
    defaults.updated(&Value::Object(map))
}

/// The env of a recorded scene: the scenario's road with the scene's vehicles and objects,
/// configured by the document's `config`, `observation_config` and `action_config` over
/// the scenario's defaults (those it has).
pub fn scene_env<S: Scenario>(scenario: S, doc: &Value) -> Result<ScenarioEnv<S>> {
    let config = recorded_config(scenario.default_config(), doc)?;
    let mut world = scenario.empty_world(&config);
    let network = world.network.clone();
    let records = |key: &str| -> Result<&Vec<Value>> {
        get(doc, key, "document")?
            .as_array()
            .ok_or_else(|| Error::Golden(format!("`{key}` must be a list")))
    };
    world.vehicles = records("vehicles")?
        .iter()
        .enumerate()
        .map(|(k, v)| vehicle_from_json(&network, v, &format!("vehicles[{k}]")))
        .collect::<Result<_>>()?;
    world.objects = records("objects")?
        .iter()
        .enumerate()
        .map(|(k, o)| object_from_json(&network, o, &format!("objects[{k}]")))
        .collect::<Result<_>>()?;
    let ego = get(doc, "ego", "document")?
        .as_u64()
        .map(|e| e as usize)
        .filter(|&e| e < world.vehicles.len())
        .ok_or_else(|| Error::Golden("`ego` must index `vehicles`".into()))?;
    if world.vehicles[ego].kind != VehicleKind::Mdp {
        return Err(Error::Golden("`ego` must be the MDPVehicle".into()));
    }
    Ok(ScenarioEnv::from_world(scenario, config, world, ego, 0))
}

fn replay_with<S: Scenario>(scenario: S, doc: &Value) -> Result<Replay> {
    let mut env = scene_env(scenario, doc)?;
    let records = |key: &str| -> Result<&Vec<Value>> {
        get(doc, key, "document")?
            .as_array()
            .ok_or_else(|| Error::Golden(format!("`{key}` must be a list")))
    };
    let mut cmp = Comparer::new();
    let first = env.observe();
    compare_obs(
        &mut cmp,
        "initial_obs",
        get(doc, "initial_obs", "document")?,
        &first,
    )?;
    let mut emitted = doc.clone();
    let mut emitted_steps = Vec::new();
    for (t, s) in records("steps")?.iter().enumerate() {
        let loc = format!("step {t}");
        let action = get(s, "action", &loc)?
            .as_u64()
            .ok_or_else(|| Error::Golden(format!("{loc}: `action` must be an integer")))?
            as usize;
        let step = env.step(action).map_err(Error::Core)?;
        compare_obs(&mut cmp, &loc, get(s, "obs", &loc)?, &step.obs)?;
        float(
            &mut cmp,
            &loc,
            || "reward".into(),
            get(s, "reward", &loc)?,
            step.reward,
        )?;
        for (key, got) in [
            ("terminated", step.terminated),
            ("truncated", step.truncated),
        ] {
            exact(
                &mut cmp,
                &loc,
                || key.into(),
                get(s, key, &loc)?,
                json!(got),
            );
        }
        let info = env.info().clone();
        let expected_rewards = get(s, "rewards", &loc)?;
        // Compared as sets: a JSON object's keys are read back sorted.
        let mut names: Vec<&str> = info.rewards.iter().map(|r| r.0).collect();
        names.sort_unstable();
        let recorded: Vec<&str> = expected_rewards
            .as_object()
            .map(|m| m.keys().map(String::as_str).collect())
            .unwrap_or_default();
        if names != recorded {
            return Err(Error::Golden(format!(
                "{loc}: reward terms {recorded:?}, the scenario's are {names:?}"
            )));
        }
        for (name, value) in &info.rewards {
            float(
                &mut cmp,
                &loc,
                || format!("rewards.{name}"),
                get(expected_rewards, name, &loc)?,
                *value,
            )?;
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
        if let Some(recorded) = s.get("is_success") {
            exact(
                &mut cmp,
                &loc,
                || "is_success".into(),
                recorded,
                json!(info.is_success),
            );
        }
        let states = get(s, "vehicles", &loc)?
            .as_array()
            .filter(|a| a.len() == env.world().vehicles.len())
            .ok_or_else(|| {
                Error::Golden(format!("{loc}: `vehicles` must have a state per vehicle"))
            })?;
        let world = env.world();
        for (k, (e, v)) in states.iter().zip(&world.vehicles).enumerate() {
            let at = pair(e, "position", &loc)?;
            for (c, (e, got)) in at.iter().zip(v.position).enumerate() {
                let field = || format!("vehicles[{k}].position[{c}]");
                float(&mut cmp, &loc, field, &json!(e), got)?;
            }
            for (key, got) in [
                ("heading", v.heading),
                ("speed", v.speed),
                ("target_speed", v.target_speed),
            ] {
                float(
                    &mut cmp,
                    &loc,
                    || format!("vehicles[{k}].{key}"),
                    get(e, key, &loc)?,
                    got,
                )?;
            }
            if v.kind == VehicleKind::Idm {
                let timer = get(e, "timer", &loc)?;
                float(
                    &mut cmp,
                    &loc,
                    || format!("vehicles[{k}].timer"),
                    timer,
                    v.timer,
                )?;
            }
            for (key, lane) in [
                ("lane_index", v.lane_index),
                ("target_lane_index", v.target_lane_index),
            ] {
                let got = lane_json(&world.network, lane);
                exact(
                    &mut cmp,
                    &loc,
                    || format!("vehicles[{k}].{key}"),
                    get(e, key, &loc)?,
                    got,
                );
            }
            let crashed = json!(v.crashed);
            exact(
                &mut cmp,
                &loc,
                || format!("vehicles[{k}].crashed"),
                get(e, "crashed", &loc)?,
                crashed,
            );
        }
        let objects = get(s, "objects", &loc)?
            .as_array()
            .filter(|a| a.len() == world.objects.len())
            .ok_or_else(|| {
                Error::Golden(format!("{loc}: `objects` must have a state per object"))
            })?;
        for (k, (e, o)) in objects.iter().zip(&world.objects).enumerate() {
            for (key, got) in [("crashed", o.crashed), ("hit", o.hit)] {
                exact(
                    &mut cmp,
                    &loc,
                    || format!("objects[{k}].{key}"),
                    get(e, key, &loc)?,
                    json!(got),
                );
            }
        }
        let mut out = s.clone();
        out["obs"] = json!(step.obs.iter().map(|&x| f64::from(x)).collect::<Vec<_>>());
        out["reward"] = json!(step.reward);
        out["terminated"] = json!(step.terminated);
        out["truncated"] = json!(step.truncated);
        emitted_steps.push(out);
    }
    emitted["steps"] = Value::Array(emitted_steps);
    Ok(cmp.finish(emitted))
}
