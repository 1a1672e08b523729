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
        "intersection-v0" => intersection::road().unwrap(),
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
            "intersection-v0",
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

mod merge_env {
    use rl_core::{Env, Space};
    use serde_json::json;

    use crate::scenarios::env::{Scenario, ScenarioEnv};
    use crate::scenarios::merge::Merge;

    #[test]
    fn merge_v1_differs_from_v0_only_in_searching_connected_lanes() {
        let (v0, v1) = (Merge::V0.default_config(), Merge::V1.default_config());
        assert!(!v0.common.neighbour_vehicles_connected_lanes);
        assert!(v1.common.neighbour_vehicles_connected_lanes);
        let mut v1_as_v0 = v1.clone();
        v1_as_v0.common.neighbour_vehicles_connected_lanes = false;
        assert_eq!(v0, v1_as_v0);
        assert_eq!(v0.to_json()["merging_speed_reward"], json!(-0.5));
        assert_eq!(v0.to_json()["observation"]["type"], json!("Kinematics"));
        // The dict reads back as the same configuration.
        assert_eq!(v0.clone().updated(&v0.to_json()).unwrap(), v0);
    }

    #[test]
    fn bad_keys_values_and_actions_are_refused_with_what_is_allowed() {
        let err = |config: serde_json::Value| {
            ScenarioEnv::new(Merge::V0, &config, 0)
                .err()
                .map(|e| e.to_string())
                .unwrap_or_default()
        };
        let unknown = err(json!({"lanes_count": 3}));
        assert!(unknown.contains("lanes_count") && unknown.contains("merging_speed_reward"));
        assert!(err(json!({"policy_frequency": 4})).contains("simulation_frequency"));
        let grid = err(json!({"observation": {"type": "OccupancyGrid"}}));
        assert!(grid.contains("Kinematics"), "{grid}");
        assert!(err(json!({"reward_speed_range": [30, 20]})).contains("reward_speed_range"));
        let mut env = ScenarioEnv::new(Merge::V0, &json!({}), 0).unwrap();
        let e = env.step(5).unwrap_err().to_string();
        assert!(e.contains('5') && e.contains("Discrete(5)"), "{e}");
    }

    #[test]
    fn same_seed_same_episode_and_the_scene_is_merge_v0_s() {
        let run = |seed| {
            let mut env = ScenarioEnv::new(Merge::V0, &json!({}), seed).unwrap();
            let mut obs = vec![env.reset(Some(seed))];
            for t in 0..30 {
                let s = env.step([1, 3, 4][t % 3]).unwrap();
                assert!(env.observation_space().contains(&s.obs));
                obs.push(s.obs);
                if s.terminated || s.truncated {
                    break;
                }
            }
            (obs, env.world().vehicles.clone())
        };
        assert_eq!(run(3), run(3));
        assert_ne!(run(3).0, run(4).0);
        let env = ScenarioEnv::new(Merge::V0, &json!({}), 5).unwrap();
        let world = env.world();
        assert_eq!(world.vehicles.len(), 5);
        assert_eq!(world.objects.len(), 1);
        assert_eq!(world.objects[0].position, [310.0, 8.0]);
        let ego = env.ego();
        assert_eq!(
            (ego.position, ego.speed, ego.target_speed),
            ([30.0, 4.0], 30.0, 30.0)
        );
        let merging = &world.vehicles[4];
        assert_eq!(world.network.name(merging.lane_index.from), "j");
        assert_eq!((merging.speed, merging.target_speed), (20.0, 30.0));
        for v in &world.vehicles[1..4] {
            assert_eq!(world.network.name(v.lane_index.to), "b");
            assert!(
                v.delta == crate::vehicle::DELTA,
                "merge-v0 does not randomise its traffic"
            );
        }
    }
}

mod roundabout_env {
    use rl_core::Env;
    use serde_json::json;

    use crate::scenarios::env::{Scenario, ScenarioEnv};
    use crate::scenarios::roundabout::Roundabout;

