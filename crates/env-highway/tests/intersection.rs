//! The intersection against highway-env's: every episode recorded by
//! `tools/record_intersection.py` (`data/golden/intersection_*.json`) replays on the
//! reference's draws to its scenes, spawns, removals, observations, rewards and `info`;
//! a changed draw or state is seen; seeded episodes are deterministic and sound; bad
//! configs are refused by name.

use std::path::PathBuf;

use env_highway::observation::Layout;
use env_highway::scenarios::any::AnyScenarioEnv;
use env_highway::scenarios::intersection::{Intersection, MAX_VEHICLES, has_arrived};
use env_highway::scenarios::intersection_env::IntersectionEnv;
use env_highway::scenarios::intersection_golden::{recognises, recorded_env, replay};
use rl_core::Env;
use serde_json::{Value, json};

fn files() -> Vec<(String, Value)> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../data/golden");
    let mut out = Vec::new();
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().and_then(|e| e.to_str()) != Some("json") {
            continue;
        }
        let doc: Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
        if recognises(&doc) {
            out.push((path.display().to_string(), doc));
        }
    }
    out.sort_by(|a, b| a.0.cmp(&b.0));
    out
}

fn file(name: &str) -> Value {
    let (_, doc) = (files().into_iter())
        .find(|(path, _)| path.ends_with(name))
        .unwrap_or_else(|| panic!("no golden file {name}"));
    doc
}

#[test]
fn every_recorded_episode_replays_on_the_reference_s_draws() {
    let files = files();
    let per_id = |id: &str| files.iter().filter(|(_, d)| d["env_id"] == id).count();
    for id in env_highway::scenarios::intersection_golden::IDS {
        assert!(per_id(id) >= 6, "{id}: {} recordings", per_id(id));
    }
    let (mut yields, mut spawns, mut removals) = (0, 0, 0);
    for (path, doc) in &files {
        let r = replay(doc).unwrap();
        assert!(r.divergence.is_none(), "{path}: {}", r.divergence.unwrap());
        let steps = doc["steps"].as_array().unwrap();
        assert!(
            r.checked > 100 * steps.len(),
            "{path}: {} checked",
            r.checked
        );
        let mut before = doc["reset"]["vehicles"].as_array().unwrap().len();
        for s in steps {
            let after = s["vehicles"].as_array().unwrap();
            let entered = (s["draws"].as_array().unwrap().iter())
                .filter(|d| d["f"] == "uniform" && d["low"] == 3.5)
                .count();
            spawns += entered;
            removals += before + entered - after.len();
            yields += after.iter().filter(|v| v["is_yielding"] == true).count();
            before = after.len();
        }
    }
    // The recordings see traffic yield, enter and leave.
    assert!(
        yields >= 20 && spawns >= 50 && removals >= 5,
        "{yields} yields, {spawns} spawns, {removals} removals"
    );
}

#[test]
fn a_changed_draw_or_state_is_a_divergence() {
    let doc = file("intersection_v0_seed0.json");
    let mut draw = doc.clone();
    let normal = draw["steps"][0]["draws"]
        .as_array_mut()
        .unwrap()
        .iter_mut()
        .find(|d| d["f"] == "normal")
        .expect("a vehicle entered after the first step");
    normal["value"] = json!(normal["value"].as_f64().unwrap() + 0.5);
    assert!(replay(&draw).unwrap().divergence.is_some());

    let mut state = doc.clone();
    let x = &mut state["steps"][1]["vehicles"][0]["position"][0];
    *x = json!(x.as_f64().unwrap() + 1e-3);
    let d = replay(&state).unwrap().divergence.unwrap().to_string();
    assert!(d.contains("position"), "{d}");

    let mut fewer = doc.clone();
    fewer["steps"][0]["draws"].as_array_mut().unwrap().pop();
    let d = replay(&fewer).unwrap().divergence.unwrap().to_string();
    assert!(d.contains("draw"), "{d}");

    let mut unknown = doc;
    unknown["reset"]["draws"][0]["f"] = json!("shuffle");
    assert!(
        replay(&unknown)
            .unwrap_err()
            .to_string()
            .contains("shuffle")
    );
}

