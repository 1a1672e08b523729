//! exit-v0 (`envs/exit_env.py`): a highway with an extra lane where an exit curves away.

use std::f64::consts::PI;

use rl_core::Rng;
use rl_core::rand::RngExt;
use serde::{Deserialize, Serialize};

use crate::config::scenario::finite;
use crate::config::{
    ActionConfig, CommonKeys, Feature, KinematicsConfig, ObservationConfig, ScenarioConfig,
    ScenarioKeys,
};
use crate::geometry::Lanes;
use crate::lanes::{DEFAULT_WIDTH, Lane, LaneSides};
use crate::network::{LaneId, RoadNetwork};
use crate::observation::lmap;
use crate::vehicle::{SPAWN_GAP, SPAWN_JITTER, SPAWN_LANE_DECAY, Vehicle, clip};
use crate::world::World;

use super::env::{Rewards, Scenario, weighted_sum};
use super::roundabout::MAX_DURATION;
use super::straight_road_network;

/// Lanes of exit-v0's highway (its `lanes_count`).
pub const DEFAULT_LANES: usize = 6;
/// Length of the road \[m\] (`_create_road`'s default).
pub const ROAD_LENGTH: f64 = 1000.0;
/// Where the exit lane begins \[m\].
pub const EXIT_POSITION: f64 = 400.0;
/// Length of the stretch with the extra lane \[m\].
pub const EXIT_LENGTH: f64 = 100.0;
/// Radius of the exit's curve \[m\].
pub const EXIT_RADIUS: f64 = 150.0;

/// The road of `_create_road(road_length, exit_position, exit_length)` for `lanes` lanes:
/// `0 -> 1`, then `lanes + 1` lanes on `1 -> 2`, then `2 -> 3`, every lane's speed limit
/// `26 - 3.4 * id`, and the forbidden quarter circle `2 -> exit`.
pub fn road(
    lanes: usize,
    road_length: f64,
    exit_position: f64,
    exit_length: f64,
) -> crate::Result<RoadNetwork> {
    let mut net = RoadNetwork::new();
    straight_road_network(&mut net, lanes, 0.0, exit_position, 30.0, ("0", "1"))?;
    straight_road_network(
        &mut net,
        lanes + 1,
        exit_position,
        exit_length,
        30.0,
        ("1", "2"),
    )?;
    straight_road_network(
        &mut net,
        lanes,
        exit_position + exit_length,
        road_length - exit_position - exit_length,
        30.0,
        ("2", "3"),
    )?;
    net.set_speed_limits(|id| 26.0 - 3.4 * id as f64);
    let start = [exit_position + exit_length, lanes as f64 * DEFAULT_WIDTH];
    let center = [start[0] + 0.0, start[1] + EXIT_RADIUS];
    let lane = Lane::circular(
        center,
        EXIT_RADIUS,
        3.0 * PI / 2.0,
        2.0 * PI,
        true,
        LaneSides {
            forbidden: true,
            ..LaneSides::default()
        },
    );
    net.add_lane("2", "exit", lane)?;
    Ok(net)
}

