//! Public behaviour of the highway environment: the env contract, seeding, scene I/O,
//! actions, look-ahead and the replay's divergence reports.

use env_highway::golden::replay;
use env_highway::scene::{road_to_json, vehicles_from_json};
use env_highway::{HighwayConfig, HighwayEnv, MetaAction, RoadNetwork};
use rl_core::{Env, Space, check_env};
use serde_json::{Value, json};

fn golden(name: &str) -> Value {
    let path = format!("{}/../../data/golden/{name}", env!("CARGO_MANIFEST_DIR"));
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

#[test]
fn both_presets_pass_the_env_checker() {
    let grid =
        HighwayConfig::from_json(&json!({"observation": {"type": "OccupancyGrid"}})).unwrap();
    let shuffled = HighwayConfig::highway_fast_v0()
        .updated(&json!({"observation": {"type": "Kinematics", "order": "shuffled", "normalize": false}}))
        .unwrap();
    for config in [
        HighwayConfig::highway_fast_v0(),
        HighwayConfig::highway_v0(),
        grid,
        shuffled,
    ] {
        let report = check_env(|| HighwayEnv::new(config.clone()).unwrap(), 7, 2, 15).unwrap();
        assert!(report.steps >= 4);
    }
}

#[test]
fn a_fixed_seed_gives_a_fixed_scene() {
    let mut env = HighwayEnv::new(HighwayConfig::highway_v0()).unwrap();
    let a = env.reset(Some(11));
    let scene_a = road_to_json(env.road());
    env.reset(Some(12));
    let b = env.reset(Some(11));
    assert_eq!(a, b);
    assert_eq!(scene_a, road_to_json(env.road()));
    assert_eq!(env.road().vehicles.len(), 51);
    let ego = env.ego();
    assert_eq!(
        (ego.speed, ego.target_speed, ego.speed_index),
        (25.0, 25.0, 1)
    );
    // Traffic is placed ahead of the ego, each vehicle past the previous one.
    let xs: Vec<f64> = env.road().vehicles.iter().map(|v| v.position[0]).collect();
    assert!(xs.windows(2).all(|w| w[0] < w[1]), "{xs:?}");
    for v in &env.road().vehicles[1..] {
        assert!((21.0..24.0).contains(&v.speed));
        assert!((3.5..4.5).contains(&v.delta));
        assert!((0.0..1.0).contains(&v.timer));
        assert!(v.check_collisions);
    }
    let mut fast = HighwayEnv::new(HighwayConfig::highway_fast_v0()).unwrap();
    fast.reset(Some(1));
    assert!(fast.ego().check_collisions);
    assert!(
        fast.road().vehicles[1..]
            .iter()
            .all(|v| !v.check_collisions)
    );
}

#[test]
fn a_saved_scene_loads_back_and_replays_identically() {
    let config = HighwayConfig::highway_fast_v0();
    let mut env = HighwayEnv::new(config.clone()).unwrap();
    env.reset(Some(4));
    env.step(2).unwrap();
    let saved = road_to_json(env.road());
    let vehicles = vehicles_from_json(&saved, &RoadNetwork::highway(3)).unwrap();
    let mut copy = HighwayEnv::from_scene(config, vehicles).unwrap();
    assert_eq!(road_to_json(copy.road()), saved);
    for action in [1, 3, 0, 4, 1] {
        let a = env.step(action).unwrap();
        let b = copy.step(action).unwrap();
        assert_eq!(a.obs, b.obs);
        assert_eq!(a.reward, b.reward);
    }
}

#[test]
fn malformed_scenes_are_errors() {
    let net = RoadNetwork::highway(3);
    let mut scene = road_to_json(
        HighwayEnv::new(HighwayConfig::highway_fast_v0())
            .unwrap()
            .road(),
    );
    scene[0]["lane_index"] = json!(["0", "1", 7]);
    let err = vehicles_from_json(&scene, &net).unwrap_err().to_string();
    assert!(err.contains("vehicles[0].lane_index"), "{err}");
    scene[0]["lane_index"] = json!(["0", "1", 0]);
    scene[1].as_object_mut().unwrap().remove("delta");
    let err = vehicles_from_json(&scene, &net).unwrap_err().to_string();
    assert!(
        err.contains("vehicles[1]") && err.contains("delta"),
        "{err}"
    );
}

#[test]
fn a_scene_needs_one_well_formed_ego() {
    let config = HighwayConfig::highway_fast_v0();
    let env = HighwayEnv::new(config.clone()).unwrap();
    let mut vehicles = env.road().vehicles.clone();
    vehicles[0].target_speeds.clear();
    let err = HighwayEnv::from_scene(config.clone(), vehicles).unwrap_err();
    assert!(err.to_string().contains("target_speeds"), "{err}");
    let traffic_only = env.road().vehicles[1..].to_vec();
    assert!(HighwayEnv::from_scene(config, traffic_only).is_err());
}

#[test]
fn configure_takes_a_config_dict_and_applies_it_at_reset() {
    let mut env = HighwayEnv::new(HighwayConfig::highway_fast_v0()).unwrap();
    env.configure(&json!({"lanes_count": 2, "vehicles_count": 5, "observation": {"type": "Kinematics", "vehicles_count": 3}}))
        .unwrap();
    assert_eq!(env.observation_space().shape(), &[3, 5]);
    // As highway-env declares it: `Box(-inf, inf, (3, 5), float32)`, though the values are clipped.
    let space = env.observation_space();
    assert!(space.low().iter().all(|&l| l == f32::NEG_INFINITY));
    assert!(space.high().iter().all(|&h| h == f32::INFINITY));
    let obs = env.reset(Some(1));
    assert_eq!(obs.len(), 15);
    assert_eq!(env.road().network.lanes_count(), 2);
    assert_eq!(env.road().vehicles.len(), 6);
    let err = env.configure(&json!({"policy_frequency": 4})).unwrap_err();
    assert!(err.to_string().contains("simulation_frequency"), "{err}");
    assert_eq!(env.config().policy_frequency, 1);
}

#[test]
fn step_with_frames_sees_every_simulation_frame_and_matches_step() {
    let mut a = HighwayEnv::new(HighwayConfig::highway_v0()).unwrap();
    a.reset(Some(8));
    let mut b = a.clone();
    let mut xs = Vec::new();
    let sa = a
        .step_with_frames(3, |e| xs.push(e.ego().position[0]))
        .unwrap();
    let sb = b.step(3).unwrap();
    assert_eq!(xs.len(), 15);
    assert!(xs.windows(2).all(|w| w[0] < w[1]));
    assert_eq!(xs[14], b.ego().position[0]);
    assert_eq!((sa.obs, sa.reward), (sb.obs, sb.reward));
}

#[test]
fn out_of_range_actions_are_invalid() {
    let mut env = HighwayEnv::new(HighwayConfig::highway_fast_v0()).unwrap();
    env.reset(Some(0));
    let err = env.step(5).unwrap_err();
    assert!(matches!(err, rl_core::Error::InvalidAction { .. }), "{err}");
    assert!(env.action_space().contains(&4));
}

#[test]
fn available_actions_follow_the_lane_and_speed_index() {
    let mut config = HighwayConfig::highway_fast_v0();
    config.initial_lane_id = Some(0);
    let mut env = HighwayEnv::new(config).unwrap();
    env.reset(Some(2));
    // Leftmost lane, middle speed: no LANE_LEFT.
    assert_eq!(env.get_available_actions(), vec![1, 2, 3, 4]);
    assert_eq!(env.meta_action(3), Some(MetaAction::Faster));
    // LANE_LEFT on the leftmost lane keeps the lane.
    env.step(0).unwrap();
    assert_eq!(env.ego().target_lane_index.0, 0);
    // At the top speed index FASTER is no longer offered, and keeps the index.
    let mut env = HighwayEnv::new(HighwayConfig::highway_fast_v0()).unwrap();
    env.reset(Some(2));
    env.road_mut().vehicles[0].speed = 30.0;
    env.step(3).unwrap();
    assert_eq!(env.ego().speed_index, 2);
    assert!(!env.get_available_actions().contains(&3));
    assert!(env.get_available_actions().contains(&4));
}

#[test]
fn look_ahead_leaves_the_env_untouched() {
    let mut env = HighwayEnv::new(HighwayConfig::highway_v0()).unwrap();
    env.reset(Some(3));
    let before = road_to_json(env.road());
    let rollout = env.simulate_action(2, 3).unwrap();
    assert_eq!(road_to_json(env.road()), before);
    assert!(rollout.steps >= 1 && rollout.steps <= 3);
    assert!((rollout.env.time() - rollout.steps as f64).abs() < 1e-12);
    let mut direct = env.clone();
    let s = direct.step(2).unwrap();
    let one = env.simulate_action(2, 1).unwrap();
    assert_eq!(one.total_reward, s.reward);
}

#[test]
fn the_occupancy_grid_has_the_reference_shape() {
    let config =
        HighwayConfig::from_json(&json!({"observation": {"type": "OccupancyGrid"}})).unwrap();
    let mut env = HighwayEnv::new(config).unwrap();
    let obs = env.reset(Some(5));
    assert_eq!(env.observation_space().shape(), &[4, 11, 11]);
    assert_eq!(obs.len(), 4 * 11 * 11);
    // The ego sits in the centre cell of the presence layer.
    assert_eq!(obs[5 * 11 + 5], 1.0);
    assert!(env.observation_space().contains(&obs));
}

#[test]
fn an_altered_trace_diverges_where_it_was_altered() {
    let mut doc = golden("highway_highway_v0_seed1.json");
    let clean = replay(&doc).unwrap();
    assert!(clean.divergence.is_none());
    let x = doc["steps"][4]["vehicles"][7]["position"][0]
        .as_f64()
        .unwrap();
    doc["steps"][4]["vehicles"][7]["position"][0] = json!(x + 1e-3);
    let d = replay(&doc).unwrap().divergence.expect("a divergence");
    assert_eq!(d.location, "step 4");
    assert_eq!(d.field, "vehicles[7].position[0]");
    assert_eq!(d.expected, format!("{:?}", x + 1e-3));

    let mut doc = golden("highway_highway_fast_v0_seed3.json");
    doc["steps"][2]["obs"][1][2] = json!(0.5);
    let d = replay(&doc).unwrap().divergence.expect("a divergence");
    assert_eq!(
        (d.location.as_str(), d.field.as_str()),
        ("step 2", "obs[1][2]")
    );

    let mut doc = golden("highway_highway_fast_v0_seed3.json");
    doc["steps"][0]["action"] = json!(0);
    let d = replay(&doc).unwrap().divergence.expect("a divergence");
    assert_eq!(d.location, "step 0");
}

#[test]
fn the_emitted_document_reproduces_the_input_within_tolerance() {
    let doc = golden("highway_highway_v0_seed2.json");
    let r = replay(&doc).unwrap();
    assert!(r.divergence.is_none());
    let again = replay(&r.emitted).unwrap();
    assert!(again.divergence.is_none());
    assert_eq!(again.checked, r.checked);
}

#[test]
fn malformed_traces_are_errors_not_panics() {
    let mut doc = golden("highway_highway_fast_v0_seed3.json");
    doc["steps"][1].as_object_mut().unwrap().remove("reward");
    let err = replay(&doc).unwrap_err().to_string();
    assert!(err.contains("step 1") && err.contains("reward"), "{err}");
    let mut doc = golden("highway_highway_fast_v0_seed3.json");
    doc["config"]["lanes_count"] = json!(0);
    assert!(
        replay(&doc)
            .unwrap_err()
            .to_string()
            .contains("lanes_count")
    );
    assert!(replay(&json!({"vehicles": []})).is_err());
}

#[test]
fn seeded_scenes_are_stable_across_versions() {
    let mut env = HighwayEnv::new(HighwayConfig::highway_v0()).unwrap();
    env.reset(Some(0));
    let v = &env.road().vehicles;
    let pinned = [
        v[0].position[0],
        v[0].position[1],
        v[1].speed,
        v[1].delta,
        v[50].position[0],
    ];
    // A change here changes every seeded experiment: make it a visible decision.
    assert_eq!(
        pinned,
        [
            181.59653737848623,
            8.0,
            23.097429728024196,
            4.379110717958619,
            1229.775732974565
        ]
    );
}

#[test]
fn the_env_can_move_between_threads() {
    fn send_sync<T: Send + Sync + Clone>() {}
    send_sync::<HighwayEnv>();
    let mut env = HighwayEnv::new(HighwayConfig::highway_fast_v0()).unwrap();
    env.reset(Some(0));
    let handle = std::thread::spawn(move || env.step(1).unwrap().reward);
    assert!(handle.join().unwrap().is_finite());
}
