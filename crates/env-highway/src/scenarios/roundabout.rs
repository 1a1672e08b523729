//! roundabout-v0 and roundabout-generic-v0 (`envs/roundabout_env.py`): a ring of circular
//! lanes with four entries and four exits, each a straight road and a sine into or out of
//! the ring. Nodes: (s)outh, (e)ast, (n)orth, (w)est, each with an (e)ntry and an e(x)it,
//! and their (r)oad and (s)ine ends.

use std::f64::consts::PI;

use rand_distr::StandardNormal;
use rl_core::Rng;
use rl_core::rand::RngExt;
use serde::{Deserialize, Serialize};

use crate::behavior::DELTA_RANGE;
use crate::config::scenario::finite;
use crate::config::{
    ActionConfig, CommonKeys, Feature, KinematicsConfig, ObservationConfig, ScenarioConfig,
    ScenarioKeys,
};
use crate::geometry::Lanes;
use crate::lanes::Lane;
use crate::network::{LaneId, RoadNetwork};
use crate::observation::lmap;
use crate::vehicle::{DEFAULT_TARGET_SPEEDS, Vehicle};
use crate::world::World;

use super::env::{Rewards, Scenario, term, weighted_sum};
use super::{C, N, S, deg2rad, idm_on_lane, lines};

/// Radius of the inner ring lane \[m\] (roundabout-v0).
pub const RADIUS: f64 = 20.0;
/// Half the angle each entry or exit takes of the ring \[deg\].
pub const ALPHA: f64 = 24.0;
/// The ring's nodes in order, back to the first.
const NODES: [&str; 9] = ["se", "ex", "ee", "nx", "ne", "wx", "we", "sx", "se"];

/// The phases \[deg\] of the ring's eight arcs, from node `i` to node `i + 1`.
fn arcs() -> [(f64, f64); 8] {
    let a = ALPHA;
    [
        (90.0 - a, a),
        (a, -a),
        (-a, -90.0 + a),
        (-90.0 + a, -90.0 - a),
        (-90.0 - a, -180.0 + a),
        (-180.0 + a, -180.0 - a),
        (180.0 - a, 90.0 + a),
        (90.0 + a, 90.0 - a),
    ]
}

