//! `HighwayEnv` as an env of a `vec_env::VecEnv`: its observation row, its info, the cost of a
//! step and the memory of an env, from its configuration.

use rl_core::Env;
use vec_env::{BatchEnv, ObsLayout};

use crate::config::limits;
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
}
