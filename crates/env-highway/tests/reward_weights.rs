//! Each scenario's reward weights, named in its keys for speed, against the keys' JSON
//! (highway-env's `config.get(name, 0)`), with every number of the keys changed.

use env_highway::config::ScenarioKeys;
use env_highway::config::scenario::json_reward_weight;
use env_highway::scenarios::{exit, intersection, merge, roundabout, two_way, u_turn};
use serde_json::{Map, Value, json};

/// The keys with each of their numbers (and nulls, where a number may stand) made a
/// distinct non-zero value: a number the fast path left out would weigh 0, not that.
fn changed<K: ScenarioKeys>(keys: &K) -> K {
    let Value::Object(map) = serde_json::to_value(keys).unwrap() else {
        panic!("keys are an object")
    };
    let mut out: Map<String, Value> = map.clone();
    for (k, (name, value)) in map.iter().enumerate() {
        let new = match value {
            Value::Number(n) if n.is_u64() => json!(k + 2),
            Value::Number(_) => json!(k as f64 + 0.25),
            Value::Null => json!(k + 2),
            _ => continue,
        };
        let mut trial = out.clone();
        trial.insert(name.clone(), new);
        if serde_json::from_value::<K>(Value::Object(trial.clone())).is_ok() {
            out = trial;
        }
    }
    serde_json::from_value(Value::Object(out)).unwrap()
}

fn check<K: ScenarioKeys>(keys: K) {
    for keys in [changed(&keys), keys] {
        let Value::Object(map) = serde_json::to_value(&keys).unwrap() else {
            panic!("keys are an object")
        };
        let names = map.keys().map(String::as_str);
        for name in names.chain(["on_road_reward", "no_such_key"]) {
            assert_eq!(
                keys.reward_weight(name).to_bits(),
                json_reward_weight(&keys, name).to_bits(),
                "{} {name}",
                std::any::type_name::<K>()
            );
        }
    }
}

#[test]
fn every_scenario_s_reward_weights_are_its_keys_numbers() {
    check(exit::ExitKeys::default());
    check(merge::MergeKeys::default());
    check(merge::MergeGenericKeys::default());
    check(u_turn::UTurnKeys::default());
    check(roundabout::RoundaboutKeys::default());
    check(roundabout::RoundaboutGenericKeys::default());
    check(two_way::TwoWayKeys::default());
    check(intersection::IntersectionKeys::default());
    // A null optional number weighs 0.
    let keys = roundabout::RoundaboutKeys {
        incoming_vehicle_destination: None,
        ..Default::default()
    };
    assert_eq!(keys.reward_weight("incoming_vehicle_destination"), 0.0);
}