/// exit-v0's own config keys and their defaults: `HighwayEnv.default_config`'s, updated by
/// `ExitEnv.default_config`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ExitKeys {
    /// Lanes of the highway (default 6; the exit stretch has one more).
    #[serde(deserialize_with = "crate::config::read::whole")]
    pub lanes_count: usize,
    /// Traffic vehicles (default 20).
    #[serde(deserialize_with = "crate::config::read::whole")]
    pub vehicles_count: usize,
    /// Controlled vehicles; only 1 is supported.
    #[serde(deserialize_with = "crate::config::read::whole")]
    pub controlled_vehicles: usize,
    /// Read by no part of exit-v0 (default null); kept for compatibility.
    #[serde(deserialize_with = "crate::config::read::whole_or_null")]
    pub initial_lane_id: Option<usize>,
    /// Episode duration before truncation \[s\] (default 18).
    pub duration: f64,
    /// Spacing factor in front of the ego at reset (default 2).
    pub ego_spacing: f64,
    /// Traffic density; the spawn spacing is its inverse (default 1.5).
    pub vehicles_density: f64,
    /// Reward weight of a collision (default 0).
    pub collision_reward: f64,
    /// Reward weight of the target lane id (default 0).
    pub right_lane_reward: f64,
    /// Reward weight of the speed mapped from `reward_speed_range`, clipped (default 0.1).
    pub high_speed_reward: f64,
    /// Read by no reward term (default 0); kept for compatibility.
    pub lane_change_reward: f64,
    /// Speeds mapped to 0 and 1 by the speed term \[m/s\] (default [20, 30]).
    pub reward_speed_range: [f64; 2],
    /// Map the reward from `[collision_reward, goal_reward]` to [0, 1] and clip (default true).
    pub normalize_reward: bool,
    /// Read by no episode end of exit-v0 (default false); kept for compatibility.
    pub offroad_terminal: bool,
    /// Reward weight of reaching the exit (default 1).
    pub goal_reward: f64,
}

impl Default for ExitKeys {
    fn default() -> Self {
        ExitKeys {
            lanes_count: DEFAULT_LANES,
            vehicles_count: 20,
            controlled_vehicles: 1,
            initial_lane_id: None,
            duration: 18.0,
            ego_spacing: 2.0,
            vehicles_density: 1.5,
            collision_reward: 0.0,
            right_lane_reward: 0.0,
            high_speed_reward: 0.1,
            lane_change_reward: 0.0,
            reward_speed_range: [20.0, 30.0],
            normalize_reward: true,
            offroad_terminal: false,
            goal_reward: 1.0,
        }
    }
}

/// The most lanes and traffic vehicles an exit-v0 config may ask for.
pub const MAX_LANES: usize = 64;
/// See [`MAX_LANES`].
pub const MAX_VEHICLES: usize = 1000;

impl ScenarioKeys for ExitKeys {
    fn reward_weight(&self, name: &str) -> f64 {
        crate::config::scenario::reward_weights!(
            self,
            name,
            f64: [
                duration, ego_spacing, vehicles_density, collision_reward, right_lane_reward,
                high_speed_reward, lane_change_reward, goal_reward
            ],
            whole: [lanes_count, vehicles_count, controlled_vehicles],
            optional: [initial_lane_id]
        )
    }

    fn max_vehicles(&self, _common: &CommonKeys) -> usize {
        self.vehicles_count + 1
    }

    fn validate(&self) -> crate::Result<()> {
        let err = |key: &str, message: String| Err(crate::Error::config(key, message));
        if !(1..=MAX_LANES).contains(&self.lanes_count) {
            return err("lanes_count", format!("allowed: 1 to {MAX_LANES}"));
        }
        if self.vehicles_count > MAX_VEHICLES {
            return err("vehicles_count", format!("allowed: 0 to {MAX_VEHICLES}"));
        }
        if self.controlled_vehicles != 1 {
            return err(
                "controlled_vehicles",
                "only 1 controlled vehicle is supported".into(),
            );
        }
        for (key, value) in [
            ("collision_reward", self.collision_reward),
            ("right_lane_reward", self.right_lane_reward),
            ("high_speed_reward", self.high_speed_reward),
            ("lane_change_reward", self.lane_change_reward),
            ("goal_reward", self.goal_reward),
        ] {
            finite(key, value)?;
        }
        for (key, value) in [
            ("ego_spacing", self.ego_spacing),
            ("vehicles_density", self.vehicles_density),
        ] {
            if !(value > 0.0 && value.is_finite()) {
                return err(key, "must be a positive number".into());
            }
        }
        let [lo, hi] = self.reward_speed_range;
        if !(lo.is_finite() && hi.is_finite() && lo < hi) {
            return err(
                "reward_speed_range",
                "must be [min, max] with min < max".into(),
            );
        }
        if !(self.duration > 0.0 && self.duration <= MAX_DURATION) {
            return err(
                "duration",
                format!("must be a positive number of seconds up to {MAX_DURATION}"),
            );
        }
        if self.normalize_reward && self.collision_reward == self.goal_reward {
            return err(
                "collision_reward",
                "must differ from goal_reward when normalize_reward is true".into(),
            );
        }
        Ok(())
    }
}