/// roundabout-v0's road (`RoundaboutEnv._make_road`): two ring lanes of radius 20 and 24,
/// and the access roads of 170 m with sines of 85 m swing 5 m.
pub fn road() -> crate::Result<RoadNetwork> {
    let center = [0.0, 0.0];
    let mut net = RoadNetwork::new();
    let radii = [RADIUS, RADIUS + 4.0];
    let line = [lines(C, S), lines(N, C)];
    for lane in 0..2 {
        for (i, (start, end)) in arcs().into_iter().enumerate() {
            net.add_lane(
                NODES[i],
                NODES[i + 1],
                Lane::circular(
                    center,
                    radii[lane],
                    deg2rad(start),
                    deg2rad(end),
                    false,
                    line[lane].clone(),
                ),
            )?;
        }
    }
    let access = 170.0;
    let dev = 85.0;
    let a = 5.0;
    let delta_st = 0.2 * dev;
    let delta_en = dev - delta_st;
    let w = 2.0 * PI / dev;
    let (sc, cc, nc) = (lines(S, C), lines(C, C), lines(N, C));
    let mut add = |from: &str, to: &str, lane: Lane| net.add_lane(from, to, lane).map(drop);
    add(
        "ser",
        "ses",
        Lane::straight([2.0, access], [2.0, dev / 2.0], sc.clone()),
    )?;
    add(
        "ses",
        "se",
        Lane::sine(
            [2.0 + a, dev / 2.0],
            [2.0 + a, dev / 2.0 - delta_st],
            a,
            w,
            -PI / 2.0,
            cc.clone(),
        ),
    )?;
    add(
        "sx",
        "sxs",
        Lane::sine(
            [-2.0 - a, -dev / 2.0 + delta_en],
            [-2.0 - a, dev / 2.0],
            a,
            w,
            -PI / 2.0 + w * delta_en,
            cc.clone(),
        ),
    )?;
    add(
        "sxs",
        "sxr",
        Lane::straight([-2.0, dev / 2.0], [-2.0, access], nc.clone()),
    )?;

    add(
        "eer",
        "ees",
        Lane::straight([access, -2.0], [dev / 2.0, -2.0], sc.clone()),
    )?;
    add(
        "ees",
        "ee",
        Lane::sine(
            [dev / 2.0, -2.0 - a],
            [dev / 2.0 - delta_st, -2.0 - a],
            a,
            w,
            -PI / 2.0,
            cc.clone(),
        ),
    )?;
    add(
        "ex",
        "exs",
        Lane::sine(
            [-dev / 2.0 + delta_en, 2.0 + a],
            [dev / 2.0, 2.0 + a],
            a,
            w,
            -PI / 2.0 + w * delta_en,
            cc.clone(),
        ),
    )?;
    add(
        "exs",
        "exr",
        Lane::straight([dev / 2.0, 2.0], [access, 2.0], nc.clone()),
    )?;

    add(
        "ner",
        "nes",
        Lane::straight([-2.0, -access], [-2.0, -dev / 2.0], sc.clone()),
    )?;
    add(
        "nes",
        "ne",
        Lane::sine(
            [-2.0 - a, -dev / 2.0],
            [-2.0 - a, -dev / 2.0 + delta_st],
            a,
            w,
            -PI / 2.0,
            cc.clone(),
        ),
    )?;
    add(
        "nx",
        "nxs",
        Lane::sine(
            [2.0 + a, dev / 2.0 - delta_en],
            [2.0 + a, -dev / 2.0],
            a,
            w,
            -PI / 2.0 + w * delta_en,
            cc.clone(),
        ),
    )?;
    add(
        "nxs",
        "nxr",
        Lane::straight([2.0, -dev / 2.0], [2.0, -access], nc.clone()),
    )?;

    add(
        "wer",
        "wes",
        Lane::straight([-access, 2.0], [-dev / 2.0, 2.0], sc),
    )?;
    add(
        "wes",
        "we",
        Lane::sine(
            [-dev / 2.0, 2.0 + a],
            [-dev / 2.0 + delta_st, 2.0 + a],
            a,
            w,
            -PI / 2.0,
            cc.clone(),
        ),
    )?;
    add(
        "wx",
        "wxs",
        Lane::sine(
            [dev / 2.0 - delta_en, -2.0 - a],
            [-dev / 2.0, -2.0 - a],
            a,
            w,
            -PI / 2.0 + w * delta_en,
            cc,
        ),
    )?;
    add(
        "wxs",
        "wxr",
        Lane::straight([-dev / 2.0, -2.0], [-access, -2.0], nc),
    )?;
    Ok(net)
}

/// The most ring lanes roundabout-generic-v0 takes (`roundabout_lanes`).
pub const MAX_LANES: usize = 16;
/// The largest ring radius it takes (`roundabout_radius`) \[m\].
pub const MAX_RADIUS: f64 = 10_000.0;

