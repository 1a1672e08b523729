//! intersection-v0's road (`envs/intersection_env.py`, `_make_road`): a four-way crossing
//! of two two-way roads, each approach with its right turn, left turn and straight lane
//! across, and lane priorities that give the horizontal road the right of way; and the
//! IDM parameters of its traffic. The first floors of the intersection: no id builds an
//! env on them yet.

use rl_core::golden::Comparer;
use serde_json::{Value, json};

use crate::behavior::{acceleration, desired_gap};
use crate::error::Error;
use crate::geometry::IdmParams;
use crate::lanes::{DEFAULT_WIDTH, Lane, LaneSides, LineType};
use crate::network::RoadNetwork;
use crate::vehicle::VehicleKind;
use crate::world::{Entity, World};

use super::golden::vehicle_from_json;
use super::{C, N, S, deg2rad};

/// Radius of a right turn \[m\] (`lane_width + 5`).
pub const RIGHT_TURN_RADIUS: f64 = DEFAULT_WIDTH + 5.0;
/// Radius of a left turn \[m\] (`right_turn_radius + lane_width`).
pub const LEFT_TURN_RADIUS: f64 = RIGHT_TURN_RADIUS + DEFAULT_WIDTH;
/// Distance from the centre to where an approach ends \[m\].
pub const OUTER_DISTANCE: f64 = RIGHT_TURN_RADIUS + DEFAULT_WIDTH / 2.0;
/// Length of an approach and of an exit \[m\] (`50 + 50`).
pub const ACCESS_LENGTH: f64 = 50.0 + 50.0;
/// Speed limit of every lane \[m/s\].
pub const SPEED_LIMIT: f64 = 10.0;

/// A rotation by `angle` about the origin, applied as the reference's `rotation @ v`.
#[derive(Debug, Clone, Copy)]
struct Rotation {
    cos: f64,
    sin: f64,
}

impl Rotation {
    fn new(angle: f64) -> Self {
        Rotation {
            cos: angle.cos(),
            sin: angle.sin(),
        }
    }

    fn apply(self, v: [f64; 2]) -> [f64; 2] {
        [
            self.cos * v[0] + -self.sin * v[1],
            self.sin * v[0] + self.cos * v[1],
        ]
    }
}

fn sides(left: LineType, right: LineType, priority: i64) -> LaneSides {
    LaneSides {
        line_types: [left, right],
        priority,
        speed_limit: SPEED_LIMIT,
        ..LaneSides::default()
    }
}

/// The road of `_make_road`. Nodes are `o` (outer) or `ir` / `il` (inner right / left)
/// with the corner: 0 south, 1 west, 2 north, 3 east. Priorities: 3 on the horizontal
/// road's straight lanes and right turns, 2 on its left turns, 1 and 0 on the vertical
/// road's.
pub fn road() -> crate::Result<RoadNetwork> {
    let w = DEFAULT_WIDTH;
    let mut net = RoadNetwork::new();
    for corner in 0..4usize {
        let angle = deg2rad(90.0 * corner as f64);
        let priority = if corner % 2 == 1 { 3 } else { 1 };
        let rotation = Rotation::new(angle);
        let (before, after, across) = ((corner + 3) % 4, (corner + 1) % 4, (corner + 2) % 4);
        let (o, ir) = (format!("o{corner}"), format!("ir{corner}"));
        // Incoming.
        net.add_lane(
            &o,
            &ir,
            Lane::straight(
                rotation.apply([w / 2.0, ACCESS_LENGTH + OUTER_DISTANCE]),
                rotation.apply([w / 2.0, OUTER_DISTANCE]),
                sides(S, C, priority),
            ),
        )?;
        // Right turn.
        net.add_lane(
            &ir,
            &format!("il{before}"),
            Lane::circular(
                rotation.apply([OUTER_DISTANCE, OUTER_DISTANCE]),
                RIGHT_TURN_RADIUS,
                angle + deg2rad(180.0),
                angle + deg2rad(270.0),
                true,
                sides(N, C, priority),
            ),
        )?;
        // Left turn.
        net.add_lane(
            &ir,
            &format!("il{after}"),
            Lane::circular(
                rotation.apply([-LEFT_TURN_RADIUS + w / 2.0, LEFT_TURN_RADIUS - w / 2.0]),
                LEFT_TURN_RADIUS,
                angle + deg2rad(0.0),
                angle + deg2rad(-90.0),
                false,
                sides(N, N, priority - 1),
            ),
        )?;
        // Straight across.
        net.add_lane(
            &ir,
            &format!("il{across}"),
            Lane::straight(
                rotation.apply([w / 2.0, OUTER_DISTANCE]),
                rotation.apply([w / 2.0, -OUTER_DISTANCE]),
                sides(S, N, priority),
            ),
        )?;
        // Exit, towards the outer node of the corner before.
        let start = rotation.apply([ACCESS_LENGTH + OUTER_DISTANCE, w / 2.0]);
        let end = rotation.apply([OUTER_DISTANCE, w / 2.0]);
        net.add_lane(
            &format!("il{before}"),
            &format!("o{before}"),
            Lane::straight(end, start, sides(N, C, priority)),
        )?;
    }
    Ok(net)
}

