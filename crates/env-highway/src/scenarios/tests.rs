//! Each scenario's road against the network the reference built, recorded in
//! `data/golden/road_network.json`: the same nodes, roads and lanes in the same order, every
//! number bit for bit.

use serde_json::Value;

use super::*;

fn recorded() -> Vec<Value> {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../data/golden/road_network.json"
    );
    let doc: Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    doc["networks"].as_array().unwrap().clone()
}

fn number(config: &Value, key: &str, default: f64) -> f64 {
    config.get(key).and_then(Value::as_f64).unwrap_or(default)
}

/// Ours for a recorded env id and config, or `None` for the ids not built here yet.
fn ours(env: &str, config: &Value) -> Option<RoadNetwork> {
    let lanes = |default: usize| {
        config
            .get("lanes_count")
            .and_then(Value::as_u64)
            .map_or(default, |n| n as usize)
    };
    Some(match env {
        "merge-v0" => merge::road().unwrap().network,
        "merge-generic-v0" => {
            let d = merge::MergeLengths::default();
            merge::generic_road(merge::MergeLengths {
                lanes: lanes(d.lanes),
                before: number(config, "before_merge_length", d.before),
                converge: number(config, "converge_merge_length", d.converge),
                parallel: number(config, "parallel_merge_length", d.parallel),
                after: number(config, "after_merge_length", d.after),
            })
            .unwrap()
            .network
        }
        "roundabout-v0" => roundabout::road().unwrap(),
        "roundabout-generic-v0" => roundabout::generic_road(
            number(config, "roundabout_radius", 20.0),
            config
                .get("roundabout_lanes")
                .and_then(Value::as_u64)
                .unwrap_or(2) as usize,
        )
        .unwrap(),
        "exit-v0" => exit::road(
            lanes(exit::DEFAULT_LANES),
            exit::ROAD_LENGTH,
            exit::EXIT_POSITION,
            exit::EXIT_LENGTH,
        )
        .unwrap(),
        "two-way-v0" => two_way::road(two_way::LENGTH).unwrap(),
        "u-turn-v0" => u_turn::road(u_turn::LENGTH).unwrap(),
        _ => return None,
    })
}

#[test]
fn every_scenario_s_road_is_the_reference_s_lane_for_lane() {
    let mut built = Vec::new();
    for entry in recorded() {
        let env = entry["env"].as_str().unwrap();
        let Some(ours) = ours(env, &entry["config"]) else {
            continue;
        };
        let theirs = RoadNetwork::from_roads(&entry["roads"]).unwrap();
        let at = format!("{env} {}", entry["config"]);
        // The roads in the reference's order (its graph's), each lane by its names.
        let named = |net: &RoadNetwork| -> Vec<(String, String, usize, crate::lanes::Lane)> {
            net.lanes_with_ids()
                .map(|(i, lane)| {
                    let (from, to) = (net.name(i.from).to_string(), net.name(i.to).to_string());
                    (from, to, i.id, lane.clone())
                })
                .collect()
        };
        let (ours, theirs) = (named(&ours), named(&theirs));
        assert_eq!(ours.len(), theirs.len(), "{at}: lane count");
        for (a, b) in ours.iter().zip(&theirs) {
            assert_eq!(a, b, "{at}");
        }
        built.push(env.to_string());
    }
    built.dedup();
    assert_eq!(
        built,
        [
            "merge-v0",
            "roundabout-v0",
            "exit-v0",
            "two-way-v0",
            "u-turn-v0",
            "merge-generic-v0",
            "roundabout-generic-v0",
            "exit-v0"
        ]
    );
}

#[test]
fn merge_s_obstacle_ends_its_ramp() {
    let merge = merge::road().unwrap();
    let ramp = merge
        .network
        .node("b")
        .zip(merge.network.node("c"))
        .unwrap();
    let lanes = merge.network.lanes(ramp.0, ramp.1);
    let last = lanes.last().unwrap();
    assert_eq!(merge.obstacle, last.position(last.length(), 0.0));
    assert_eq!(merge.obstacle[0], 310.0);
}

#[test]
fn generic_roads_refuse_what_the_reference_asserts_against() {
    let short = merge::MergeLengths {
        after: 80.0,
        ..Default::default()
    };
    let err = merge::generic_road(short).unwrap_err().to_string();
    assert!(
        err.contains("after_merge_length") && err.contains("at least 90"),
        "{err}"
    );
    let err = roundabout::generic_road(20.0, 0).unwrap_err().to_string();
    assert!(err.contains("roundabout_lanes"), "{err}");
    let err = roundabout::generic_road(-1.0, 2).unwrap_err().to_string();
    assert!(err.contains("roundabout_radius"), "{err}");
}