/// roundabout-generic-v0's road (`RoundaboutGenericEnv._make_road`): `lanes` ring lanes
/// from `radius`, 4 m apart, and access roads whose sines meet the outer ring exactly,
/// longer for a large ring.
pub fn generic_road(radius: f64, lanes: usize) -> crate::Result<RoadNetwork> {
    if !(1..=MAX_LANES).contains(&lanes) {
        return Err(crate::Error::config(
            "roundabout_lanes",
            format!("must be 1 to {MAX_LANES}, got {lanes}"),
        ));
    }
    if !(radius > 0.0 && radius <= MAX_RADIUS) {
        return Err(crate::Error::config(
            "roundabout_radius",
            format!("must be > 0 and at most {MAX_RADIUS}, got {radius}"),
        ));
    }
    let center = [0.0, 0.0];
    let mut net = RoadNetwork::new();
    let radii: Vec<f64> = (0..lanes).map(|i| radius + (4 * i) as f64).collect();
    for (lane, &r) in radii.iter().enumerate() {
        let sides = if lanes == 1 {
            lines(C, C)
        } else if lane == 0 {
            lines(C, S)
        } else if lane == lanes - 1 {
            lines(N, C)
        } else {
            lines(N, S)
        };
        for (i, (start, end)) in arcs().into_iter().enumerate() {
            net.add_lane(
                NODES[i],
                NODES[i + 1],
                Lane::circular(
                    center,
                    r,
                    deg2rad(start),
                    deg2rad(end),
                    false,
                    sides.clone(),
                ),
            )?;
        }
    }
    let outer = radii[lanes - 1];
    let pt = |deg: f64| {
        let rad = deg2rad(deg);
        [outer * rad.cos(), outer * rad.sin()]
    };
    let a = ALPHA;
    let (p_se, p_ex, p_ee, p_nx) = (pt(90.0 - a), pt(a), pt(-a), pt(-90.0 + a));
    let (p_ne, p_wx, p_we, p_sx) = (pt(-90.0 - a), pt(-180.0 + a), pt(180.0 - a), pt(90.0 + a));
    let dev = f64::max(100.0, 2.0 * outer + 40.0);
    let access = dev + 40.0;
    let (sc, cc, nc) = (lines(S, C), lines(C, C), lines(N, C));
    let h = -PI / 2.0;
    let mut add = |from: &str, to: &str, lane: Lane| net.add_lane(from, to, lane).map(drop);

    // South entry and exit.
    let (dy, a) = (dev / 2.0 - p_se[1], (p_se[0] - 2.0) / 2.0);
    add(
        "ser",
        "ses",
        Lane::straight([2.0, access], [2.0, dev / 2.0], sc.clone()),
    )?;
    add(
        "ses",
        "se",
        Lane::sine(
            [2.0 + a, dev / 2.0],
            [2.0 + a, p_se[1]],
            a,
            PI / dy,
            h,
            cc.clone(),
        ),
    )?;
    let (dy, a) = (dev / 2.0 - p_sx[1], (p_sx[0] + 2.0) / 2.0);
    add(
        "sx",
        "sxs",
        Lane::sine(
            [p_sx[0] - a, p_sx[1]],
            [p_sx[0] - a, dev / 2.0],
            a,
            PI / dy,
            h,
            cc.clone(),
        ),
    )?;
    add(
        "sxs",
        "sxr",
        Lane::straight([-2.0, dev / 2.0], [-2.0, access], nc.clone()),
    )?;

    // East.
    let (dx, a) = (dev / 2.0 - p_ee[0], (-2.0 - p_ee[1]) / 2.0);
    add(
        "eer",
        "ees",
        Lane::straight([access, -2.0], [dev / 2.0, -2.0], sc.clone()),
    )?;
    add(
        "ees",
        "ee",
        Lane::sine(
            [dev / 2.0, -2.0 - a],
            [p_ee[0], -2.0 - a],
            a,
            PI / dx,
            h,
            cc.clone(),
        ),
    )?;
    let (dx, a) = (dev / 2.0 - p_ex[0], (2.0 - p_ex[1]) / 2.0);
    add(
        "ex",
        "exs",
        Lane::sine(
            [p_ex[0], p_ex[1] + a],
            [dev / 2.0, p_ex[1] + a],
            a,
            PI / dx,
            h,
            cc.clone(),
        ),
    )?;
    add(
        "exs",
        "exr",
        Lane::straight([dev / 2.0, 2.0], [access, 2.0], nc.clone()),
    )?;

    // North.
    let (dy, a) = (p_ne[1] - (-dev / 2.0), (-2.0 - p_ne[0]) / 2.0);
    add(
        "ner",
        "nes",
        Lane::straight([-2.0, -access], [-2.0, -dev / 2.0], sc.clone()),
    )?;
    add(
        "nes",
        "ne",
        Lane::sine(
            [-2.0 - a, -dev / 2.0],
            [-2.0 - a, p_ne[1]],
            a,
            PI / dy,
            h,
            cc.clone(),
        ),
    )?;
    let (dy, a) = (p_nx[1] - (-dev / 2.0), (2.0 - p_nx[0]) / 2.0);
    add(
        "nx",
        "nxs",
        Lane::sine(
            [p_nx[0] + a, p_nx[1]],
            [p_nx[0] + a, -dev / 2.0],
            a,
            PI / dy,
            h,
            cc.clone(),
        ),
    )?;
    add(
        "nxs",
        "nxr",
        Lane::straight([2.0, -dev / 2.0], [2.0, -access], nc.clone()),
    )?;

    // West.
    let (dx, a) = (p_we[0] - (-dev / 2.0), (p_we[1] - 2.0) / 2.0);
    add(
        "wer",
        "wes",
        Lane::straight([-access, 2.0], [-dev / 2.0, 2.0], sc),
    )?;
    add(
        "wes",
        "we",
        Lane::sine(
            [-dev / 2.0, 2.0 + a],
            [p_we[0], 2.0 + a],
            a,
            PI / dx,
            h,
            cc.clone(),
        ),
    )?;
    let (dx, a) = (p_wx[0] - (-dev / 2.0), (p_wx[1] + 2.0) / 2.0);
    add(
        "wx",
        "wxs",
        Lane::sine(
            [p_wx[0], p_wx[1] - a],
            [-dev / 2.0, p_wx[1] - a],
            a,
            PI / dx,
            h,
            cc,
        ),
    )?;
    add(
        "wxs",
        "wxr",
        Lane::straight([-dev / 2.0, -2.0], [-access, -2.0], nc),
    )?;
    Ok(net)
}