/// The IDM parameters intersection-v0 gives its traffic (`_make_vehicles`: a low jam
/// distance, `DISTANCE_WANTED = 7`, `COMFORT_ACC_MAX = 6`, `COMFORT_ACC_MIN = -3`). The
/// reference writes them onto the `IDMVehicle` class, so that they also hold in every env
/// made later in the same process; here they are the intersection road's alone.
pub const IDM: IdmParams = IdmParams {
    comfort_acc_max: 6.0,
    comfort_acc_min: -3.0,
    distance_wanted: 7.0,
};

/// Whether a document is an IDM golden file (`tools/record_idm.py`).
pub fn recognises_idm(doc: &Value) -> bool {
    doc.get("kind").and_then(Value::as_str) == Some("idm")
        && doc.get("scenes").is_some_and(Value::is_array)
}

/// Replays an IDM golden file: the recorded parameters are [`IDM`]'s, and in every scene
/// on the intersection's road each vehicle has the reference's vehicle ahead on its lane
/// and, for traffic, its IDM acceleration and desired gap, bit for bit.
pub fn replay_idm(doc: &Value) -> crate::Result<rl_core::golden::Replay<Value>> {
    let bad = |m: String| Error::Golden(m);
    if !recognises_idm(doc) || doc.get("env_id").and_then(Value::as_str) != Some("intersection-v0")
    {
        return Err(bad(
            "not an intersection IDM file: needs `kind` \"idm\", `env_id` \"intersection-v0\" and `scenes`".into(),
        ));
    }
    let mut cmp = Comparer::new();
    let mut emitted = doc.clone();
    let params = &doc["params"];
    for (key, ours) in [
        ("comfort_acc_max", IDM.comfort_acc_max),
        ("comfort_acc_min", IDM.comfort_acc_min),
        ("distance_wanted", IDM.distance_wanted),
    ] {
        cmp.check(
            params[key].as_f64() == Some(ours),
            || "params".to_string(),
            || key.to_string(),
            &params[key],
            json!(ours),
        );
    }
    let mut network = road()?;
    network.set_idm_params(IDM);
    for (k, scene) in doc["scenes"].as_array().into_iter().flatten().enumerate() {
        let at = format!("scene {k}");
        let vehicles = scene["vehicles"]
            .as_array()
            .ok_or_else(|| bad(format!("{at}: `vehicles` is not a list")))?
            .iter()
            .enumerate()
            .map(|(i, v)| vehicle_from_json(&network, v, &format!("{at}, vehicle {i}")))
            .collect::<crate::Result<Vec<_>>>()?;
        let world = World::new(network.clone(), vehicles, Vec::new(), false);
        let rows = scene["idm"]
            .as_array()
            .filter(|r| r.len() == world.vehicles.len())
            .ok_or_else(|| bad(format!("{at}: `idm` has a row per vehicle")))?;
        for (i, (row, v)) in rows.iter().zip(&world.vehicles).enumerate() {
            let place = format!("{at}, vehicle {i}");
            let front = match world.neighbour_vehicles(i, v.lane_index).0 {
                Some(Entity::Vehicle(f)) => Some(f),
                _ => None,
            };
            let got_front = json!(front);
            cmp.check(
                row["front"] == got_front,
                || place.clone(),
                || "front".to_string(),
                &row["front"],
                &got_front,
            );
            let out = &mut emitted["scenes"][k]["idm"][i];
            out["front"] = got_front;
            if v.kind != VehicleKind::Idm {
                continue;
            }
            let ahead = front.map(|f| &world.vehicles[f]);
            let acc = acceleration(&world.network, v.delta, Some(v), ahead);
            let mut exact = |key: &str, got: f64| {
                cmp.check(
                    row[key].as_f64() == Some(got),
                    || place.clone(),
                    || key.to_string(),
                    &row[key],
                    json!(got),
                );
            };
            exact("acceleration", acc);
            out["acceleration"] = json!(acc);
            if let Some(f) = ahead {
                let gap = desired_gap(&world.network, v, f);
                exact("desired_gap", gap);
                out["desired_gap"] = json!(gap);
            }
        }
    }
    Ok(cmp.finish(emitted))
}
