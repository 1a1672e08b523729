//! Tests of the configuration: presets, the dict format, leniency and error keys.

use super::*;
use serde_json::json;

#[test]
fn presets_pin_the_reference_defaults() {
    let v0 = HighwayConfig::highway_v0();
    assert_eq!(
        (v0.lanes_count, v0.vehicles_count, v0.simulation_frequency),
        (4, 50, 15)
    );
    assert_eq!(
        (v0.duration, v0.ego_spacing, v0.policy_frequency),
        (40.0, 2.0, 1)
    );
    assert_eq!(v0.reward_speed_range, [20.0, 30.0]);
    assert_eq!(
        (
            v0.collision_reward,
            v0.right_lane_reward,
            v0.high_speed_reward
        ),
        (-1.0, 0.1, 0.4)
    );
    let fast = HighwayConfig::highway_fast_v0();
    assert_eq!(
        (
            fast.lanes_count,
            fast.vehicles_count,
            fast.simulation_frequency
        ),
        (3, 20, 5)
    );
    assert_eq!((fast.duration, fast.ego_spacing), (30.0, 1.5));
    assert!(!fast.traffic_check_collisions && v0.traffic_check_collisions);
    assert_eq!(v0.frames_per_action(), 15);
}

#[test]
fn reads_a_highway_env_config_dict() {
    let c = HighwayConfig::from_json(&json!({
        "lanes_count": 3, "duration": 1000, "vehicles_density": 1, "vehicles_count": 50,
        "collision_reward": -5, "reward_speed_range": [15, 20],
        "observation": {"type": "Kinematics", "vehicles_count": 7, "features": ["presence", "x", "y", "vx", "vy", "cos_h", "sin_h"],
                        "features_range": {"x": [-100, 100]}},
        "action": {"type": "DiscreteMetaAction", "target_speeds": [10, 20, 30]},
        "screen_width": 800, "offscreen_rendering": null, "show_trajectories": false,
        "other_vehicles_type": "highway_env.vehicle.behavior.IDMVehicle"
    }))
    .unwrap();
    assert_eq!(c.lanes_count, 3);
    assert_eq!(c.duration, 1000.0);
    assert_eq!(c.reward_speed_range, [15.0, 20.0]);
    let ObservationConfig::Kinematics(k) = &c.observation else {
        panic!()
    };
    assert_eq!(k.vehicles_count, 7);
    assert_eq!(k.features.len(), 7);
    assert_eq!(k.features_range, Some(vec![(Feature::X, [-100.0, 100.0])]));
    assert_eq!(c.action.target_speeds, vec![10.0, 20.0, 30.0]);
    let g = HighwayConfig::from_json(&json!({"observation": {"type": "OccupancyGrid"}})).unwrap();
    let ObservationConfig::OccupancyGrid(g) = &g.observation else {
        panic!()
    };
    assert_eq!(g.grid_shape(), [11, 11]);
}

/// Configurations unlike the presets in every part: observation, action and top-level keys.
fn altered_configs() -> Vec<HighwayConfig> {
    let grid = OccupancyGridConfig {
        features: vec![Feature::Presence, Feature::OnRoad],
        grid_size: [[-20.0, 30.0], [-10.0, 10.0]],
        grid_step: [2.5, 5.0],
        features_range: Some(vec![(Feature::Vx, [-5.0, 5.0]), (Feature::Vy, [-1.0, 2.0])]),
        align_to_vehicle_axes: true,
        clip: false,
        as_image: true,
    };
    let shuffled = KinematicsConfig {
        features: vec![
            Feature::Presence,
            Feature::X,
            Feature::CosH,
            Feature::LongOff,
        ],
        vehicles_count: 7,
        features_range: Some(vec![(Feature::X, [-10.0, 10.0])]),
        absolute: true,
        order: VehicleOrder::Shuffled,
        normalize: false,
        see_behind: true,
        ..KinematicsConfig::default()
    };
    let fast = HighwayConfig::highway_fast_v0();
    vec![
        HighwayConfig {
            observation: ObservationConfig::OccupancyGrid(grid),
            initial_lane_id: Some(1),
            offscreen_rendering: Some(true),
            ..fast.clone()
        },
        HighwayConfig {
            observation: ObservationConfig::Kinematics(shuffled),
            action: ActionConfig {
                lateral: false,
                target_speeds: vec![10.0, 15.5, 20.0],
                ..ActionConfig::default()
            },
            policy_frequency: 5,
            normalize_reward: false,
            ..fast
        },
        HighwayConfig {
            traffic_check_collisions: false,
            duration: 12.5,
            reward_speed_range: [15.0, 25.0],
            ..HighwayConfig::highway_v0()
        },
    ]
}