/// roundabout-v0's own config keys and their defaults (`RoundaboutEnv.default_config`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RoundaboutKeys {
    /// Where the vehicle entering from the west goes: 0 east (`exr`), 1 south (`sxr`),
    /// 2 north (`nxr`); `null` draws it (default).
    #[serde(deserialize_with = "crate::config::read::whole_or_null")]
    pub incoming_vehicle_destination: Option<usize>,
    /// Reward weight of a collision (default -1).
    pub collision_reward: f64,
    /// Reward weight of the ego's speed index over 2 (default 0.2).
    pub high_speed_reward: f64,
    /// Read by no reward term (default 0); kept for compatibility.
    pub right_lane_reward: f64,
    /// Reward weight of a lane change action, 0 or 2 (default -0.05).
    pub lane_change_reward: f64,
    /// Episode duration before truncation \[s\] (default 11).
    pub duration: f64,
    /// Map the reward from `[collision_reward, high_speed_reward]` to [0, 1] (default true).
    pub normalize_reward: bool,
}

impl Default for RoundaboutKeys {
    fn default() -> Self {
        RoundaboutKeys {
            incoming_vehicle_destination: None,
            collision_reward: -1.0,
            high_speed_reward: 0.2,
            right_lane_reward: 0.0,
            lane_change_reward: -0.05,
            duration: 11.0,
            normalize_reward: true,
        }
    }
}

impl ScenarioKeys for RoundaboutKeys {
    fn reward_weight(&self, name: &str) -> f64 {
        crate::config::scenario::reward_weights!(
            self,
            name,
            f64: [
                collision_reward, high_speed_reward, right_lane_reward, lane_change_reward,
                duration
            ],
            whole: [],
            optional: [incoming_vehicle_destination]
        )
    }

    fn validate(&self) -> crate::Result<()> {
        if self
            .incoming_vehicle_destination
            .is_some_and(|d| d >= DESTINATIONS.len())
        {
            return Err(crate::Error::config(
                "incoming_vehicle_destination",
                "allowed: null (drawn), 0 (east), 1 (south), 2 (north)",
            ));
        }
        for (key, value) in [
            ("collision_reward", self.collision_reward),
            ("high_speed_reward", self.high_speed_reward),
            ("right_lane_reward", self.right_lane_reward),
            ("lane_change_reward", self.lane_change_reward),
        ] {
            finite(key, value)?;
        }
        if !(self.duration > 0.0 && self.duration <= MAX_DURATION) {
            return Err(crate::Error::config(
                "duration",
                format!("must be a positive number of seconds up to {MAX_DURATION}"),
            ));
        }
        if self.normalize_reward && self.collision_reward == self.high_speed_reward {
            return Err(crate::Error::config(
                "collision_reward",
                "must differ from high_speed_reward when normalize_reward is true",
            ));
        }
        Ok(())
    }
}

