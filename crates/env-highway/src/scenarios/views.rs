//! A scenario's scene as plain data for read-only views (the Python package's
//! `env.unwrapped.vehicle`, `road.vehicles`, `road.objects` and `road.network`): every
//! vehicle with its lane indices and route by node name, every object, and every lane with
//! its kind, geometry and sides, in the network's order.

use serde_json::{Value, json};

use crate::lanes::{Lane, LineType, Shape};
use crate::network::{LaneId, RoadNetwork, RouteStep};
use crate::objects::{OBJECT_LENGTH, OBJECT_WIDTH};
use crate::scene::behaviour_fields;
use crate::world::World;

fn lane_index(net: &RoadNetwork, id: LaneId) -> Value {
    json!([net.name(id.from), net.name(id.to), id.id])
}

fn route_step(net: &RoadNetwork, step: &RouteStep) -> Value {
    json!([net.name(step.from), net.name(step.to), step.id])
}

/// highway-env's `LineType` values.
fn line(t: LineType) -> u8 {
    match t {
        LineType::None => 0,
        LineType::Striped => 1,
        LineType::Continuous => 2,
        LineType::ContinuousLine => 3,
    }
}

fn lane_json(net: &RoadNetwork, id: LaneId, lane: &Lane) -> Value {
    let mut out = match &lane.shape {
        Shape::Straight(l) => json!({"kind": "straight", "start": l.start, "end": l.end}),
        Shape::Sine(l) => json!({
            "kind": "sine",
            "start": l.base.start,
            "end": l.base.end,
            "amplitude": l.amplitude,
            "pulsation": l.pulsation,
            "phase": l.phase,
        }),
        Shape::Circular(l) => json!({
            "kind": "circular",
            "center": l.center,
            "radius": l.radius,
            "start_phase": l.start_phase,
            "end_phase": l.end_phase,
            "clockwise": l.clockwise,
        }),
    };
    let s = &lane.sides;
    let map = out.as_object_mut().expect("an object literal");
    for (key, value) in [
        ("index", lane_index(net, id)),
        ("length", json!(lane.length())),
        ("width", json!(s.width)),
        (
            "line_types",
            json!([line(s.line_types[0]), line(s.line_types[1])]),
        ),
        ("speed_limit", json!(s.speed_limit)),
        ("forbidden", json!(s.forbidden)),
        ("priority", json!(s.priority)),
    ] {
        map.insert(key.into(), value);
    }
    out
}

/// The scene of `world` with the `controlled` vehicles, the first the ego: `{"ego",
/// "controlled", "vehicles", "objects", "lanes"}`.
pub fn views_json(world: &World, controlled: &[usize]) -> Value {
    let ego = controlled[0];
    let net = &world.network;
    let vehicles: Vec<Value> = world
        .vehicles
        .iter()
        .map(|v| {
            let route = v
                .route
                .as_ref()
                .map(|r| Value::Array(r.iter().map(|s| route_step(net, s)).collect()));
            let mut out = json!({
                "kind": v.kind.name(),
                "position": v.position,
                "heading": v.heading,
                "speed": v.speed,
                "lane_index": lane_index(net, v.lane_index),
                "target_lane_index": lane_index(net, v.target_lane_index),
                "target_speed": v.target_speed,
                "crashed": v.crashed,
                "on_road": v.on_road(net),
                "check_collisions": v.check_collisions,
                "route": route,
            });
            behaviour_fields(v, out.as_object_mut().expect("an object literal"));
            out
        })
        .collect();
    let objects: Vec<Value> = world
        .objects
        .iter()
        .map(|o| {
            json!({
                "kind": o.kind.name(),
                "position": o.position,
                "heading": o.heading,
                "speed": o.speed,
                "lane_index": lane_index(net, o.lane_index),
                "length": OBJECT_LENGTH,
                "width": OBJECT_WIDTH,
                "crashed": o.crashed,
                "hit": o.hit,
            })
        })
        .collect();
    let lanes: Vec<Value> = net
        .lanes_with_ids()
        .map(|(id, lane)| lane_json(net, id, lane))
        .collect();
    json!({
        "ego": ego,
        "controlled": controlled,
        "vehicles": vehicles,
        "objects": objects,
        "lanes": lanes,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenarios::any::AnyScenarioEnv;

    #[test]
    fn the_views_name_lanes_by_node_and_give_every_lane_kind_its_geometry() {
        let env = AnyScenarioEnv::new("roundabout-v0", &json!({}), 3).unwrap();
        let doc = views_json(env.world(), &[env.ego_index()]);
        let lanes = doc["lanes"].as_array().unwrap();
        assert_eq!(lanes.len(), env.world().network.lane_count());
        let kinds: Vec<&str> = lanes.iter().map(|l| l["kind"].as_str().unwrap()).collect();
        for kind in ["straight", "sine", "circular"] {
            assert!(kinds.contains(&kind), "{kinds:?}");
        }
        // The first lanes are the ring's, from "se" to "ex" (the reference's order).
        assert_eq!(lanes[0]["index"], json!(["se", "ex", 0]));
        let ego = &doc["vehicles"][doc["ego"].as_u64().unwrap() as usize];
        assert_eq!(ego["kind"], "MDPVehicle");
        assert!(ego["target_speeds"].is_array() && ego["speed_index"].is_u64());
        // The ego's route was planned to its destination: named roads.
        let route = ego["route"].as_array().unwrap();
        assert!(!route.is_empty() && route[0][0].is_string(), "{route:?}");
        let idm = doc["vehicles"]
            .as_array()
            .unwrap()
            .iter()
            .find(|v| v["kind"] == "IDMVehicle");
        assert!(idm.unwrap()["delta"].is_f64());

        let merge = AnyScenarioEnv::new("merge-v0", &json!({}), 0).unwrap();
        let doc = views_json(merge.world(), &[merge.ego_index()]);
        assert_eq!(doc["objects"][0]["kind"], "Obstacle");
        // At the end of the ramp's last lane, "b" to "c" (`lbc` in the reference).
        assert_eq!(doc["objects"][0]["lane_index"], json!(["b", "c", 2]));
    }
}