    #[test]
    fn the_ego_and_traffic_are_routed_and_the_episode_is_cut_at_eleven_seconds() {
        let mut env = ScenarioEnv::new(Roundabout::V0, &json!({}), 1).unwrap();
        let world = env.world();
        assert_eq!(world.vehicles.len(), 5);
        let name = |n| world.network.name(n).to_string();
        let route = world.vehicles[0].route.as_ref().unwrap();
        assert_eq!(name(route.last().unwrap().to), "nxs");
        assert_eq!(env.ego().target_speeds, vec![0.0, 8.0, 16.0]);
        assert_eq!(env.ego().speed_index, 1);
        for v in &world.vehicles[1..] {
            let end = name(v.route.as_ref().unwrap().last().unwrap().to);
            assert!(["exr", "sxr", "nxr"].contains(&end.as_str()), "{end}");
            assert!((3.5..4.5).contains(&v.delta), "randomised: {}", v.delta);
        }
        let mut steps = 0;
        loop {
            let s = env.step(1).unwrap();
            steps += 1;
            if s.terminated || s.truncated {
                assert!(s.truncated || env.ego().crashed);
                break;
            }
        }
        assert!(steps <= 11);
    }

    #[test]
    fn the_incoming_vehicle_goes_where_the_config_says_and_only_there() {
        let config = Roundabout::V1.default_config();
        assert!(config.common.neighbour_vehicles_connected_lanes);
        for (d, exit) in ["exr", "sxr", "nxr"].iter().enumerate() {
            for seed in 0..4 {
                let env = ScenarioEnv::new(
                    Roundabout::V0,
                    &json!({"incoming_vehicle_destination": d}),
                    seed,
                )
                .unwrap();
                let w = env.world();
                let last = w.vehicles[1].route.as_ref().unwrap().last().unwrap().to;
                assert_eq!(w.network.name(last), *exit);
            }
        }
        let e = ScenarioEnv::new(
            Roundabout::V0,
            &json!({"incoming_vehicle_destination": 3}),
            0,
        )
        .err()
        .unwrap()
        .to_string();
        assert!(
            e.contains("incoming_vehicle_destination") && e.contains("north"),
            "{e}"
        );
    }
}

mod two_way_and_u_turn_envs {
    use rl_core::{Env, Space};
    use serde_json::json;

    use crate::config::ObservationConfig;
    use crate::scenarios::env::{Scenario, ScenarioEnv};
    use crate::scenarios::two_way::{MAX_EPISODE_STEPS, TwoWay};
    use crate::scenarios::u_turn::UTurn;

    #[test]
    fn two_way_observes_time_to_collision_and_is_cut_at_the_registry_s_fifteen_steps() {
        let mut env = ScenarioEnv::new(TwoWay, &json!({}), 0).unwrap();
        assert_eq!(env.observation_space().shape(), &[3, 3, 5]);
        let obs = env.reset(Some(0));
        assert!(env.observation_space().contains(&obs));
        let config = env.config().clone();
        assert!(matches!(
            config.observation,
            ObservationConfig::TimeToCollision(_)
        ));
        let world = env.world().clone();
        assert!(!TwoWay.truncated(&config, &world, 0.0, MAX_EPISODE_STEPS - 1));
        assert!(TwoWay.truncated(&config, &world, 0.0, MAX_EPISODE_STEPS));
        let oncoming: Vec<_> = world.vehicles[4..]
            .iter()
            .map(|v| world.network.name(v.lane_index.from).to_string())
            .collect();
        assert_eq!(oncoming, ["b", "b"]);
        assert!(world.vehicles[1..].iter().all(|v| !v.enable_lane_change));
        // Kinematics, as any env may be configured.
        let env = ScenarioEnv::new(TwoWay, &json!({"observation": {"type": "Kinematics"}}), 0);
        assert_eq!(env.unwrap().observation_space().shape(), &[5, 5]);
    }

    #[test]
    fn u_turn_routes_everyone_to_d_and_randomises_only_the_first_vehicle() {
        let mut env = ScenarioEnv::new(UTurn::V0, &json!({}), 2).unwrap();
        assert_eq!(env.observation_space().shape(), &[3, 3, 16]);
        let world = env.world();
        assert_eq!(world.vehicles.len(), 7);
        for v in &world.vehicles {
            let last = v.route.as_ref().unwrap().last().unwrap().to;
            assert_eq!(world.network.name(last), "d");
        }
        assert!(world.vehicles[1].delta != crate::vehicle::DELTA);
        assert!(
            world.vehicles[2..]
                .iter()
                .all(|v| v.delta == crate::vehicle::DELTA)
        );
        assert!(
            UTurn::V1
                .default_config()
                .common
                .neighbour_vehicles_connected_lanes
        );
        let mut steps = 0;
        while !env.step(1).unwrap().done() {
            steps += 1;
        }
        assert!(steps < 10, "cut at the 10 s duration");
    }
}