/// The longest episode a config may ask for \[s\]: a day.
pub const MAX_DURATION: f64 = 86_400.0;
/// The exits the traffic is routed to (`_make_vehicles`' `destinations`).
pub const DESTINATIONS: [&str; 3] = ["exr", "sxr", "nxr"];
/// Standard deviations of the traffic's placement along its lane and of its speed
/// (`position_deviation`, `speed_deviation`) \[m\], \[m/s\].
const DEVIATION: (f64, f64) = (2.0, 2.0);
/// The ego: where on `ser -> ses` it starts, where the lane's heading is taken, its
/// speed and destination.
const EGO: (f64, f64, f64, &str) = (125.0, 140.0, 8.0, "nxs");

/// roundabout-v0 and roundabout-v1, which searches connected lanes for neighbours.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Roundabout {
    /// `roundabout-v0`.
    V0,
    /// `roundabout-v1` (`ConnectedLaneRoundaboutEnv`).
    V1,
}

impl Scenario for Roundabout {
    type Keys = RoundaboutKeys;

    fn id(&self) -> &'static str {
        match self {
            Roundabout::V0 => "roundabout-v0",
            Roundabout::V1 => "roundabout-v1",
        }
    }

    fn default_config(&self) -> ScenarioConfig<RoundaboutKeys> {
        let defaults = ScenarioConfig::<RoundaboutKeys>::default();
        ScenarioConfig {
            observation: ObservationConfig::Kinematics(KinematicsConfig {
                absolute: true,
                features_range: Some(vec![
                    (Feature::X, [-100.0, 100.0]),
                    (Feature::Y, [-100.0, 100.0]),
                    (Feature::Vx, [-15.0, 15.0]),
                    (Feature::Vy, [-15.0, 15.0]),
                ]),
                ..KinematicsConfig::default()
            }),
            action: ActionConfig {
                target_speeds: vec![0.0, 8.0, 16.0],
                ..defaults.action
            },
            common: CommonKeys {
                screen_width: 600,
                screen_height: 600,
                centering_position: [0.5, 0.6],
                neighbour_vehicles_connected_lanes: *self == Roundabout::V1,
                ..defaults.common
            },
            keys: defaults.keys,
        }
    }

    fn empty_world(&self, config: &ScenarioConfig<RoundaboutKeys>) -> World {
        let network = road().expect("roundabout-v0's road is well formed");
        World::new(
            network,
            Vec::new(),
            Vec::new(),
            config.common.neighbour_vehicles_connected_lanes,
        )
    }

    fn create(&self, config: &ScenarioConfig<RoundaboutKeys>, rng: &mut Rng) -> (World, usize) {
        let mut world = self.empty_world(config);
        let net = &world.network;
        let node = |name: &str| net.node(name).expect("a node of roundabout-v0's road");
        let lane = |from, to, id| LaneId {
            from: node(from),
            to: node(to),
            id,
        };
        let (ego_start, ego_destination) = (lane("ser", "ses", 0), node(EGO.3));
        let lanes = [
            lane("we", "sx", 1),
            lane("we", "sx", 0),
            lane("eer", "ees", 0),
        ];
        let destinations = DESTINATIONS.map(node);
        let normal = |rng: &mut Rng| -> f64 { rng.sample(StandardNormal) };
        let (position_deviation, speed_deviation) = DEVIATION;
        let ego_lane = net.lane_at(ego_start);
        let ego = Vehicle::new_mdp(
            net,
            ego_lane.position(EGO.0, 0.0),
            ego_lane.heading_at(EGO.1),
            EGO.2,
            &config.action.target_speeds,
        );
        world.vehicles.push(ego);
        world.plan_route_to(0, ego_destination);
        // The incoming vehicle, then two on the ring, then the one entering from the east.
        let mut place = |world: &mut World, lane: LaneId, s: f64, destination: Option<usize>| {
            let longitudinal = s + normal(rng) * position_deviation;
            let speed = 16.0 + normal(rng) * speed_deviation;
            let v = idm_on_lane(&world.network, lane, longitudinal, speed);
            let destination =
                destination.unwrap_or_else(|| rng.random_range(0..destinations.len()));
            world.vehicles.push(v);
            let k = world.vehicles.len() - 1;
            world.plan_route_to(k, destinations[destination]);
            world.vehicles[k].delta = rng.random_range(DELTA_RANGE[0]..DELTA_RANGE[1]);
        };
        let incoming = config.keys.incoming_vehicle_destination;
        place(&mut world, lanes[0], 5.0, incoming);
        for i in [1.0, -1.0] {
            place(&mut world, lanes[1], 20.0 * i, None);
        }
        place(&mut world, lanes[2], 50.0, None);
        (world, 0)
    }

    fn rewards(
        &self,
        _config: &ScenarioConfig<RoundaboutKeys>,
        world: &World,
        ego: usize,
        action: Option<usize>,
    ) -> Rewards {
        roundabout_rewards(world, ego, action)
    }

    fn reward(&self, config: &ScenarioConfig<RoundaboutKeys>, rewards: &Rewards) -> f64 {
        let k = &config.keys;
        roundabout_reward(
            weighted_sum(config, rewards),
            k.normalize_reward,
            [k.collision_reward, k.high_speed_reward],
            rewards,
        )
    }

    fn terminated(
        &self,
        _config: &ScenarioConfig<RoundaboutKeys>,
        world: &World,
        ego: usize,
    ) -> bool {
        world.vehicles[ego].crashed
    }

    fn truncated(
        &self,
        config: &ScenarioConfig<RoundaboutKeys>,
        _world: &World,
        time: f64,
        _steps: u64,
    ) -> bool {
        time >= config.keys.duration
    }
}