#[test]
fn a_replaying_env_says_when_it_runs_out_of_draws_and_the_next_episode_is_drawn() {
    let doc = file("intersection_v0_seed0.json");
    let mut env = recorded_env(&doc).unwrap();
    let steps = doc["steps"].as_array().unwrap();
    for s in steps {
        env.step(s["action"].as_u64().unwrap() as usize).unwrap();
        assert!(env.draw_problem().is_none());
    }
    assert_eq!(env.draws_left(), 0);
    // Past the recording's last step, the draws are neutral, and said to be.
    let mut past = env.clone();
    past.step(1).unwrap();
    assert!(past.draw_problem().unwrap().contains("one more"));
    // The recording is one episode's: the next draws from the generator.
    env.reset(None);
    env.step(1).unwrap();
    assert!(env.draw_problem().is_none());
}

#[test]
fn seeded_episodes_are_deterministic_and_keep_their_invariants() {
    let play = |seed: u64| {
        let mut env = IntersectionEnv::new(Intersection::V0, &json!({}), seed).unwrap();
        let mut rng = rl_core::rng_from_seed(seed + 100);
        let mut out = Vec::new();
        let mut alive_max = 0;
        loop {
            let a = rl_core::rand::RngExt::random_range(&mut rng, 0..3);
            let step = env.step(a).unwrap();
            let info = env.info();
            assert_eq!(info.agents_rewards.len(), 1);
            assert_eq!(info.agents_rewards[0], step.reward);
            assert!(step.obs.iter().all(|x| (-1.0..=1.0).contains(x)));
            let ego = env.ego_index();
            assert_eq!(
                env.world().vehicles[ego].kind,
                env_highway::VehicleKind::Mdp
            );
            alive_max = alive_max.max(env.world().vehicles.len());
            out.push((step.reward, step.terminated, step.truncated, step.obs));
            if step.terminated || step.truncated {
                let arrived = has_arrived(env.world(), env.ego_index());
                assert_eq!(step.terminated, info.crashed || arrived);
                break;
            }
        }
        assert!(alive_max <= MAX_VEHICLES);
        out
    };
    for seed in 0..20 {
        assert_eq!(play(seed), play(seed));
    }
    assert_ne!(play(1), play(2));
}

#[test]
fn a_clone_sees_the_same_future() {
    let mut env = IntersectionEnv::new(Intersection::V2, &json!({}), 5).unwrap();
    env.step(2).unwrap();
    let mut copy = env.clone();
    for a in [1, 2, 0, 1, 1] {
        let (x, y) = (env.step(a).unwrap(), copy.step(a).unwrap());
        assert_eq!(x.obs, y.obs);
        assert_eq!(env.world().vehicles.len(), copy.world().vehicles.len());
    }
}

#[test]
fn bad_configs_are_refused_by_name() {
    let refused = |config: Value, key: &str| {
        let e = AnyScenarioEnv::new("intersection-v0", &config, 0)
            .unwrap_err()
            .to_string();
        assert!(e.contains(key), "{config}: {e}");
    };
    refused(json!({"destination": "o9"}), "destination");
    refused(json!({"spawn_probability": 1.5}), "spawn_probability");
    refused(json!({"controlled_vehicles": 0}), "controlled_vehicles");
    refused(json!({"duration": -1.0}), "duration");
    refused(
        json!({"reward_speed_range": [9.0, 7.0]}),
        "reward_speed_range",
    );
    refused(json!({"simulation_frequency": 1}), "simulation_frequency");
    refused(json!({"initial_vehicle_count": 10_000}), "duration");
    // A long episode could spawn beyond the budget: refused when made, never capped.
    refused(json!({"duration": 1000.0}), "limit is 256");
    refused(json!({"lanes_count": 3}), "lanes_count");
    // Accepted: a drawn destination, several controlled vehicles.
    let mut env = AnyScenarioEnv::new("intersection-v0", &json!({"destination": null}), 3).unwrap();
    env.step(1).unwrap();
    let mut two =
        IntersectionEnv::new(Intersection::V0, &json!({"controlled_vehicles": 2}), 3).unwrap();
    assert_eq!(two.controlled().len(), 2);
    two.step(1).unwrap();
    assert_eq!(two.info().agents_terminated.len(), 2);
    // An action outside the three is an error.
    assert!(two.step(3).is_err());
    // What plays one vehicle refuses two, naming itself and the key.
    let e = AnyScenarioEnv::new("intersection-v0", &json!({"controlled_vehicles": 2}), 0)
        .unwrap()
        .require_one_controlled("the planner")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("the planner") && e.contains("controlled_vehicles"),
        "{e}"
    );
    assert!(env.require_one_controlled("the planner").is_ok());
}