#[test]
fn every_preset_and_altered_configs_read_back_unchanged() {
    let presets =
        ["highway-v0", "highway-fast-v0"].map(|id| HighwayConfig::for_env_id(id).unwrap());
    for c in presets.into_iter().chain(altered_configs()) {
        assert_eq!(
            HighwayConfig::from_json(&c.to_json()).unwrap(),
            c,
            "{}",
            c.to_json()
        );
        // serde alone reads the same dict back (without validating it).
        assert_eq!(
            serde_json::from_value::<HighwayConfig>(c.to_json()).unwrap(),
            c
        );
    }
}

#[test]
fn the_json_form_keeps_its_key_names_and_value_shapes() {
    // Files written by earlier runs (env.json, config.json) are read back with these keys;
    // integers stay integers and the other numbers floats.
    let expected = json!({
        "action": {"type": "DiscreteMetaAction", "lateral": true, "longitudinal": true, "target_speeds": [20.0, 25.0, 30.0]},
        "observation": {"type": "Kinematics", "absolute": false, "clip": true, "features": ["presence", "x", "y", "vx", "vy"],
            "features_range": null, "include_obstacles": true, "normalize": true, "observe_intentions": false,
            "order": "sorted", "see_behind": false, "vehicles_count": 5},
        "centering_position": [0.3, 0.5], "collision_reward": -1.0, "controlled_vehicles": 1, "duration": 30.0,
        "ego_spacing": 1.5, "high_speed_reward": 0.4, "initial_lane_id": null, "lane_change_reward": 0.0,
        "lanes_count": 3, "manual_control": false, "neighbour_vehicles_connected_lanes": false,
        "normalize_reward": true, "offroad_terminal": false, "offscreen_rendering": null,
        "other_vehicles_type": "highway_env.vehicle.behavior.IDMVehicle", "policy_frequency": 1,
        "real_time_rendering": false, "render_agent": true, "reward_speed_range": [20.0, 30.0],
        "right_lane_reward": 0.1, "scaling": 5.5, "screen_height": 150, "screen_width": 600,
        "show_trajectories": false, "simulation_frequency": 5, "traffic_check_collisions": false,
        "vehicles_count": 20, "vehicles_density": 1.0
    });
    assert_eq!(HighwayConfig::highway_fast_v0().to_json(), expected);
    let grid = &altered_configs()[0].to_json();
    let expected_grid = json!({"type": "OccupancyGrid", "align_to_vehicle_axes": true, "as_image": true, "clip": false,
        "features": ["presence", "on_road"], "features_range": {"vx": [-5.0, 5.0], "vy": [-1.0, 2.0]},
        "grid_size": [[-20.0, 30.0], [-10.0, 10.0]], "grid_step": [2.5, 5.0]});
    assert_eq!(grid["observation"], expected_grid);
    assert_eq!(
        (&grid["initial_lane_id"], &grid["offscreen_rendering"]),
        (&json!(1), &json!(true))
    );
}