/// roundabout-v0's reward terms (`RoundaboutEnv._rewards`): collision, the speed index over
/// the default speeds' last, a lane change action, on road.
fn roundabout_rewards(world: &World, ego: usize, action: Option<usize>) -> Rewards {
    let v = &world.vehicles[ego];
    vec![
        ("collision_reward", f64::from(u8::from(v.crashed))),
        (
            "high_speed_reward",
            v.speed_index as f64 / (DEFAULT_TARGET_SPEEDS.len() - 1) as f64,
        ),
        (
            "lane_change_reward",
            f64::from(u8::from(matches!(action, Some(0 | 2)))),
        ),
        (
            "on_road_reward",
            f64::from(u8::from(v.on_road(&world.network))),
        ),
    ]
}

/// roundabout-v0's reward (`RoundaboutEnv._reward`): the weighted terms, mapped from
/// `[collision, high speed]` when normalised, times on_road.
fn roundabout_reward(weighted: f64, normalize: bool, from: [f64; 2], rewards: &Rewards) -> f64 {
    let reward = if normalize {
        lmap(weighted, from, [0.0, 1.0])
    } else {
        weighted
    };
    reward * term(rewards, "on_road_reward")
}

/// roundabout-generic-v0's own config keys: roundabout-v0's and the ring's size and
/// traffic (`RoundaboutGenericEnv.default_config`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RoundaboutGenericKeys {
    /// Where every vehicle goes: 0 east, 1 south, 2 north, 3 or more west; `null` draws
    /// each vehicle's (default).
    #[serde(deserialize_with = "crate::config::read::whole_or_null")]
    pub incoming_vehicle_destination: Option<usize>,
    /// See [`RoundaboutKeys`].
    pub collision_reward: f64,
    /// See [`RoundaboutKeys`].
    pub high_speed_reward: f64,
    /// See [`RoundaboutKeys`].
    pub right_lane_reward: f64,
    /// See [`RoundaboutKeys`].
    pub lane_change_reward: f64,
    /// Episode duration before truncation \[s\] (default 17).
    pub duration: f64,
    /// See [`RoundaboutKeys`].
    pub normalize_reward: bool,
    /// Radius of the inner ring lane \[m\] (default 20).
    pub roundabout_radius: f64,
    /// Ring lanes (default 2).
    #[serde(deserialize_with = "crate::config::read::whole")]
    pub roundabout_lanes: usize,
    /// Traffic vehicles, each placed in up to ten tries (default 5).
    #[serde(deserialize_with = "crate::config::read::whole")]
    pub vehicles_count: usize,
}