#[test]
fn the_multi_agent_ids_take_an_action_and_observe_from_each_controlled_vehicle() {
    for id in [
        "intersection-multi-agent-v0",
        "intersection-multi-agent-v1",
        "intersection-multi-agent-v2",
    ] {
        let mut env = AnyScenarioEnv::new(id, &json!({}), 4).unwrap();
        assert_eq!(env.agent_count(), 2);
        assert_eq!(env.observation_layout().len(), 2 * 15 * 7);
        let config = env.config_json();
        assert_eq!(config["action"]["type"], "MultiAgentAction");
        assert_eq!(
            config["action"]["action_config"]["type"],
            "DiscreteMetaAction"
        );
        assert_eq!(config["observation"]["type"], "MultiAgentObservation");
        assert_eq!(config["controlled_vehicles"], 2);
        // The config reads back through its own JSON.
        let again = AnyScenarioEnv::new(id, &config, 4).unwrap();
        assert_eq!(again.config_json(), config);
        // One action is not a step of two agents; three actions are not either.
        let e = env.step(1).unwrap_err().to_string();
        assert!(e.contains("Tuple(Discrete(3), Discrete(3))"), "{e}");
        assert!(env.step_agents(&[1, 1, 1]).is_err());
        assert!(env.step_agents(&[1, 3]).is_err());
        let step = env.step_agents(&[2, 0]).unwrap();
        // Each part's first row is its own vehicle: present, at its own place.
        let controlled = env.controlled();
        for (k, part) in step.obs.chunks(15 * 7).enumerate() {
            let v = &env.world().vehicles[controlled[k]];
            assert_eq!(part[0], 1.0);
            let x = (v.position[0] / 100.0).clamp(-1.0, 1.0) as f32;
            assert!((part[1] - x).abs() < 1e-6, "{id}: agent {k}");
        }
        assert_eq!(env.info().agents_actions, vec![2, 0]);
        assert_eq!(env.info().agents_rewards.len(), 2);
    }
    // The other scenarios observe and act for one vehicle; highway-v0 for each, as here
    // (`tests/multi_agent.rs`): with one controlled vehicle, a tuple of one observation.
    let multi = json!({"observation": {"type": "MultiAgentObservation",
        "observation_config": {"type": "Kinematics"}}});
    let e = AnyScenarioEnv::new("merge-v0", &multi, 0)
        .unwrap_err()
        .to_string();
    assert!(e.contains("intersection"), "{e}");
    let highway = env_highway::HighwayConfig::highway_v0()
        .updated(&multi)
        .and_then(env_highway::HighwayEnv::new)
        .unwrap();
    assert_eq!(
        highway.observation_layout(),
        Layout::Tuple(vec![Layout::Part {
            shape: vec![5, 5],
            image: false
        }])
    );
}

#[test]
fn a_route_s_positions_in_one_walk_are_those_of_each_distance_alone() {
    use env_highway::network::RouteStep;
    let net = env_highway::scenarios::intersection::road().unwrap();
    let lanes: Vec<_> = net.lanes_with_ids().map(|(id, _)| id).collect();
    let step = |l: env_highway::network::LaneId, id: Option<usize>| RouteStep {
        from: l.from,
        to: l.to,
        id,
    };
    let mut routes = 0;
    for &a in &lanes {
        for &b in lanes.iter().filter(|b| b.from == a.to) {
            for &c in lanes.iter().filter(|c| c.from == b.to).take(1) {
                let route = [step(a, Some(a.id)), step(b, None), step(c, Some(c.id))];
                let distances: Vec<f64> = (0..40).map(|k| -3.0 + 7.3 * k as f64).collect();
                let walked = net
                    .positions_headings_along_route(&route, distances.iter().copied(), 0.0, a)
                    .unwrap();
                for (&d, got) in distances.iter().zip(&walked) {
                    let alone = net.position_heading_along_route(&route, d, 0.0, a).unwrap();
                    assert_eq!(got.0.map(f64::to_bits), alone.0.map(f64::to_bits), "{d}");
                    assert_eq!(got.1.to_bits(), alone.1.to_bits(), "{d}");
                }
                routes += 1;
            }
        }
    }
    assert!(routes > 10, "{routes} routes");
    // A lane the network lacks is an error, as for each distance alone.
    let a = lanes[0];
    let missing = [step(a, Some(a.id)), step(a, Some(7))];
    assert!(
        net.position_heading_along_route(&missing, 1e4, 0.0, a)
            .is_err()
    );
    assert!(
        net.positions_headings_along_route(&missing, [1.0, 1e4].into_iter(), 0.0, a)
            .is_err()
    );
}
