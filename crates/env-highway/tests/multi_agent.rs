//! highway-v0 with several controlled vehicles: the placement, the multi-agent action and
//! observation, each vehicle's reward and end, the refusals, and the golden replays.

use env_highway::golden::replay;
use env_highway::scene::vehicles_from_json;
use env_highway::{HighwayConfig, HighwayEnv, RoadNetwork, VehicleKind};
use rl_core::{Env, Space};
use serde_json::{Value, json};

fn golden(name: &str) -> Value {
    let path = format!("{}/../../data/golden/{name}", env!("CARGO_MANIFEST_DIR"));
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// highway-v0 with `n` controlled vehicles, each acting and observing Kinematics.
fn multi_agent(n: usize) -> HighwayConfig {
    HighwayConfig::highway_v0()
        .updated(&json!({
            "controlled_vehicles": n,
            "observation": {"type": "MultiAgentObservation",
                            "observation_config": {"type": "Kinematics"}},
            "action": {"type": "MultiAgentAction",
                       "action_config": {"type": "DiscreteMetaAction"}},
        }))
        .unwrap()
}

#[test]
fn each_controlled_vehicle_acts_observes_and_is_rewarded() {
    let mut env = HighwayEnv::new(multi_agent(2)).unwrap();
    let obs = env.reset(Some(3));
    assert_eq!(env.agent_count(), 2);
    assert_eq!(env.controlled(), &[0, 26]); // near_split(50, 2): 25 vehicles after each
    assert_eq!(env.action_space().n, 5);
    assert_eq!(env.action_space_label(), "Tuple(Discrete(5), Discrete(5))");
    assert_eq!(obs.len(), 2 * 5 * 5);
    assert!(env.observation_space().contains(&obs));
    // Each part is its vehicle's: the second's first row is that vehicle, present.
    assert_ne!(obs[..25], obs[25..]);
    assert_eq!((obs[0], obs[25]), (1.0, 1.0));
    // One action per vehicle, each in the space.
    for bad in [&[1][..], &[1, 1, 1], &[1, 5]] {
        let err = env.step_agents(bad).unwrap_err().to_string();
        assert!(err.contains("Tuple(Discrete(5), Discrete(5))"), "{err}");
    }
    assert!(env.step(1).is_err(), "one action for two agents");
    let speeds = |env: &HighwayEnv| {
        env.controlled()
            .iter()
            .map(|&i| env.road().vehicles[i].target_speed)
            .collect::<Vec<_>>()
    };
    assert_eq!(speeds(&env), [25.0, 25.0]);
    // FASTER for the first, SLOWER for the second.
    let step = env.step_agents(&[3, 4]).unwrap();
    assert_eq!(speeds(&env), [30.0, 20.0]);
    assert_eq!(env.agents_actions(), &[3, 4]);
    let rewards = env.agents_rewards();
    let ends = env.agents_terminated();
    assert_eq!(rewards.len(), 2);
    // highway-env's reward and end are the first vehicle's.
    assert_eq!(rewards[0].to_bits(), step.reward.to_bits());
    assert_eq!(ends[0], step.terminated);
    assert_eq!(env.info().action, Some(3));
}

#[test]
fn several_controlled_vehicles_without_the_multi_agent_types_let_the_first_act() {
    let config = HighwayConfig::highway_v0()
        .updated(&json!({"controlled_vehicles": 3, "vehicles_count": 10}))
        .unwrap();
    let mut env = HighwayEnv::new(config).unwrap();
    env.reset(Some(8));
    assert_eq!(env.controlled(), &[0, 5, 9]); // near_split(10, 3) = [4, 3, 3]
    assert_eq!(env.agent_count(), 1);
    let kinds: Vec<VehicleKind> = env.road().vehicles.iter().map(|v| v.kind).collect();
    assert_eq!(kinds.iter().filter(|&&k| k == VehicleKind::Mdp).count(), 3);
    let obs = env.observation_space().shape().to_vec();
    assert_eq!(obs, [5, 5]);
    env.step(3).unwrap();
    env.step_agents(&[3]).unwrap();
    assert!(env.step_agents(&[3, 3]).is_err());
    // The others keep their target speed.
    let v = &env.road().vehicles;
    assert_eq!(
        (v[0].target_speed, v[5].target_speed, v[9].target_speed),
        (30.0, 25.0, 25.0)
    );
    assert!(env.agents_actions().is_empty());
    assert_eq!(env.agents_rewards().len(), 3);
}

#[test]
fn the_first_vehicle_s_part_of_a_multi_agent_observation_is_its_own_observation() {
    let plain = HighwayConfig::highway_v0()
        .updated(&json!({"controlled_vehicles": 2}))
        .unwrap();
    let (mut a, mut b) = (
        HighwayEnv::new(multi_agent(2)).unwrap(),
        HighwayEnv::new(plain).unwrap(),
    );
    let (oa, ob) = (a.reset(Some(21)), b.reset(Some(21)));
    assert_eq!(a.road(), b.road(), "the same scene from the same seed");
    assert_eq!(oa[..25], ob[..]);
    for _ in 0..5 {
        let sa = a.step_agents(&[1, 1]).unwrap();
        let sb = b.step(1).unwrap();
        assert_eq!(sa.obs[..25], sb.obs[..]);
        assert_eq!(sa.reward.to_bits(), sb.reward.to_bits());
    }
}

#[test]
fn the_same_seed_and_actions_give_the_same_trace() {
    let play = || {
        let mut env = HighwayEnv::new(multi_agent(3)).unwrap();
        let mut trace = vec![env.reset(Some(5))];
        for k in 0..12 {
            let step = env.step_agents(&[k % 5, (k + 2) % 5, 1]).unwrap();
            let done = step.done();
            trace.push(step.obs);
            if done {
                break;
            }
        }
        trace
    };
    assert_eq!(play(), play());
}

#[test]
fn bad_counts_are_refused_by_name() {
    for n in [0, 17] {
        let err = HighwayConfig::highway_v0()
            .updated(&json!({"controlled_vehicles": n}))
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("controlled_vehicles") && err.contains("1 to 16"),
            "{err}"
        );
    }
    // Sixteen vehicles' grids of 1000 x 1000 are more than one observation may hold.
    let err = HighwayConfig::highway_v0()
        .updated(&json!({
            "controlled_vehicles": 16,
            "observation": {"type": "MultiAgentObservation", "observation_config": {
                "type": "OccupancyGrid", "grid_size": [[-500, 500], [-500, 500]],
                "grid_step": [1, 1], "features": ["presence"]}}}))
        .unwrap_err()
        .to_string();
    assert!(err.contains("observation"), "{err}");
    let err = HighwayConfig::highway_v0()
        .updated(&json!({"controlled_vehicles": 2}))
        .unwrap()
        .require_one_controlled("the shield")
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("controlled_vehicles") && err.contains("the shield") && err.contains("2"),
        "{err}"
    );
    assert!(
        HighwayConfig::highway_v0()
            .require_one_controlled("the shield")
            .is_ok()
    );
}