impl Default for RoundaboutGenericKeys {
    fn default() -> Self {
        let r = RoundaboutKeys::default();
        RoundaboutGenericKeys {
            incoming_vehicle_destination: None,
            collision_reward: r.collision_reward,
            high_speed_reward: r.high_speed_reward,
            right_lane_reward: r.right_lane_reward,
            lane_change_reward: r.lane_change_reward,
            duration: 17.0,
            normalize_reward: r.normalize_reward,
            roundabout_radius: RADIUS,
            roundabout_lanes: 2,
            vehicles_count: 5,
        }
    }
}

/// The most traffic vehicles a roundabout-generic-v0 config may ask for.
pub const MAX_GENERIC_VEHICLES: usize = 1000;

impl ScenarioKeys for RoundaboutGenericKeys {
    fn reward_weight(&self, name: &str) -> f64 {
        crate::config::scenario::reward_weights!(
            self,
            name,
            f64: [
                collision_reward, high_speed_reward, right_lane_reward, lane_change_reward,
                duration, roundabout_radius
            ],
            whole: [roundabout_lanes, vehicles_count],
            optional: [incoming_vehicle_destination]
        )
    }

    fn max_vehicles(&self, _common: &CommonKeys) -> usize {
        self.vehicles_count + 1
    }

    fn validate(&self) -> crate::Result<()> {
        RoundaboutKeys {
            incoming_vehicle_destination: None,
            collision_reward: self.collision_reward,
            high_speed_reward: self.high_speed_reward,
            right_lane_reward: self.right_lane_reward,
            lane_change_reward: self.lane_change_reward,
            duration: self.duration,
            normalize_reward: self.normalize_reward,
        }
        .validate()?;
        generic_road(self.roundabout_radius, self.roundabout_lanes)?;
        if self.vehicles_count > MAX_GENERIC_VEHICLES {
            return Err(crate::Error::config(
                "vehicles_count",
                format!("allowed: 0 to {MAX_GENERIC_VEHICLES}"),
            ));
        }
        Ok(())
    }
}

/// roundabout-generic-v0's exits, the west one too.
pub const GENERIC_DESTINATIONS: [&str; 4] = ["exr", "sxr", "nxr", "wxr"];
/// The roads its traffic is placed on.
const GENERIC_SPAWN_ROADS: [(&str, &str); 7] = [
    ("we", "sx"),
    ("sx", "se"),
    ("ee", "nx"),
    ("nx", "ne"),
    ("eer", "ees"),
    ("ner", "nes"),
    ("wer", "wes"),
];
/// Ten tries for each vehicle, at least 7 m from every vehicle placed before.
const GENERIC_TRIES: usize = 10;
/// See [`GENERIC_TRIES`].
const GENERIC_SAFE_DISTANCE: f64 = 7.0;

/// roundabout-generic-v0 and roundabout-generic-v1, which searches connected lanes for
/// neighbours.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RoundaboutGeneric {
    /// `roundabout-generic-v0`.
    V0,
    /// `roundabout-generic-v1` (`ConnectedLaneRoundaboutGenericEnv`).
    V1,
}

impl Scenario for RoundaboutGeneric {
    type Keys = RoundaboutGenericKeys;