#[test]
fn the_reference_lenient_forms_are_accepted() {
    // Python configs mix ints and floats: a whole float is an integer.
    let c = HighwayConfig::from_json(&json!({
        "lanes_count": 3.0, "simulation_frequency": 10.0, "policy_frequency": 2, "initial_lane_id": 2.0,
        "screen_width": 640.0, "offscreen_rendering": false,
        "observation": {"type": "Kinematics", "vehicles_count": 7.0, "order": "shuffled",
                        "features": ["presence", "cos_h", "sin_h", "lat_off"], "features_range": {"lat_off": [-2, 2]}},
    }))
    .unwrap();
    assert_eq!(
        (c.lanes_count, c.simulation_frequency, c.screen_width),
        (3, 10, 640)
    );
    assert_eq!(
        (c.initial_lane_id, c.offscreen_rendering),
        (Some(2), Some(false))
    );
    let ObservationConfig::Kinematics(k) = &c.observation else {
        panic!()
    };
    assert_eq!(k.vehicles_count, 7);
    assert_eq!(k.order, VehicleOrder::Shuffled);
    assert_eq!(
        k.features,
        [
            Feature::Presence,
            Feature::CosH,
            Feature::SinH,
            Feature::LatOff
        ]
    );
    assert_eq!(k.features_range, Some(vec![(Feature::LatOff, [-2.0, 2.0])]));
    // `null` restores the reference's None for the optional keys and target speeds.
    let back = c
        .updated(
            &json!({"initial_lane_id": null, "offscreen_rendering": null,
                         "action": {"type": "DiscreteMetaAction", "target_speeds": null}}),
        )
        .unwrap();
    assert_eq!(
        (back.initial_lane_id, back.offscreen_rendering),
        (None, None)
    );
    assert_eq!(back.action, ActionConfig::default());
    let sorted = HighwayConfig::from_json(
        &json!({"observation": {"type": "Kinematics", "order": "sorted", "features_range": null}}),
    )
    .unwrap();
    assert_eq!(sorted, HighwayConfig::highway_v0());
    // The reference reads OccupancyGrid's `absolute` and only implements false.
    let grid = HighwayConfig::from_json(
        &json!({"observation": {"type": "OccupancyGrid", "absolute": false}}),
    )
    .unwrap();
    assert_eq!(
        grid.observation,
        ObservationConfig::OccupancyGrid(OccupancyGridConfig::default())
    );
}

#[test]
fn updated_keeps_unnamed_keys_and_replaces_nested_dicts_whole() {
    let base = altered_configs().remove(1);
    let c = base
        .clone()
        .updated(&json!({"duration": 10, "observation": {"type": "Kinematics", "clip": false}}))
        .unwrap();
    assert_eq!(c.duration, 10.0);
    // Top-level keys not named keep their values, the fast preset's included.
    assert_eq!(
        HighwayConfig {
            duration: base.duration,
            observation: base.observation.clone(),
            ..c.clone()
        },
        base
    );
    // The nested dict is a whole new observation: its missing keys take Kinematics' defaults.
    let expected = KinematicsConfig {
        clip: false,
        ..KinematicsConfig::default()
    };
    assert_eq!(c.observation, ObservationConfig::Kinematics(expected));
    let a = base
        .updated(&json!({"action": {"type": "DiscreteMetaAction"}}))
        .unwrap();
    assert_eq!(a.action, ActionConfig::default());
}

/// A config dict whose `section` dict is of type `kind` with `keys`.
fn nested(section: &str, kind: &str, keys: Value) -> Value {
    let mut dict = keys;
    dict["type"] = json!(kind);
    json!({ section: dict })
}

