//! Scene I/O: a list of vehicles as JSON, in the shape of the golden files' `vehicles`.

use serde_json::{Value, json};

use crate::error::{Error, Result};
use crate::geometry::Lanes;
use crate::road::{FROM_NODE, LaneIndex, RoadNetwork, TO_NODE};
use crate::traffic::Road;
use crate::vehicle::{Vehicle, VehicleKind};

fn field<'a>(v: &'a Value, i: usize, key: &str) -> Result<&'a Value> {
    v.get(key)
        .ok_or_else(|| Error::Scene(format!("vehicles[{i}] has no `{key}`")))
}

fn number(v: &Value, i: usize, key: &str) -> Result<f64> {
    field(v, i, key)?
        .as_f64()
        .ok_or_else(|| Error::Scene(format!("vehicles[{i}].{key} must be a number")))
}

fn flag(v: &Value, i: usize, key: &str) -> Result<bool> {
    field(v, i, key)?
        .as_bool()
        .ok_or_else(|| Error::Scene(format!("vehicles[{i}].{key} must be true or false")))
}

fn lane_index(v: &Value, i: usize, key: &str, lanes: usize) -> Result<LaneIndex> {
    let bad = || {
        Error::Scene(format!(
            "vehicles[{i}].{key} must be [\"{FROM_NODE}\", \"{TO_NODE}\", id] with id < {lanes}"
        ))
    };
    let arr = field(v, i, key)?.as_array().ok_or_else(bad)?;
    match arr.as_slice() {
        [a, b, id] if a.as_str() == Some(FROM_NODE) && b.as_str() == Some(TO_NODE) => {
            let id = id.as_u64().ok_or_else(bad)? as usize;
            if id < lanes {
                Ok(LaneIndex(id))
            } else {
                Err(bad())
            }
        }
        _ => Err(bad()),
    }
}

/// Vehicles from a JSON list in the golden files' shape: `kind` (`MDPVehicle` or
/// `IDMVehicle`), `position`, `heading`, `speed`, `lane_index`, `target_lane_index`,
/// `target_speed`, `crashed`, `check_collisions`; IDM vehicles add `timer`, `delta`
/// and `enable_lane_change`, the ego adds `speed_index` and `target_speeds`.
pub fn vehicles_from_json(list: &Value, network: &RoadNetwork) -> Result<Vec<Vehicle>> {
    let arr = list
        .as_array()
        .ok_or_else(|| Error::Scene("`vehicles` must be a list".into()))?;
    let lanes = network.lanes_count();
    arr.iter()
        .enumerate()
        .map(|(i, v)| {
            let kind = match field(v, i, "kind")?.as_str() {
                Some("MDPVehicle") => VehicleKind::Mdp,
                Some("IDMVehicle") => VehicleKind::Idm,
                _ => {
                    return Err(Error::Scene(format!(
                        "vehicles[{i}].kind must be \"MDPVehicle\" or \"IDMVehicle\""
                    )));
                }
            };
            let position = match field(v, i, "position")?.as_array().map(|a| a.as_slice()) {
                Some([x, y]) => [
                    x.as_f64()
                        .ok_or_else(|| Error::Scene(format!("vehicles[{i}].position[0]")))?,
                    y.as_f64()
                        .ok_or_else(|| Error::Scene(format!("vehicles[{i}].position[1]")))?,
                ],
                _ => {
                    return Err(Error::Scene(format!(
                        "vehicles[{i}].position must be [x, y]"
                    )));
                }
            };
            let heading = number(v, i, "heading")?;
            let speed = number(v, i, "speed")?;
            let mut vehicle = Vehicle::new(kind, network, position, heading, speed);
            vehicle.lane_index = lane_index(v, i, "lane_index", lanes)?;
            vehicle.target_lane_index = lane_index(v, i, "target_lane_index", lanes)?;
            vehicle.target_speed = number(v, i, "target_speed")?;
            vehicle.crashed = flag(v, i, "crashed")?;
            vehicle.check_collisions = flag(v, i, "check_collisions")?;
            match kind {
                VehicleKind::Idm => {
                    vehicle.timer = number(v, i, "timer")?;
                    vehicle.delta = number(v, i, "delta")?;
                    vehicle.enable_lane_change = flag(v, i, "enable_lane_change")?;
                }
                VehicleKind::Mdp => {
                    let ts = field(v, i, "target_speeds")?.as_array().ok_or_else(|| {
                        Error::Scene(format!("vehicles[{i}].target_speeds must be a list"))
                    })?;
                    vehicle.target_speeds = ts
                        .iter()
                        .map(|s| {
                            s.as_f64().ok_or_else(|| {
                                Error::Scene(format!(
                                    "vehicles[{i}].target_speeds must hold numbers"
                                ))
                            })
                        })
                        .collect::<Result<_>>()?;
                    if vehicle.target_speeds.len() < 2 {
                        return Err(Error::Scene(format!(
                            "vehicles[{i}].target_speeds needs at least two speeds"
                        )));
                    }
                    let idx = field(v, i, "speed_index")?.as_u64().ok_or_else(|| {
                        Error::Scene(format!("vehicles[{i}].speed_index must be an integer"))
                    })? as usize;
                    if idx >= vehicle.target_speeds.len() {
                        return Err(Error::Scene(format!(
                            "vehicles[{i}].speed_index is beyond target_speeds"
                        )));
                    }
                    vehicle.speed_index = idx;
                }
            }
            Ok(vehicle)
        })
        .collect()
}

fn lane_json(l: LaneIndex) -> Value {
    json!([FROM_NODE, TO_NODE, l.0])
}

/// One vehicle in the golden files' scene shape.
pub fn vehicle_to_json(v: &Vehicle) -> Value {
    let mut out = json!({
        "kind": v.kind.name(),
        "position": v.position,
        "heading": v.heading,
        "speed": v.speed,
        "lane_index": lane_json(v.lane_index),
        "target_lane_index": lane_json(v.target_lane_index),
        "target_speed": v.target_speed,
        "crashed": v.crashed,
        "check_collisions": v.check_collisions,
    });
    behaviour_fields(v, out.as_object_mut().expect("an object literal"));
    out
}

/// What a vehicle's kind adds to its JSON: an IDM vehicle's `timer`, `delta` and
/// `enable_lane_change`, the ego's `speed_index` and `target_speeds`.
pub fn behaviour_fields<N: Lanes>(v: &Vehicle<N>, map: &mut serde_json::Map<String, Value>) {
    match v.kind {
        VehicleKind::Idm => {
            map.insert("timer".into(), json!(v.timer));
            map.insert("delta".into(), json!(v.delta));
            map.insert("enable_lane_change".into(), json!(v.enable_lane_change));
        }
        VehicleKind::Mdp => {
            map.insert("speed_index".into(), json!(v.speed_index));
            map.insert("target_speeds".into(), json!(v.target_speeds));
        }
    }
}

/// The whole scene, in road order, as the golden files' `vehicles`.
pub fn road_to_json(road: &Road) -> Value {
    Value::Array(road.vehicles.iter().map(vehicle_to_json).collect())
}

/// One vehicle's state after a step, as the golden files' `steps[].vehicles[]`.
pub fn vehicle_state_json(v: &Vehicle) -> Value {
    json!({
        "position": v.position,
        "heading": v.heading,
        "speed": v.speed,
        "lane": v.lane_index.0,
        "target_lane": v.target_lane_index.0,
        "crashed": v.crashed,
    })
}