/// The ego's speed at reset \[m/s\] (`ExitEnv._create_vehicles`).
const EGO_SPEED: f64 = 25.0;

/// exit-v0 and exit-v1, which searches connected lanes for neighbours.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Exit {
    /// `exit-v0`.
    V0,
    /// `exit-v1` (`ConnectedLaneExitEnv`).
    V1,
}

/// `Vehicle.create_random` on lane `lane` of a world with a given speed: past the
/// furthest vehicle along that lane by `spacing (12 + speed) exp(-5/40 lanes) U(0.9, 1.1)`
/// (three such gaps from the lane's start on an empty road), where `lanes` counts the
/// lanes of its road. The vehicle's position, heading and speed.
fn random_placement(
    world: &World,
    lane: LaneId,
    speed: f64,
    spacing: f64,
    rng: &mut Rng,
) -> ([f64; 2], f64, f64) {
    let net = &world.network;
    let l = net.lane_at(lane);
    let lanes = net.lanes(lane.from, lane.to).len();
    let default_spacing = SPAWN_GAP[0] + SPAWN_GAP[1] * speed;
    let offset = spacing * default_spacing * (SPAWN_LANE_DECAY * lanes as f64).exp();
    let furthest = world
        .vehicles
        .iter()
        .map(|v| l.local_coordinates(v.position).0)
        .reduce(f64::max);
    let mut x0 = furthest.unwrap_or(3.0 * offset);
    x0 += offset * rng.random_range(SPAWN_JITTER[0]..SPAWN_JITTER[1]);
    (l.position(x0, 0.0), l.heading_at(x0), speed)
}

impl Scenario for Exit {
    type Keys = ExitKeys;