mod exit_env {
    use rl_core::{Env, Space};
    use serde_json::json;

    use crate::scenarios::env::ScenarioEnv;
    use crate::scenarios::exit::Exit;

    #[test]
    fn exit_places_its_traffic_on_every_lane_but_the_first_and_routes_it_to_the_end() {
        let mut counts = [0usize; 6];
        for seed in 0..20 {
            let env = ScenarioEnv::new(Exit::V0, &json!({}), seed).unwrap();
            let w = env.world();
            assert_eq!(w.vehicles.len(), 21);
            assert_eq!(env.ego().lane_index.id, 0);
            assert_eq!(env.ego().speed, 25.0);
            for v in &w.vehicles[1..] {
                counts[v.lane_index.id] += 1;
                assert!(!v.enable_lane_change);
                let last = v.route.as_ref().unwrap().last().unwrap().to;
                assert_eq!(w.network.name(last), "3");
                assert_eq!(v.speed, 26.0 - 3.4 * v.lane_index.id as f64);
            }
            // Each vehicle is placed past the ones before it.
            let xs: Vec<f64> = w.vehicles.iter().map(|v| v.position[0]).collect();
            assert!(xs.windows(2).all(|p| p[0] < p[1]), "{xs:?}");
        }
        assert_eq!(counts[0], 0, "lane 0 has weight 0");
        // Weights 1 to 5 over 400 vehicles: lane 5 gets about five times lane 1's share.
        assert!(counts[5] > 2 * counts[1], "{counts:?}");
    }

    #[test]
    fn the_exit_observation_measures_the_ego_along_the_exit_lane_and_step_says_success() {
        let mut env = ScenarioEnv::new(Exit::V0, &json!({"vehicles_count": 0}), 1).unwrap();
        assert_eq!(env.observation_space().shape(), &[15, 7]);
        let obs = env.reset(Some(1));
        assert!(env.observation_space().contains(&obs));
        // x of the ego row: its distance along the exit lane, which starts at 400 m, mapped
        // from +-200 m and not clipped.
        let x = env.ego().position[0];
        assert!(
            (f64::from(obs[1]) - ((x - 400.0) / 200.0)).abs() < 1e-5,
            "{}",
            obs[1]
        );
        assert_eq!(
            env.info().is_success,
            None,
            "reset's info has no is_success"
        );
        env.step(1).unwrap();
        assert_eq!(env.info().is_success, Some(false));
    }
}

#[test]
fn highway_v0_refuses_exit_v0_s_observation_naming_whose_it_is() {
    let e = crate::HighwayConfig::from_json(&serde_json::json!({
        "observation": {"type": "ExitObservation"}
    }))
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("observation.type") && e.contains("exit-v0"),
        "{e}"
    );
}

#[test]
fn scenario_configs_past_the_work_and_size_budgets_are_refused_with_their_sizes() {
    use crate::scenarios::any::AnyScenarioEnv;
    use serde_json::json;
    let err = |id: &str, config: serde_json::Value| {
        AnyScenarioEnv::new(id, &config, 0)
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default()
    };
    let frames = err("merge-v0", json!({"simulation_frequency": 100_000_000}));
    assert!(
        frames.contains("simulation_frequency") && frames.contains("pair visits"),
        "{frames}"
    );
    // exit's traffic counts: 1,000 vehicles at 500 frames a step is past it, at 5 is not.
    let exit = err(
        "exit-v0",
        json!({"vehicles_count": 1000, "simulation_frequency": 500}),
    );
    assert!(exit.contains("simulation_frequency"), "{exit}");
    assert!(AnyScenarioEnv::new("exit-v0", &json!({"vehicles_count": 30}), 0).is_ok());
    let rows = err(
        "roundabout-v0",
        json!({"observation": {"type": "Kinematics", "vehicles_count": 1_000_000_000_000u64}}),
    );
    assert!(
        rows.contains("observation.vehicles_count") && rows.contains("values"),
        "{rows}"
    );
    let cells = err(
        "two-way-v0",
        json!({"observation": {"type": "TimeToCollision", "horizon": 1e12}}),
    );
    assert!(cells.contains("observation.horizon"), "{cells}");
}
