//! Golden replay of the intersection's right of way (`tools/record_regulation.py`): each
//! recorded regulation step's vehicles put on the intersection's road, the rules of
//! [`crate::regulation`] enforced, and every vehicle's target speed and yielding compared
//! with the reference's after it.

use rl_core::golden::Comparer;
use serde_json::{Value, json};

use crate::error::{Error, Result};
use crate::regulation::enforce_road_rules;
use crate::world::World;

/// Whether a document is a regulation golden file (`tools/record_regulation.py`).
pub fn recognises(doc: &Value) -> bool {
    doc.get("kind").and_then(Value::as_str) == Some("regulation")
        && doc.get("calls").is_some_and(Value::is_array)
}

/// Replays a regulation golden file: for each recorded regulation step, the vehicles
/// before it on the intersection's road, the rules enforced, each vehicle's target speed
/// and yielding compared with the reference's after it.
pub fn replay(doc: &Value) -> Result<rl_core::golden::Replay<Value>> {
    let bad = |m: String| Error::Golden(m);
    if !recognises(doc) {
        return Err(bad(
            "not a regulation file: needs `kind` \"regulation\" and `calls`".into(),
        ));
    }
    match doc.get("env_id").and_then(Value::as_str) {
        Some("intersection-v0") => {}
        other => {
            return Err(bad(format!(
                "regulation of {other:?}; known: intersection-v0"
            )));
        }
    }
    let network = super::intersection::road()?;
    let mut cmp = Comparer::new();
    let mut emitted = doc.clone();
    for (k, call) in doc["calls"].as_array().into_iter().flatten().enumerate() {
        let at = format!("call {k}");
        let before = call
            .get("before")
            .and_then(Value::as_array)
            .ok_or_else(|| bad(format!("{at}: `before` is not a list")))?;
        let mut vehicles = Vec::with_capacity(before.len());
        for (i, v) in before.iter().enumerate() {
            let location = format!("{at}, vehicle {i}");
            let mut vehicle = super::golden::vehicle_from_json(&network, v, &location)?;
            vehicle.yielding = match v.get("is_yielding").and_then(Value::as_bool) {
                Some(true) => Some(v.get("yield_timer").and_then(Value::as_u64).ok_or_else(
                    || {
                        bad(format!(
                            "{location}: a yielding vehicle has a `yield_timer`"
                        ))
                    },
                )? as u32),
                _ => None,
            };
            vehicles.push(vehicle);
        }
        let mut world = World::new(network.clone(), vehicles, Vec::new(), false);
        enforce_road_rules(&mut world);
        let after = call
            .get("after")
            .and_then(Value::as_array)
            .ok_or_else(|| bad(format!("{at}: `after` is not a list")))?;
        if after.len() != world.vehicles.len() {
            return Err(bad(format!("{at}: `after` has another number of vehicles")));
        }
        for (i, (expected, v)) in after.iter().zip(&world.vehicles).enumerate() {
            let place = format!("{at}, vehicle {i}");
            let got = json!({"target_speed": v.target_speed, "is_yielding": v.yielding.is_some()});
            for key in ["target_speed", "is_yielding"] {
                cmp.check(
                    expected[key] == got[key],
                    || place.clone(),
                    || key.to_string(),
                    &expected[key],
                    &got[key],
                );
            }
            emitted["calls"][k]["after"][i] = got;
        }
    }
    Ok(cmp.finish(emitted))
}