#[test]
fn bad_values_name_the_key() {
    let kin = |keys| nested("observation", "Kinematics", keys);
    let grid = |keys| nested("observation", "OccupancyGrid", keys);
    let act = |keys| nested("action", "DiscreteMetaAction", keys);
    #[rustfmt::skip]
    let cases = [
        (json!({"lanes_count": 0}), "lanes_count"),
        (json!({"duration": -1}), "duration"),
        (json!({"simulation_frequency": 15, "policy_frequency": 2}), "simulation_frequency"),
        (json!({"reward_speed_range": [30, 20]}), "reward_speed_range"),
        (json!({"reward_speed_range": [30]}), "reward_speed_range"),
        (json!({"lanes_counts": 3}), "lanes_counts"),
        (json!({"initial_lane_id": 4}), "initial_lane_id"),
        (json!({"vehicles_density": 0}), "vehicles_density"),
        (json!({"other_vehicles_type": "highway_env.vehicle.behavior.LinearVehicle"}), "other_vehicles_type"),
        (json!({"lanes_count": 2.5}), "lanes_count"),
        (json!({"lanes_count": "3"}), "lanes_count"),
        (json!({"screen_width": 5e9}), "screen_width"),
        (json!({"initial_lane_id": -1}), "initial_lane_id"),
        (json!({"normalize_reward": "yes"}), "normalize_reward"),
        (json!({"offscreen_rendering": 1}), "offscreen_rendering"),
        (json!({"traffic_check_collisions": "no"}), "traffic_check_collisions"),
        (json!([1, 2]), "<root>"),
        (json!({"observation": "Kinematics"}), "observation"),
        (json!({"observation": {"vehicles_count": 5}}), "observation.type"),
        (json!({"observation": {"type": 3}}), "observation.type"),
        (json!({"observation": {"type": "Lidar"}}), "observation.type"),
        (kin(json!({"vehicle_count": 5})), "observation.vehicle_count"),
        (kin(json!({"features": ["speed"]})), "observation.features"),
        (kin(json!({"features": "x"})), "observation.features"),
        (kin(json!({"features": ["x", 3]})), "observation.features"),
        // Found by the highway_config fuzz target: the reference returns 10 columns for 8.
        (kin(json!({"features": ["presence", "x", "x", "vx"]})), "observation.features"),
        (kin(json!({"features": ["x", "on_road"]})), "observation.features"),
        (kin(json!({"vehicles_count": 1.5})), "observation.vehicles_count"),
        (kin(json!({"order": "random"})), "observation.order"),
        (kin(json!({"features_range": [[-1, 1]]})), "observation.features_range"),
        (kin(json!({"features_range": {"speed": [0, 1]}})), "observation.features_range.speed"),
        (kin(json!({"features_range": {"x": [0, "1"]}})), "observation.features_range.x"),
        (kin(json!({"features_range": {"x": [1, 1]}})), "observation.features_range.x"),
        (grid(json!({"grid_step": [5]})), "observation.grid_step"),
        (grid(json!({"grid_step": "fine"})), "observation.grid_step"),
        (grid(json!({"grid_step": [0, 5]})), "observation.grid_step"),
        (grid(json!({"grid_size": [[-10, 10]]})), "observation.grid_size"),
        (grid(json!({"absolute": true})), "observation.absolute"),
        (grid(json!({"vehicles_count": 5})), "observation.vehicles_count"),
        (json!({"action": {}}), "action.type"),
        (json!({"action": {"type": "ContinuousAction"}}), "action.type"),
        (act(json!({"target_speeds": [30, 20]})), "action.target_speeds"),
        (act(json!({"target_speeds": [20, "fast"]})), "action.target_speeds"),
        (act(json!({"target_speeds": 20})), "action.target_speeds"),
        (act(json!({"lateral": 0})), "action.lateral"),
        (act(json!({"longitudinal": false, "lateral": false})), "action.longitudinal"),
        (act(json!({"target_speed": [20, 30]})), "action.target_speed"),
    ];
    for (value, key) in cases {
        match HighwayConfig::from_json(&value) {
            Err(Error::Config { key: k, message }) => {
                assert_eq!(k, key, "{value}: {message}");
                assert!(!message.is_empty());
            }
            other => panic!("{value} gave {other:?}"),
        }
    }
}

#[test]
fn errors_say_what_is_allowed() {
    let message = |value: Value| match HighwayConfig::from_json(&value) {
        Err(Error::Config { message, .. }) => message,
        other => panic!("{value} gave {other:?}"),
    };
    let unknown = message(json!({"lanes_counts": 3}));
    assert!(
        unknown.contains("`lanes_count`") && unknown.contains("`traffic_check_collisions`"),
        "{unknown}"
    );
    let nested = message(json!({"observation": {"type": "OccupancyGrid", "vehicles_count": 5}}));
    assert!(nested.contains("`grid_step`"), "{nested}");
    let feature = message(json!({"observation": {"type": "Kinematics", "features": ["speed"]}}));
    assert!(
        feature.contains("speed") && feature.contains("cos_h"),
        "{feature}"
    );
    let kind = message(json!({"observation": {"type": "Lidar"}}));
    assert!(
        kind.contains("Kinematics") && kind.contains("OccupancyGrid"),
        "{kind}"
    );
    let order = message(json!({"observation": {"type": "Kinematics", "order": "random"}}));
    assert!(
        order.contains("sorted") && order.contains("shuffled"),
        "{order}"
    );
}

#[test]
fn serde_alone_loses_the_key_path_inside_an_internally_tagged_dict() {
    // Why the nested dicts are read with read::split_tag: serde buffers an internally
    // tagged enum's dict, so the path of an error inside it stops at the dict.
    #[derive(Debug, serde::Deserialize)]
    #[serde(tag = "type")]
    #[allow(dead_code)]
    enum Tagged {
        OccupancyGrid(OccupancyGridConfig),
    }
    #[derive(Debug, serde::Deserialize)]
    #[allow(dead_code)]
    struct Outer {
        observation: Tagged,
    }
    let value = json!({"observation": {"type": "OccupancyGrid", "grid_step": [5]}});
    match read::parse::<Outer>("", &value) {
        Err(Error::Config { key, .. }) => assert_eq!(key, "observation"),
        other => panic!("{other:?}"),
    }
}

