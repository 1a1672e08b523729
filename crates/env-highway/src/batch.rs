//! `HighwayEnv` and the scenario envs as envs of a `vec_env::VecEnv`: the observation row,
//! the info, the cost of a step and the memory of an env, from its configuration.

use rl_core::Env;
use vec_env::{BatchEnv, ObsLayout};

use crate::config::limits;
use crate::scenarios::any::AnyScenarioEnv;
use crate::scenarios::env::ScenarioInfo;
use crate::{HighwayEnv, Info};

/// What one vehicle-frame (one vehicle moved through one simulation frame) costs \[ns\]:
/// about 0.12 us at highway-fast-v0's size (the `scale` benchmark of `benches/highway.rs`).
pub const NANOS_PER_VEHICLE_FRAME: u64 = 120;

impl BatchEnv for HighwayEnv {
    type Info = Info;

    fn obs_layout(&self) -> ObsLayout {
        ObsLayout::Box(self.observation_space().shape().to_vec())
    }

    fn write_obs(obs: &Vec<f32>, row: &mut [f32]) {
        row.copy_from_slice(obs);
    }

    fn info(&self) -> Info {
        *HighwayEnv::info(self)
    }

    fn step_cost(&self) -> u64 {
        let config = self.config();
        let frames = u64::from(config.frames_per_action()).max(1);
        frames * (config.vehicles_count as u64 + 1) * NANOS_PER_VEHICLE_FRAME
    }

    /// The budgets' sizes ([`limits`]) of this configuration: the copies of the road
    /// with its vehicles and lanes, and the observation's values.
    fn memory_bytes(&self) -> u64 {
        let config = self.config();
        let road = (config.vehicles_count as u64 + 1) * limits::BYTES_PER_VEHICLE
            + config.lanes_count as u64 * limits::BYTES_PER_LANE;
        let observation =
            self.observation_space().flat_dim() as u64 * limits::OBSERVATION_BYTES_PER_VALUE;
        std::mem::size_of::<HighwayEnv>() as u64 + limits::ROAD_COPIES * road + observation
    }
}

/// The vehicle-frames of a scenario step cost about as much as highway-v0's; its few
/// vehicles and lanes, and objects counted as vehicles.
impl BatchEnv for AnyScenarioEnv {
    type Info = ScenarioInfo;

    fn obs_layout(&self) -> ObsLayout {
        ObsLayout::Box(self.observation_space().shape().to_vec())
    }

    fn write_obs(obs: &Vec<f32>, row: &mut [f32]) {
        row.copy_from_slice(obs);
    }

    fn info(&self) -> ScenarioInfo {
        AnyScenarioEnv::info(self).clone()
    }

    fn step_cost(&self) -> u64 {
        let frames = u64::from(self.frames_per_action()).max(1);
        frames * (self.max_vehicles() as u64 + 1) * NANOS_PER_VEHICLE_FRAME
    }

    fn memory_bytes(&self) -> u64 {
        let world = self.world();
        let bodies = (self.max_vehicles() + world.objects.len()) as u64;
        let road = bodies * limits::BYTES_PER_VEHICLE
            + world.network.lane_count() as u64 * limits::BYTES_PER_LANE;
        let observation =
            self.observation_space().flat_dim() as u64 * limits::OBSERVATION_BYTES_PER_VALUE;
        std::mem::size_of::<AnyScenarioEnv>() as u64 + limits::ROAD_COPIES * road + observation
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::HighwayConfig;

    #[test]
    fn the_cost_and_memory_of_an_env_follow_its_config() {
        let fast = HighwayEnv::new(HighwayConfig::highway_fast_v0()).unwrap();
        // 5 frames per step x (20 vehicles + ego).
        assert_eq!(fast.step_cost(), 5 * 21 * NANOS_PER_VEHICLE_FRAME);
        let mut config = HighwayConfig::highway_fast_v0();
        config.vehicles_count = 200;
        let crowded = HighwayEnv::new(config).unwrap();
        assert_eq!(
            crowded.memory_bytes() - fast.memory_bytes(),
            180 * limits::ROAD_COPIES * limits::BYTES_PER_VEHICLE
        );
        assert_eq!(fast.obs_layout(), ObsLayout::Box(vec![5, 5]));
    }

    #[test]
    fn a_vector_of_scenario_envs_steps_each_as_the_env_alone() {
        use vec_env::{AutoresetMode, VecEnv, VecOptions};
        let make = || AnyScenarioEnv::new("roundabout-v1", &serde_json::json!({}), 0).unwrap();
        let options = VecOptions {
            mode: AutoresetMode::SameStep,
            max_episode_steps: None,
            num_threads: Some(2),
        };
        let mut vec = VecEnv::new(make(), 3, options).unwrap();
        let seeds = [Some(5), Some(6), Some(7)];
        vec.reset(&seeds, None).unwrap();
        let mut alone: Vec<AnyScenarioEnv> = seeds
            .iter()
            .map(|s| {
                let mut e = make();
                e.reset(*s);
                e
            })
            .collect();
        let row = vec.layout().row_len();
        let mut ended = 0;
        for t in 0..40 {
            let actions: Vec<usize> = (0..3).map(|i| (t + i) % 5).collect();
            vec.step(&actions).unwrap();
            for (i, env) in alone.iter_mut().enumerate() {
                let step = env.step(actions[i]).unwrap();
                let lane = &vec.lanes()[i];
                assert_eq!(lane.reward, step.reward, "env {i} step {t}");
                let done = step.terminated || step.truncated;
                assert_eq!(lane.ended, done, "env {i} step {t}");
                if done {
                    ended += 1;
                    assert_eq!(&vec.final_obs()[i * row..(i + 1) * row], &step.obs[..]);
                    assert_eq!(lane.final_info, *AnyScenarioEnv::info(env));
                    env.reset(None);
                }
                assert_eq!(&vec.obs()[i * row..(i + 1) * row], &env.observe()[..]);
            }
        }
        assert!(ended >= 3, "{ended} episodes ended");
        let env = make();
        assert_eq!(env.step_cost(), 15 * 9 * NANOS_PER_VEHICLE_FRAME);
    }
}