    fn id(&self) -> &'static str {
        match self {
            Exit::V0 => "exit-v0",
            Exit::V1 => "exit-v1",
        }
    }

    fn default_config(&self) -> ScenarioConfig<ExitKeys> {
        let defaults = ScenarioConfig::<ExitKeys>::default();
        ScenarioConfig {
            observation: ObservationConfig::ExitObservation(KinematicsConfig {
                vehicles_count: 15,
                features: vec![
                    Feature::Presence,
                    Feature::X,
                    Feature::Y,
                    Feature::Vx,
                    Feature::Vy,
                    Feature::CosH,
                    Feature::SinH,
                ],
                clip: false,
                ..KinematicsConfig::default()
            }),
            action: ActionConfig {
                target_speeds: vec![18.0, 24.0, 30.0],
                ..defaults.action
            },
            common: CommonKeys {
                simulation_frequency: 5,
                scaling: 5.0,
                neighbour_vehicles_connected_lanes: *self == Exit::V1,
                ..defaults.common
            },
            keys: defaults.keys,
        }
    }

    fn empty_world(&self, config: &ScenarioConfig<ExitKeys>) -> World {
        let network = road(
            config.keys.lanes_count,
            ROAD_LENGTH,
            EXIT_POSITION,
            EXIT_LENGTH,
        )
        .expect("exit-v0's road is well formed for a checked lanes_count");
        World::new(
            network,
            Vec::new(),
            Vec::new(),
            config.common.neighbour_vehicles_connected_lanes,
        )
    }

    /// The ego placed by `create_random` on `0 -> 1` lane 0 at 25 m/s; then the traffic,
    /// each on a lane of `0 -> 1` drawn with probability proportional to its id (never lane
    /// 0), at its lane's speed limit, placed past the furthest vehicle, routed to `3`, not
    /// changing lanes (`ExitEnv._create_vehicles`).
    fn create(&self, config: &ScenarioConfig<ExitKeys>, rng: &mut Rng) -> (World, usize) {
        let mut world = self.empty_world(config);
        let k = &config.keys;
        let net = &world.network;
        let (n0, n1, n3) = (
            net.node("0").expect("a node of exit-v0's road"),
            net.node("1").expect("a node of exit-v0's road"),
            net.node("3").expect("a node of exit-v0's road"),
        );
        let lane = |id| LaneId {
            from: n0,
            to: n1,
            id,
        };
        let (position, heading, speed) =
            random_placement(&world, lane(0), EGO_SPEED, k.ego_spacing, rng);
        let ego = Vehicle::new_mdp(
            &world.network,
            position,
            heading,
            speed,
            &config.action.target_speeds,
        );
        world.vehicles.push(ego);
        let total: usize = (0..k.lanes_count).sum();
        for _ in 0..k.vehicles_count {
            // numpy's choice with p = id / sum(ids): the first lane whose cumulative weight
            // passes a uniform draw.
            let u: f64 = rng.random();
            let mut cumulative = 0.0;
            let mut id = k.lanes_count - 1;
            for candidate in 0..k.lanes_count {
                cumulative += candidate as f64 / total.max(1) as f64;
                if u < cumulative {
                    id = candidate;
                    break;
                }
            }
            let limit = world.network.lane_at(lane(id)).sides.speed_limit;
            let spacing = 1.0 / k.vehicles_density;
            let (position, heading, speed) =
                random_placement(&world, lane(id), limit, spacing, rng);
            let mut v = Vehicle::new_idm(&world.network, position, heading, speed);
            v.enable_lane_change = false;
            world.vehicles.push(v);
            let i = world.vehicles.len() - 1;
            world.plan_route_to(i, n3);
        }
        (world, 0)
    }

    fn rewards(
        &self,
        config: &ScenarioConfig<ExitKeys>,
        world: &World,
        ego: usize,
        _action: Option<usize>,
    ) -> Rewards {
        let v = &world.vehicles[ego];
        let scaled = lmap(v.speed, config.keys.reward_speed_range, [0.0, 1.0]);
        let success = self.success(config, world, ego).unwrap_or(false);
        vec![
            ("collision_reward", f64::from(u8::from(v.crashed))),
            ("goal_reward", f64::from(u8::from(success))),
            ("high_speed_reward", clip(scaled, 0.0, 1.0)),
            ("right_lane_reward", v.target_lane_index.id as f64),
        ]
    }

    /// Whether the ego targets the extra lane of `1 -> 2` or the exit itself
    /// (`_is_success`).
    fn success(
        &self,
        config: &ScenarioConfig<ExitKeys>,
        world: &World,
        ego: usize,
    ) -> Option<bool> {
        let net = &world.network;
        let target = world.vehicles[ego].target_lane_index;
        let is = |from: &str, to: &str, id: usize| {
            net.node(from).zip(net.node(to)) == Some((target.from, target.to)) && target.id == id
        };
        Some(is("1", "2", config.keys.lanes_count) || is("2", "exit", 0))
    }

    fn reward(&self, config: &ScenarioConfig<ExitKeys>, rewards: &Rewards) -> f64 {
        let k = &config.keys;
        let mut reward = weighted_sum(config, rewards);
        if k.normalize_reward {
            reward = lmap(reward, [k.collision_reward, k.goal_reward], [0.0, 1.0]);
            reward = clip(reward, 0.0, 1.0);
        }
        reward
    }

    fn terminated(&self, _config: &ScenarioConfig<ExitKeys>, world: &World, ego: usize) -> bool {
        world.vehicles[ego].crashed
    }

    fn truncated(
        &self,
        config: &ScenarioConfig<ExitKeys>,
        _world: &World,
        time: f64,
        _steps: u64,
    ) -> bool {
        time >= config.keys.duration
    }
}