/// The key and message of the error `value` gives.
fn refusal(value: &Value) -> (String, String) {
    match HighwayConfig::from_json(value) {
        Err(Error::Config { key, message }) => (key, message),
        other => panic!("{value} gave {other:?}"),
    }
}

/// `value` is refused on `key` with a message holding each of `parts`.
fn refused(value: Value, key: &str, parts: &[&str]) {
    let (k, message) = refusal(&value);
    assert_eq!(k, key, "{value}: {message}");
    for part in parts {
        assert!(
            message.contains(part),
            "{value}: `{message}` lacks `{part}`"
        );
    }
}

/// `value` is accepted, and reads back unchanged through its dict.
fn accepted(value: Value) -> HighwayConfig {
    let c = HighwayConfig::from_json(&value).unwrap_or_else(|e| panic!("{value}: {e}"));
    assert_eq!(HighwayConfig::from_json(&c.to_json()).unwrap(), c);
    c
}

#[test]
fn a_grid_too_fine_for_memory_is_refused_with_its_size_and_the_limit() {
    // 55,000 x 55,000 cells of 4 layers: 45 GiB, which aborted on the allocation.
    let fine = nested(
        "observation",
        "OccupancyGrid",
        json!({"grid_step": [0.001, 0.001]}),
    );
    let cells = "the grid would have 55,000 x 55,000 cells x 4 layers = 12,100,000,000 values";
    let limit = "the limit is 4,194,304 values (16.0 MiB) per observation";
    refused(
        fine,
        "observation.grid_step",
        &[cells, "45.1 GiB of f32", limit],
    );
    let grid = |nx: u32| {
        nested(
            "observation",
            "OccupancyGrid",
            json!({"grid_size": [[0, nx], [0, 512]], "grid_step": [1, 1]}),
        )
    };
    refused(grid(2049), "observation.grid_step", &["2,049 x 512 cells"]);
    // At the limit, the grid works.
    let c = accepted(grid(2048));
    let mut env = crate::HighwayEnv::new(c).unwrap();
    assert_eq!(rl_core::Env::reset(&mut env, Some(0)).len(), 1 << 22);
}

#[test]
fn kinematics_rows_beyond_memory_are_refused_with_their_size_and_the_limit() {
    // This one hung, allocating rows for a million million vehicles.
    let rows = |n: u64| nested("observation", "Kinematics", json!({"vehicles_count": n}));
    refused(
        rows(1_000_000_000_000),
        "observation.vehicles_count",
        &[
            "1,000,000,000,000 rows x 5 features = 5,000,000,000,000 values",
            "18.2 TiB of f32",
            "the limit is 4,194,304 values",
        ],
    );
    let four = |n: u64| {
        nested(
            "observation",
            "Kinematics",
            json!({"vehicles_count": n, "features": ["presence", "x", "y", "vx"]}),
        )
    };
    refused(
        four((1 << 20) + 1),
        "observation.vehicles_count",
        &["1,048,577 rows"],
    );
    accepted(four(1 << 20));
}

#[test]
fn the_vehicle_count_is_bounded_and_a_large_legal_one_resets() {
    refused(
        json!({"vehicles_count": limits::MAX_VEHICLES + 1}),
        "vehicles_count",
        &[
            "100,001 vehicles would need 183.1 MiB",
            "the limit is 100,000 vehicles",
        ],
    );
    refused(
        json!({"vehicles_count": 1e12}),
        "vehicles_count",
        &["1,000,000,000,000 vehicles"],
    );
    // 100,000 vehicles hung in scene creation; now they reset (linearly: see env.rs's tests).
    let c = accepted(json!({"vehicles_count": limits::MAX_VEHICLES}));
    let mut env = crate::HighwayEnv::new(c).unwrap();
    rl_core::Env::reset(&mut env, Some(1));
    assert_eq!(env.road().vehicles.len(), limits::MAX_VEHICLES + 1);
}

