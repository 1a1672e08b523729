//! u-turn-v0 (`envs/u_turn_env.py`): two lanes, a counter-clockwise half circle, and two
//! lanes back.

use rand_distr::StandardNormal;
use rl_core::Rng;
use rl_core::rand::RngExt;
use serde::{Deserialize, Serialize};

use crate::behavior::DELTA_RANGE;
use crate::config::scenario::finite;
use crate::config::{
    ActionConfig, CommonKeys, ObservationConfig, ScenarioConfig, ScenarioKeys,
    TimeToCollisionConfig,
};
use crate::geometry::Lanes;
use crate::lanes::{DEFAULT_WIDTH, Lane};
use crate::network::{LaneId, RoadNetwork};
use crate::observation::lmap;
use crate::vehicle::{Vehicle, clip};
use crate::world::World;

use super::env::{Rewards, Scenario, term, weighted_sum};
use super::roundabout::MAX_DURATION;
use super::{C, CL, N, S, deg2rad, idm_on_lane, lines};

/// Length of the straight parts \[m\] (`_make_road`'s default).
pub const LENGTH: f64 = 128.0;
/// Radius of the inner lane of the turn \[m\].
pub const RADIUS: f64 = 20.0;

/// The road of `_make_road(length)`: `a -> b` (lower, left to right), the turn `b -> c`,
/// and `c -> d` (upper, right to left).
pub fn road(length: f64) -> crate::Result<RoadNetwork> {
    let mut net = RoadNetwork::new();
    net.add_lane(
        "c",
        "d",
        Lane::straight([length, DEFAULT_WIDTH], [0.0, DEFAULT_WIDTH], lines(CL, S)),
    )?;
    net.add_lane(
        "c",
        "d",
        Lane::straight([length, 0.0], [0.0, 0.0], lines(N, CL)),
    )?;
    let center = [length, DEFAULT_WIDTH + 20.0];
    let alpha = 0.0;
    let radii = [RADIUS, RADIUS + DEFAULT_WIDTH];
    let line = [lines(C, S), lines(N, C)];
    for lane in 0..2 {
        net.add_lane(
            "b",
            "c",
            Lane::circular(
                center,
                radii[lane],
                deg2rad(90.0 - alpha),
                deg2rad(-90.0 + alpha),
                false,
                line[lane].clone(),
            ),
        )?;
    }
    let offset = 2.0 * RADIUS;
    let y0 = (2.0 * DEFAULT_WIDTH + offset) - DEFAULT_WIDTH;
    net.add_lane(
        "a",
        "b",
        Lane::straight([0.0, y0], [length, y0], lines(CL, S)),
    )?;
    let y1 = 2.0 * DEFAULT_WIDTH + offset;
    net.add_lane(
        "a",
        "b",
        Lane::straight([0.0, y1], [length, y1], lines(N, CL)),
    )?;
    Ok(net)
}

/// u-turn-v0's own config keys and their defaults (`UTurnEnv.default_config`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct UTurnKeys {
    /// Episode duration before truncation \[s\] (default 10).
    pub duration: f64,
    /// Reward weight of a collision (default -1).
    pub collision_reward: f64,
    /// Reward weight of the lane id over the road's last (default 0.1).
    pub left_lane_reward: f64,
    /// Reward weight of the speed mapped from `reward_speed_range`, clipped (default 0.4).
    pub high_speed_reward: f64,
    /// Speeds mapped to 0 and 1 by the speed term \[m/s\] (default [8, 24]).
    pub reward_speed_range: [f64; 2],
    /// Map the reward from `[collision_reward, high_speed_reward + left_lane_reward]` to
    /// [0, 1] (default true).
    pub normalize_reward: bool,
    /// Read by no episode end in the reference (default false); kept for compatibility.
    pub offroad_terminal: bool,
}

impl Default for UTurnKeys {
    fn default() -> Self {
        UTurnKeys {
            duration: 10.0,
            collision_reward: -1.0,
            left_lane_reward: 0.1,
            high_speed_reward: 0.4,
            reward_speed_range: [8.0, 24.0],
            normalize_reward: true,
            offroad_terminal: false,
        }
    }
}

impl ScenarioKeys for UTurnKeys {
    fn reward_weight(&self, name: &str) -> f64 {
        crate::config::scenario::reward_weights!(
            self,
            name,
            f64: [
                duration, collision_reward, left_lane_reward, high_speed_reward
            ],
            whole: [],
            optional: []
        )
    }

    fn validate(&self) -> crate::Result<()> {
        for (key, value) in [
            ("collision_reward", self.collision_reward),
            ("left_lane_reward", self.left_lane_reward),
            ("high_speed_reward", self.high_speed_reward),
        ] {
            finite(key, value)?;
        }
        let [lo, hi] = self.reward_speed_range;
        if !(lo.is_finite() && hi.is_finite() && lo < hi) {
            return Err(crate::Error::config(
                "reward_speed_range",
                "must be [min, max] with min < max",
            ));
        }
        if !(self.duration > 0.0 && self.duration <= MAX_DURATION) {
            return Err(crate::Error::config(
                "duration",
                format!("must be a positive number of seconds up to {MAX_DURATION}"),
            ));
        }
        if self.normalize_reward
            && self.collision_reward == self.high_speed_reward + self.left_lane_reward
        {
            return Err(crate::Error::config(
                "collision_reward",
                "must differ from high_speed_reward + left_lane_reward when normalize_reward \
                 is true",
            ));
        }
        Ok(())
    }
}

