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