#[test]
fn each_work_and_memory_budget_refuses_just_above_its_limit() {
    // Lanes.
    refused(
        json!({"lanes_count": 1001}),
        "lanes_count",
        &["1,001 lanes", "limit is 1,000"],
    );
    accepted(json!({"lanes_count": 1000}));
    // Episode length.
    refused(
        json!({"duration": 50_000.5, "policy_frequency": 2, "simulation_frequency": 30}),
        "duration",
        &["= 100,001 steps per episode", "the limit is 100,000 steps"],
    );
    accepted(json!({"duration": 50_000, "policy_frequency": 2, "simulation_frequency": 30}));
    // Frames per step x (vehicles + ego + lanes): 20 x 100,000 is the limit.
    refused(
        json!({"simulation_frequency": 21, "vehicles_count": 99_995}),
        "simulation_frequency",
        &[
            "21 frames per step",
            "= 2,100,000 vehicle-frames per step",
            "limit is 2,000,000",
        ],
    );
    accepted(json!({"simulation_frequency": 20, "vehicles_count": 99_995}));
    refused(
        json!({"simulation_frequency": 4_000_000_000_u32}),
        "simulation_frequency",
        &["4,000,000,000 frames per step"],
    );
    // Screen.
    refused(
        json!({"screen_width": 3841, "screen_height": 2160}),
        "screen_width",
        &[
            "3841 x 2160 pixels = 8,296,560 pixels",
            "limit is 8,294,400 pixels",
        ],
    );
    refused(
        json!({"screen_width": 100_000, "screen_height": 100_000}),
        "screen_width",
        &["55.9 GiB per rendered frame"],
    );
    accepted(json!({"screen_width": 3840, "screen_height": 2160}));
    // Target speeds.
    let speeds = |top: f64| {
        nested(
            "action",
            "DiscreteMetaAction",
            json!({"target_speeds": [20, top]}),
        )
    };
    refused(
        speeds(400.5),
        "action.target_speeds",
        &["400.5 m/s", "limit is 400 m/s"],
    );
    accepted(speeds(400.0));
    // Ranges: one per feature at most (a dict cannot name a feature twice).
    let mut c = HighwayConfig::highway_v0();
    let ObservationConfig::Kinematics(k) = &mut c.observation else {
        unreachable!("highway-v0 observes kinematics")
    };
    k.features_range = Some(vec![(Feature::X, [-1.0, 1.0]); 15]);
    let Err(Error::Config { key, .. }) = c.validate() else {
        panic!("15 ranges accepted")
    };
    assert_eq!(key, "observation.features_range");
}

#[test]
fn spawning_a_pile_up_is_refused_by_the_broad_phase_budgets() {
    // Every vehicle within a few centimetres: each frame would test every pair.
    refused(
        json!({"vehicles_count": 1000, "vehicles_density": 1e9}),
        "vehicles_density",
        &[
            "1.801e-8 m apart (vehicles_density 1e9, 4 lanes)",
            "up to 1,001 vehicles within",
            "7,515,008 rectangle tests per step",
            "limit is 5,000,000",
        ],
    );
    accepted(json!({"vehicles_count": 500, "vehicles_density": 1e9}));
    // Many lanes, dense: look-ups of vehicles side by side in x on other lanes.
    let wide = |density: f64| json!({"vehicles_count": 50_000, "lanes_count": 400, "vehicles_density": density});
    let bench = 34.5 * (-50.0_f64).exp() * 5.0;
    accepted(wide(bench));
    refused(
        wide(2.0 * bench),
        "vehicles_density",
        &["collision look-ups per step", "limit is 100,000,000"],
    );
    // Sensible dense traffic stays legal: highway-v0 at three times its density, 100,000 vehicles.
    accepted(json!({"vehicles_count": 100_000, "vehicles_density": 3}));
}

#[test]
fn grid_work_is_bounded_per_observation() {
    let layers = |n: usize| {
        nested(
            "observation",
            "OccupancyGrid",
            json!({"features": vec!["presence"; n]}),
        )
    };
    let mut many = layers(100);
    many["vehicles_count"] = json!(100_000);
    refused(
        many,
        "observation.features",
        &[
            "100 vehicle layers x 100,001 vehicles",
            "= 10,000,100 visits",
            "limit is 10,000,000",
        ],
    );
    let mut fewer = layers(99);
    fewer["vehicles_count"] = json!(100_000);
    accepted(fewer);
    let mut road = nested(
        "observation",
        "OccupancyGrid",
        json!({"features": ["on_road"], "grid_size": [[-0.5, 0.5], [-0.5, 0.5]], "grid_step": [0.01, 0.01]}),
    );
    road["lanes_count"] = json!(1000);
    refused(
        road,
        "observation.features",
        &["1 on_road layers x 1,000 lanes x 20,000 samples"],
    );
}

