//! two-way-v0 (`envs/two_way_env.py`): a two-lane road with one lane of oncoming traffic.

use rand_distr::StandardNormal;
use rl_core::Rng;
use rl_core::rand::RngExt;
use serde::{Deserialize, Serialize};

use crate::config::scenario::finite;
use crate::config::{ObservationConfig, ScenarioConfig, ScenarioKeys, TimeToCollisionConfig};
use crate::geometry::Lanes;
use crate::lanes::{DEFAULT_WIDTH, Lane};
use crate::network::{LaneId, RoadNetwork};
use crate::vehicle::Vehicle;
use crate::world::World;

use super::env::{Rewards, Scenario, weighted_sum};
use super::{CL, N, S, lines};

/// Length of the road \[m\] (`_make_road`'s default).
pub const LENGTH: f64 = 800.0;

/// The road of `_make_road(length)`: lanes 0 and 1 from `a` to `b`, and the oncoming lane
/// from `b` back to `a` on top of lane 0.
pub fn road(length: f64) -> crate::Result<RoadNetwork> {
    let mut net = RoadNetwork::new();
    net.add_lane(
        "a",
        "b",
        Lane::straight([0.0, 0.0], [length, 0.0], lines(CL, S)),
    )?;
    net.add_lane(
        "a",
        "b",
        Lane::straight([0.0, DEFAULT_WIDTH], [length, DEFAULT_WIDTH], lines(N, CL)),
    )?;
    net.add_lane(
        "b",
        "a",
        Lane::straight([length, 0.0], [0.0, 0.0], lines(N, N)),
    )?;
    Ok(net)
}

/// two-way-v0's own config keys and their defaults (`TwoWayEnv.default_config`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TwoWayKeys {
    /// Read by no reward term (default 0); kept for compatibility.
    pub collision_reward: f64,
    /// A constraint weight of the reference's CMDP framing, read by no term (default 1).
    pub left_lane_constraint: f64,
    /// Reward weight of keeping to the lane of lowest id, the one beside the oncoming
    /// traffic's (default 0.2).
    pub left_lane_reward: f64,
    /// Reward weight of the speed index over the last (default 0.8).
    pub high_speed_reward: f64,
}

impl Default for TwoWayKeys {
    fn default() -> Self {
        TwoWayKeys {
            collision_reward: 0.0,
            left_lane_constraint: 1.0,
            left_lane_reward: 0.2,
            high_speed_reward: 0.8,
        }
    }
}

impl ScenarioKeys for TwoWayKeys {
    fn reward_weight(&self, name: &str) -> f64 {
        crate::config::scenario::reward_weights!(
            self,
            name,
            f64: [
                collision_reward, left_lane_constraint, left_lane_reward, high_speed_reward
            ],
            whole: [],
            optional: []
        )
    }

    fn validate(&self) -> crate::Result<()> {
        for (key, value) in [
            ("collision_reward", self.collision_reward),
            ("left_lane_constraint", self.left_lane_constraint),
            ("left_lane_reward", self.left_lane_reward),
            ("high_speed_reward", self.high_speed_reward),
        ] {
            finite(key, value)?;
        }
        Ok(())
    }
}

/// The registry's time limit of two-way-v0 (`max_episode_steps=15`), which `gym.make`
/// applies as a truncation.
pub const MAX_EPISODE_STEPS: u64 = 15;

/// two-way-v0.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TwoWay;

impl Scenario for TwoWay {
    type Keys = TwoWayKeys;

    fn id(&self) -> &'static str {
        "two-way-v0"
    }

    fn default_config(&self) -> ScenarioConfig<TwoWayKeys> {
        ScenarioConfig {
            observation: ObservationConfig::TimeToCollision(TimeToCollisionConfig { horizon: 5.0 }),
            ..ScenarioConfig::default()
        }
    }

    fn empty_world(&self, config: &ScenarioConfig<TwoWayKeys>) -> World {
        World::new(
            road(LENGTH).expect("two-way-v0's road is well formed"),
            Vec::new(),
            Vec::new(),
            config.common.neighbour_vehicles_connected_lanes,
        )
    }

    /// The ego on `a -> b` lane 1 at 30 m and 30 m/s; three vehicles ahead on its lane
    /// (at 70, 110, 150 m plus N(0, 10) m, 24 + N(0, 2) m/s) and two oncoming on `b -> a`
    /// (at 200 and 300 m plus N(0, 10) m, 20 + N(0, 5) m/s), none changing lanes
    /// (`TwoWayEnv._make_vehicles`).
    fn create(&self, config: &ScenarioConfig<TwoWayKeys>, rng: &mut Rng) -> (World, usize) {
        let mut world = self.empty_world(config);
        let net = &world.network;
        let node = |name: &str| net.node(name).expect("a node of two-way-v0's road");
        let (a, b) = (node("a"), node("b"));
        let ahead = LaneId {
            from: a,
            to: b,
            id: 1,
        };
        let oncoming = LaneId {
            from: b,
            to: a,
            id: 0,
        };
        let normal = |rng: &mut Rng| -> f64 { rng.sample(StandardNormal) };
        let lane = net.lane_at(ahead);
        let mut vehicles = vec![Vehicle::new_mdp(
            net,
            lane.position(30.0, 0.0),
            0.0,
            30.0,
            &config.action.target_speeds,
        )];
        for i in 0..3 {
            let s = 70.0 + 40.0 * f64::from(i);
            let position = lane.position(s + 10.0 * normal(rng), 0.0);
            let speed = 24.0 + 2.0 * normal(rng);
            let mut v = Vehicle::new_idm(net, position, lane.heading_at(s), speed);
            v.enable_lane_change = false;
            vehicles.push(v);
        }
        let lane = net.lane_at(oncoming);
        for i in 0..2 {
            let s = 200.0 + 100.0 * f64::from(i);
            let position = lane.position(s + 10.0 * normal(rng), 0.0);
            let speed = 20.0 + 5.0 * normal(rng);
            let mut v = Vehicle::new_idm(net, position, lane.heading_at(s), speed);
            v.enable_lane_change = false;
            v.target_lane_index = oncoming;
            vehicles.push(v);
        }
        world.vehicles = vehicles;
        (world, 0)
    }

    /// The speed index over the last, and how far the target lane is from the road's
    /// last lane over the road's lanes less one (0 / 0, NaN, on a one-lane road, where the
    /// reference divides by zero).
    fn rewards(
        &self,
        _config: &ScenarioConfig<TwoWayKeys>,
        world: &World,
        ego: usize,
        _action: Option<usize>,
    ) -> Rewards {
        let v = &world.vehicles[ego];
        let lanes = world.network.all_side_lanes(v.lane_index).len() as f64;
        vec![
            (
                "high_speed_reward",
                v.speed_index as f64 / (v.target_speeds.len() - 1) as f64,
            ),
            (
                "left_lane_reward",
                (lanes - 1.0 - v.target_lane_index.id as f64) / (lanes - 1.0),
            ),
        ]
    }

    fn reward(&self, config: &ScenarioConfig<TwoWayKeys>, rewards: &Rewards) -> f64 {
        weighted_sum(config, rewards)
    }

    fn terminated(&self, _config: &ScenarioConfig<TwoWayKeys>, world: &World, ego: usize) -> bool {
        world.vehicles[ego].crashed
    }

    fn truncated(
        &self,
        _config: &ScenarioConfig<TwoWayKeys>,
        _world: &World,
        _time: f64,
        steps: u64,
    ) -> bool {
        steps >= MAX_EPISODE_STEPS
    }
}