#[test]
fn a_scene_has_one_mdp_vehicle_per_controlled_vehicle() {
    let doc = golden("highway_highway_v0_ma2_seed70.json");
    let network = RoadNetwork::highway(4);
    let vehicles = vehicles_from_json(&doc["vehicles"], &network).unwrap();
    let err = HighwayEnv::from_scene(HighwayConfig::highway_v0(), vehicles.clone())
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("2 MDPVehicles") && err.contains("controls 1"),
        "{err}"
    );
    let env = HighwayEnv::from_scene(multi_agent(2), vehicles).unwrap();
    assert_eq!(env.controlled().len(), 2);
    assert_eq!(env.ego_index(), 0);
}

#[test]
fn the_multi_agent_recordings_replay_and_each_agent_s_reward_is_compared() {
    let names = [
        "highway_highway_v0_ma2_seed70.json",
        "highway_highway_v0_ma2_seed71.json",
        "highway_highway_v0_ma2_seed72.json",
        "highway_highway_v0_ma2_seed73.json",
        "highway_highway_v0_ma2_fixed_seed74.json",
        "highway_highway_v0_ma2_idle_seed77.json",
        "highway_highway_v0_controlled2_seed75.json",
        "highway_highway_fast_v0_ma3_ttc_seed76_first11.json",
        "highway_highway_fast_v0_ma2_grid_seed78.json",
    ];
    for name in names {
        let doc = golden(name);
        assert!(doc["steps"][0]["agents_rewards"].is_array(), "{name}");
        let r = replay(&doc).unwrap();
        assert!(r.divergence.is_none(), "{name}: {:?}", r.divergence);
    }
    // A changed reward or end of the second vehicle is found.
    let mut doc = golden("highway_highway_v0_ma2_seed70.json");
    let step = &mut doc["steps"][2];
    let r = step["agents_rewards"][1].as_f64().unwrap();
    step["agents_rewards"][1] = json!(r + 0.01);
    let d = replay(&doc).unwrap().divergence.expect("a divergence");
    assert!(d.to_string().contains("agents_rewards[1]"), "{d}");
    let mut doc = golden("highway_highway_v0_ma2_seed70.json");
    let end = doc["steps"][0]["agents_terminated"][1].as_bool().unwrap();
    doc["steps"][0]["agents_terminated"][1] = json!(!end);
    let d = replay(&doc).unwrap().divergence.expect("a divergence");
    assert!(d.to_string().contains("agents_terminated[1]"), "{d}");
}
