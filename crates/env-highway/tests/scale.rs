//! Large scenes: seeded episodes pinned bit for bit (so that a faster scene creation,
//! index or broad phase is seen to change nothing), and large legal configurations.

use env_highway::{HighwayConfig, HighwayEnv, Vehicle};
use rl_core::Env;
use serde_json::json;

/// FNV-1a over 64-bit words.
struct Fnv(u64);

impl Fnv {
    fn new() -> Self {
        Fnv(0xcbf2_9ce4_8422_2325)
    }
    fn word(&mut self, w: u64) {
        for b in w.to_le_bytes() {
            self.0 ^= u64::from(b);
            self.0 = self.0.wrapping_mul(0x0100_0000_01b3);
        }
    }
    fn vehicle(&mut self, v: &Vehicle) {
        for x in [v.position[0], v.position[1], v.heading, v.speed, v.timer] {
            self.word(x.to_bits());
        }
        self.word(v.lane_index.0 as u64);
        self.word(v.target_lane_index.0 as u64);
        self.word(u64::from(v.crashed));
    }
}

/// A hash of every observation, reward, flag and vehicle state of `steps` policy
/// steps from `reset(seed)`, resetting with the next seed when an episode ends, and
/// how many vehicles crashed and changed lanes over the steps.
fn trace_hash(config: serde_json::Value, seed: u64, steps: usize) -> (u64, usize, usize) {
    let mut env = HighwayEnv::new(HighwayConfig::from_json(&config).unwrap()).unwrap();
    let mut h = Fnv::new();
    let mut seed = seed;
    let obs = env.reset(Some(seed));
    obs.iter().for_each(|x| h.word(u64::from(x.to_bits())));
    let state = |env: &HighwayEnv| -> Vec<(usize, bool)> {
        let vehicles = &env.road().vehicles;
        vehicles
            .iter()
            .map(|v| (v.lane_index.0, v.crashed))
            .collect()
    };
    let mut before = state(&env);
    let (mut crashes, mut lane_changes) = (0, 0);
    let actions = [1, 3, 0, 1, 2, 4, 1, 3];
    for t in 0..steps {
        let s = env.step(actions[t % actions.len()]).unwrap();
        s.obs.iter().for_each(|x| h.word(u64::from(x.to_bits())));
        h.word(s.reward.to_bits());
        h.word(u64::from(s.terminated) | u64::from(s.truncated) << 1);
        env.road().vehicles.iter().for_each(|v| h.vehicle(v));
        let after = state(&env);
        for (b, a) in before.iter().zip(&after) {
            crashes += usize::from(a.1 && !b.1);
            lane_changes += usize::from(a.0 != b.0);
        }
        before = after;
        if s.terminated || s.truncated {
            seed += 1;
            let obs = env.reset(Some(seed));
            obs.iter().for_each(|x| h.word(u64::from(x.to_bits())));
            before = state(&env);
        }
    }
    (h.0, crashes, lane_changes)
}

/// A dense scene with its vehicles listed in a scrambled road order (as a scene
/// loaded from JSON may be), stepped `steps` times: the hash of its states.
fn scrambled_scene_hash(steps: usize) -> u64 {
    let config = HighwayConfig::from_json(&json!({"lanes_count": 3, "vehicles_count": 400,
                                                  "vehicles_density": 2.5}))
    .unwrap();
    let mut env = HighwayEnv::new(config.clone()).unwrap();
    env.reset(Some(6));
    let vehicles = &env.road().vehicles;
    // A fixed permutation: i -> 7 i mod n (n = 401 is prime).
    let n = vehicles.len();
    let scrambled: Vec<Vehicle> = (0..n).map(|i| vehicles[7 * i % n].clone()).collect();
    let mut env = HighwayEnv::from_scene(config, scrambled).unwrap();
    let mut h = Fnv::new();
    for t in 0..steps {
        let s = env.step([1, 3, 2, 1][t % 4]).unwrap();
        s.obs.iter().for_each(|x| h.word(u64::from(x.to_bits())));
        env.road().vehicles.iter().for_each(|v| h.vehicle(v));
    }
    h.0
}

#[test]
fn seeded_episodes_are_stable_across_versions() {
    let traces = [
        trace_hash(json!({}), 0, 45),
        trace_hash(
            json!({"lanes_count": 3, "vehicles_count": 20, "simulation_frequency": 5,
                   "duration": 30, "ego_spacing": 1.5, "traffic_check_collisions": false}),
            1,
            70,
        ),
        trace_hash(json!({"observation": {"type": "OccupancyGrid"}}), 2, 20),
        trace_hash(
            json!({"observation": {"type": "Kinematics", "order": "shuffled", "see_behind": true}}),
            3,
            20,
        ),
        // Dense traffic: crashes, lane changes and ties in the index.
        trace_hash(
            json!({"lanes_count": 3, "vehicles_count": 300, "vehicles_density": 3}),
            4,
            20,
        ),
        trace_hash(
            json!({"lanes_count": 12, "vehicles_count": 1000, "vehicles_density": 2,
                   "simulation_frequency": 5}),
            5,
            8,
        ),
    ];
    // A change here changes every seeded experiment: make it a visible decision.
    let hashes = traces.map(|t| t.0);
    let pinned = [
        0x0b8a_5e27_e490_05bd,
        0xc279_b66d_ced4_56b0,
        0x0367_f782_65a4_251d,
        0x0576_55fd_dbfa_622e,
        0x94b3_439a_14cf_9842,
        0x2d27_c7f7_baf3_cafa,
    ];
    assert_eq!(hashes, pinned, "{hashes:#x?}");
    let scrambled = scrambled_scene_hash(10);
    assert_eq!(scrambled, 0xf57c_0fae_279e_38c4, "{scrambled:#x}");
    // The dense scenes exercise what they are there for.
    for t in &traces[4..] {
        assert!(t.1 > 0 && t.2 > 0, "crashed, changed lanes: {t:?}");
    }
}