#[test]
fn a_time_to_collision_observation_takes_its_shape_from_the_horizon_and_the_target_speeds() {
    let ttc = |extra: serde_json::Value| {
        let mut config = serde_json::json!({"observation": {"type": "TimeToCollision"}});
        if let (Some(c), Some(e)) = (config.as_object_mut(), extra.as_object()) {
            c.extend(e.clone());
        }
        HighwayConfig::highway_v0().updated(&config)
    };
    let shape = |c: &HighwayConfig| crate::observation::space(c).shape().to_vec();
    assert_eq!(shape(&ttc(serde_json::json!({})).unwrap()), [3, 3, 10]);
    let three = ttc(
        serde_json::json!({"policy_frequency": 3, "observation": {"type": "TimeToCollision", "horizon": 5}}),
    );
    assert_eq!(shape(&three.unwrap()), [3, 3, 15]);
    // Two target speeds (the fewest the action takes): still the ego's speed row and one
    // each side, the lowest and highest repeated.
    let two = ttc(
        serde_json::json!({"action": {"type": "DiscreteMetaAction", "target_speeds": [20, 30]}}),
    );
    let two = two.unwrap();
    assert_eq!(shape(&two), [3, 3, 10]);
    let mut env = crate::HighwayEnv::new(two).unwrap();
    assert_eq!(rl_core::Env::reset(&mut env, Some(3)).len(), 3 * 3 * 10);
    for bad in [0.0, -1.0, 0.5] {
        let err =
            ttc(serde_json::json!({"observation": {"type": "TimeToCollision", "horizon": bad}}))
                .unwrap_err()
                .to_string();
        assert!(err.contains("observation.horizon"), "{err}");
    }
    let huge =
        ttc(serde_json::json!({"observation": {"type": "TimeToCollision", "horizon": 1e12}}));
    assert!(huge.unwrap_err().to_string().contains("time cells"));
}

#[test]
fn a_grayscale_observation_is_read_checked_and_shaped_stack_width_height() {
    let gray = |keys: Value| nested("observation", "GrayscaleObservation", keys);
    let base =
        json!({"observation_shape": [128, 64], "stack_size": 4, "weights": [0.2989, 0.587, 0.114]});
    let c = accepted(gray(base.clone()));
    let shape = crate::observation::space(&c).shape().to_vec();
    assert_eq!(shape, [4, 128, 64]);
    let ObservationConfig::GrayscaleObservation(g) = &c.observation else {
        panic!("{:?}", c.observation);
    };
    // `scaling or config["scaling"]`: absent or 0, the env's.
    assert_eq!(g.scaling_or(5.5), 5.5);
    let with = |key: &str, v: Value| {
        let mut keys = base.clone();
        keys[key] = v;
        gray(keys)
    };
    let zero = accepted(with("scaling", json!(0)));
    let ObservationConfig::GrayscaleObservation(g) = &zero.observation else {
        panic!()
    };
    assert_eq!(g.scaling_or(5.5), 5.5);
    accepted(with("centering_position", json!([0.5, 0.5])));
    // The reference has no defaults for these three keys.
    for key in ["observation_shape", "stack_size", "weights"] {
        let mut keys = base.clone();
        keys.as_object_mut().unwrap().remove(key);
        let (_, message) = refusal(&gray(keys));
        assert!(message.contains(key), "{key}: {message}");
    }
    refused(
        with("observation_shape", json!([0, 64])),
        "observation.observation_shape",
        &["positive"],
    );
    refused(
        with("stack_size", json!(0)),
        "observation.stack_size",
        &["at least 1"],
    );
    refused(
        with("scaling", json!(-1.0)),
        "observation.scaling",
        &["positive"],
    );
    refused(
        with("weights", json!([1.0, 0.0])),
        "observation.weights",
        &["length 3"],
    );
    refused(
        with("observation_shape", json!([4000, 4000])),
        "observation.observation_shape",
        &["3840 x 2160"],
    );
    refused(
        with("stack_size", json!(1000)),
        "observation.stack_size",
        &["values"],
    );
    let (key, message) = refusal(&with("frame_skip", json!(2)));
    assert!(
        format!("{key} {message}").contains("frame_skip"),
        "{key}: {message}"
    );
}