    fn id(&self) -> &'static str {
        match self {
            RoundaboutGeneric::V0 => "roundabout-generic-v0",
            RoundaboutGeneric::V1 => "roundabout-generic-v1",
        }
    }

    fn default_config(&self) -> ScenarioConfig<RoundaboutGenericKeys> {
        let base = Roundabout::V0.default_config();
        ScenarioConfig {
            observation: base.observation,
            action: base.action,
            common: CommonKeys {
                neighbour_vehicles_connected_lanes: *self == RoundaboutGeneric::V1,
                ..base.common
            },
            keys: RoundaboutGenericKeys::default(),
        }
    }

    fn empty_world(&self, config: &ScenarioConfig<RoundaboutGenericKeys>) -> World {
        let k = &config.keys;
        let network = generic_road(k.roundabout_radius, k.roundabout_lanes)
            .expect("roundabout-generic-v0's road is well formed for checked keys");
        World::new(
            network,
            Vec::new(),
            Vec::new(),
            config.common.neighbour_vehicles_connected_lanes,
        )
    }

    /// The ego 2.5 m before the end of `ser -> ses` at 8 m/s, routed to `nxs`; the traffic
    /// at uniform places of a drawn lane of the spawn roads, 7 m from every vehicle so far,
    /// at 14 + N(0, 2) m/s, routed to an exit, with a randomised IDM exponent
    /// (`RoundaboutGenericEnv._make_vehicles`).
    fn create(
        &self,
        config: &ScenarioConfig<RoundaboutGenericKeys>,
        rng: &mut Rng,
    ) -> (World, usize) {
        let mut world = self.empty_world(config);
        let net = &world.network;
        let node = |name: &str| net.node(name).expect("a node of the roundabout's road");
        let ego_lane_id = LaneId {
            from: node("ser"),
            to: node("ses"),
            id: 0,
        };
        let roads = GENERIC_SPAWN_ROADS.map(|(a, b)| (node(a), node(b)));
        let destinations = GENERIC_DESTINATIONS.map(node);
        let ego_destination = node(EGO.3);
        let ego_lane = net.lane_at(ego_lane_id);
        let ego_s = ego_lane.length() - 2.5;
        let start = ego_lane.position(ego_s, 0.0);
        let ego = Vehicle::new_mdp(
            net,
            start,
            ego_lane.heading_at(ego_s),
            EGO.2,
            &config.action.target_speeds,
        );
        world.vehicles.push(ego);
        world.plan_route_to(0, ego_destination);
        let mut points = vec![start];
        let (_, speed_deviation) = DEVIATION;
        for _ in 0..config.keys.vehicles_count {
            for _ in 0..GENERIC_TRIES {
                let (from, to) = roads[rng.random_range(0..roads.len())];
                let available = world.network.lanes(from, to).len();
                let id = rng.random_range(0..available);
                let lane_id = LaneId { from, to, id };
                let lane = world.network.lane_at(lane_id);
                // uniform(5, max(5, length - 5)): 5 on a lane of 10 m or less.
                let hi = lane.length() - 5.0;
                let s = if hi > 5.0 {
                    rng.random_range(5.0..hi)
                } else {
                    5.0
                };
                let candidate = lane.position(s, 0.0);
                let safe = points.iter().all(|p| {
                    let (dx, dy) = (candidate[0] - p[0], candidate[1] - p[1]);
                    (dx * dx + dy * dy).sqrt() >= GENERIC_SAFE_DISTANCE
                });
                if safe {
                    let normal: f64 = rng.sample(StandardNormal);
                    let speed = 14.0 + normal * speed_deviation;
                    let v = idm_on_lane(&world.network, lane_id, s, speed);
                    let destination = match config.keys.incoming_vehicle_destination {
                        Some(d) => d.min(destinations.len() - 1),
                        None => rng.random_range(0..destinations.len()),
                    };
                    world.vehicles.push(v);
                    let k = world.vehicles.len() - 1;
                    world.plan_route_to(k, destinations[destination]);
                    world.vehicles[k].delta = rng.random_range(DELTA_RANGE[0]..DELTA_RANGE[1]);
                    points.push(candidate);
                    break;
                }
            }
        }
        (world, 0)
    }

    fn rewards(
        &self,
        _config: &ScenarioConfig<RoundaboutGenericKeys>,
        world: &World,
        ego: usize,
        action: Option<usize>,
    ) -> Rewards {
        roundabout_rewards(world, ego, action)
    }

    fn reward(&self, config: &ScenarioConfig<RoundaboutGenericKeys>, rewards: &Rewards) -> f64 {
        let k = &config.keys;
        roundabout_reward(
            weighted_sum(config, rewards),
            k.normalize_reward,
            [k.collision_reward, k.high_speed_reward],
            rewards,
        )
    }

    fn terminated(
        &self,
        _config: &ScenarioConfig<RoundaboutGenericKeys>,
        world: &World,
        ego: usize,
    ) -> bool {
        world.vehicles[ego].crashed
    }

    fn truncated(
        &self,
        config: &ScenarioConfig<RoundaboutGenericKeys>,
        _world: &World,
        time: f64,
        _steps: u64,
    ) -> bool {
        time >= config.keys.duration
    }
}