/// The traffic of `_make_vehicles`: lane, mean distance along it and mean speed, each
/// with a normal deviation of 2 m and 2 m/s; only the first has a randomised IDM exponent.
const TRAFFIC: [(&str, &str, usize, f64, f64); 6] = [
    ("a", "b", 0, 25.0, 13.5),
    ("a", "b", 1, 56.0, 14.5),
    ("b", "c", 1, 0.5, 4.5),
    ("b", "c", 0, 17.5, 5.5),
    ("c", "d", 0, 1.0, 3.5),
    ("c", "d", 1, 30.0, 5.5),
];

/// u-turn-v0 and u-turn-v1, which searches connected lanes for neighbours.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum UTurn {
    /// `u-turn-v0`.
    V0,
    /// `u-turn-v1` (`ConnectedLaneUTurnEnv`).
    V1,
}

impl Scenario for UTurn {
    type Keys = UTurnKeys;

    fn id(&self) -> &'static str {
        match self {
            UTurn::V0 => "u-turn-v0",
            UTurn::V1 => "u-turn-v1",
        }
    }

    fn default_config(&self) -> ScenarioConfig<UTurnKeys> {
        let defaults = ScenarioConfig::<UTurnKeys>::default();
        ScenarioConfig {
            observation: ObservationConfig::TimeToCollision(TimeToCollisionConfig {
                horizon: 16.0,
            }),
            action: ActionConfig {
                target_speeds: vec![8.0, 16.0, 24.0],
                ..defaults.action
            },
            common: CommonKeys {
                screen_width: 789,
                screen_height: 289,
                neighbour_vehicles_connected_lanes: *self == UTurn::V1,
                ..defaults.common
            },
            keys: defaults.keys,
        }
    }

    fn empty_world(&self, config: &ScenarioConfig<UTurnKeys>) -> World {
        World::new(
            road(LENGTH).expect("u-turn-v0's road is well formed"),
            Vec::new(),
            Vec::new(),
            config.common.neighbour_vehicles_connected_lanes,
        )
    }

    /// The ego at the start of `a -> b` lane 0 at 16 m/s, routed to `d`, and six vehicles
    /// slowing down through the turn, each routed to `d` (`UTurnEnv._make_vehicles`).
    fn create(&self, config: &ScenarioConfig<UTurnKeys>, rng: &mut Rng) -> (World, usize) {
        let mut world = self.empty_world(config);
        let net = &world.network;
        let node = |name: &str| net.node(name).expect("a node of u-turn-v0's road");
        let d = node("d");
        let start = net.lane_at(LaneId {
            from: node("a"),
            to: node("b"),
            id: 0,
        });
        let ego = Vehicle::new_mdp(
            net,
            start.position(0.0, 0.0),
            0.0,
            16.0,
            &config.action.target_speeds,
        );
        let lanes = TRAFFIC.map(|(from, to, id, _, _)| LaneId {
            from: node(from),
            to: node(to),
            id,
        });
        world.vehicles.push(ego);
        world.plan_route_to(0, d);
        let normal = |rng: &mut Rng| -> f64 { rng.sample(StandardNormal) };
        for (k, (lane, (_, _, _, s, speed))) in lanes.into_iter().zip(TRAFFIC).enumerate() {
            let longitudinal = s + normal(rng) * 2.0;
            let speed = speed + normal(rng) * 2.0;
            world
                .vehicles
                .push(idm_on_lane(&world.network, lane, longitudinal, speed));
            let i = world.vehicles.len() - 1;
            world.plan_route_to(i, d);
            if k == 0 {
                world.vehicles[i].delta = rng.random_range(DELTA_RANGE[0]..DELTA_RANGE[1]);
            }
        }
        (world, 0)
    }

    fn rewards(
        &self,
        config: &ScenarioConfig<UTurnKeys>,
        world: &World,
        ego: usize,
        _action: Option<usize>,
    ) -> Rewards {
        let v = &world.vehicles[ego];
        let lanes = world.network.all_side_lanes(v.lane_index).len();
        let scaled = lmap(v.speed, config.keys.reward_speed_range, [0.0, 1.0]);
        vec![
            ("collision_reward", f64::from(u8::from(v.crashed))),
            (
                "left_lane_reward",
                v.lane_index.id as f64 / lanes.saturating_sub(1).max(1) as f64,
            ),
            ("high_speed_reward", clip(scaled, 0.0, 1.0)),
            (
                "on_road_reward",
                f64::from(u8::from(v.on_road(&world.network))),
            ),
        ]
    }

    fn reward(&self, config: &ScenarioConfig<UTurnKeys>, rewards: &Rewards) -> f64 {
        let k = &config.keys;
        let mut reward = weighted_sum(config, rewards);
        if k.normalize_reward {
            reward = lmap(
                reward,
                [k.collision_reward, k.high_speed_reward + k.left_lane_reward],
                [0.0, 1.0],
            );
        }
        reward * term(rewards, "on_road_reward")
    }

    fn terminated(&self, _config: &ScenarioConfig<UTurnKeys>, world: &World, ego: usize) -> bool {
        world.vehicles[ego].crashed
    }

    fn truncated(
        &self,
        config: &ScenarioConfig<UTurnKeys>,
        _world: &World,
        time: f64,
        _steps: u64,
    ) -> bool {
        time >= config.keys.duration
    }
}
