//! merge-v0 and merge-generic-v0 (`envs/merge_env.py`): a highway joined by a ramp that
//! swings in as a sine, runs beside it and ends at an obstacle.

use std::f64::consts::PI;

use rl_core::Rng;
use rl_core::rand::RngExt;
use serde::{Deserialize, Serialize};

use crate::config::scenario::finite;
use crate::config::{CommonKeys, ScenarioConfig, ScenarioKeys};
use crate::geometry::Lanes;
use crate::lanes::{DEFAULT_WIDTH, Lane, LaneSides};
use crate::network::{LaneId, RoadNetwork};
use crate::objects::{ObjectKind, RoadObject};
use crate::observation::lmap;
use crate::vehicle::Vehicle;
use crate::world::World;

use super::env::{Rewards, Scenario, weighted_sum};
use super::{CL, N, S, lines, straight_road_network};

/// Amplitude of the ramp's swing \[m\].
pub const AMPLITUDE: f64 = 3.25;

/// A merge road and where its ramp ends, where the reference puts an `Obstacle`.
#[derive(Debug, Clone, PartialEq)]
pub struct MergeRoad {
    /// The lanes.
    pub network: RoadNetwork,
    /// The obstacle at the end of the ramp's parallel lane \[m\].
    pub obstacle: [f64; 2],
}

fn forbidden(sides: LaneSides) -> LaneSides {
    LaneSides {
        forbidden: true,
        ..sides
    }
}

/// merge-v0's road (`MergeEnv._make_road`): two highway lanes `a -> b -> c -> d` of 150,
/// 80, 80 and 150 m, and the ramp `j -> k -> b`, whose lane beside the highway `b -> c`
/// ends at the obstacle.
pub fn road() -> crate::Result<MergeRoad> {
    let mut net = RoadNetwork::new();
    let ends = [150.0, 80.0, 80.0, 150.0];
    let y = [0.0, DEFAULT_WIDTH];
    let line_type = [lines(CL, S), lines(N, CL)];
    let line_type_merge = [lines(CL, S), lines(N, S)];
    let (two, three, all) = (
        ends[0] + ends[1],
        ends[0] + ends[1] + ends[2],
        ends[0] + ends[1] + ends[2] + ends[3],
    );
    for i in 0..2 {
        net.add_lane(
            "a",
            "b",
            Lane::straight([0.0, y[i]], [two, y[i]], line_type[i].clone()),
        )?;
        net.add_lane(
            "b",
            "c",
            Lane::straight([two, y[i]], [three, y[i]], line_type_merge[i].clone()),
        )?;
        net.add_lane(
            "c",
            "d",
            Lane::straight([three, y[i]], [all, y[i]], line_type[i].clone()),
        )?;
    }
    let ljk = Lane::straight(
        [0.0, 6.5 + 4.0 + 4.0],
        [ends[0], 6.5 + 4.0 + 4.0],
        forbidden(lines(CL, CL)),
    );
    let lkb = Lane::sine(
        ljk.position(ends[0], -AMPLITUDE),
        ljk.position(two, -AMPLITUDE),
        AMPLITUDE,
        2.0 * PI / (2.0 * ends[1]),
        PI / 2.0,
        forbidden(lines(CL, CL)),
    );
    let start = lkb.position(ends[1], 0.0);
    let lbc = Lane::straight(
        start,
        [start[0] + ends[2], start[1] + 0.0],
        forbidden(lines(N, CL)),
    );
    let obstacle = lbc.position(ends[2], 0.0);
    net.add_lane("j", "k", ljk)?;
    net.add_lane("k", "b", lkb)?;
    net.add_lane("b", "c", lbc)?;
    Ok(MergeRoad {
        network: net,
        obstacle,
    })
}

/// The lengths of merge-generic-v0's road (its config keys).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MergeLengths {
    /// Highway lanes (`lanes_count`).
    pub lanes: usize,
    /// The ramp before it swings in (`before_merge_length`) \[m\].
    pub before: f64,
    /// The swing (`converge_merge_length`) \[m\].
    pub converge: f64,
    /// The ramp beside the highway (`parallel_merge_length`) \[m\].
    pub parallel: f64,
    /// The highway after the ramp (`after_merge_length`, at least 90) \[m\].
    pub after: f64,
}

impl Default for MergeLengths {
    /// merge-generic-v0's defaults.
    fn default() -> Self {
        MergeLengths {
            lanes: 2,
            before: 150.0,
            converge: 80.0,
            parallel: 80.0,
            after: 150.0,
        }
    }
}

/// merge-generic-v0's road (`MergeGenericEnv._make_road`): `lanes` highway lanes of speed
/// limit 30 on `a -> b -> c -> d`, and the ramp `j -> k -> b` beside the last of them.
pub fn generic_road(l: MergeLengths) -> crate::Result<MergeRoad> {
    if !(l.before > 0.0 && l.converge > 0.0 && l.parallel > 0.0) {
        return Err(crate::Error::config(
            "before_merge_length",
            "every road segment must have a positive length",
        ));
    }
    if l.after.is_nan() || l.after < 90.0 {
        return Err(crate::Error::config(
            "after_merge_length",
            format!("must be at least 90, got {}", l.after),
        ));
    }
    let mut net = RoadNetwork::new();
    let (b, c) = (l.before + l.converge, l.before + l.converge + l.parallel);
    straight_road_network(&mut net, l.lanes, 0.0, b, 30.0, ("a", "b"))?;
    straight_road_network(&mut net, l.lanes, b, l.parallel, 30.0, ("b", "c"))?;
    straight_road_network(&mut net, l.lanes, c, l.after, 30.0, ("c", "d"))?;
    let y_parallel = l.lanes as f64 * DEFAULT_WIDTH;
    let y_approach = y_parallel + 2.0 * AMPLITUDE;
    let ramp = |left, right| LaneSides {
        speed_limit: 30.0,
        ..forbidden(lines(left, right))
    };
    let ljk = Lane::straight([0.0, y_approach], [l.before, y_approach], ramp(CL, CL));
    let lkb = Lane::sine(
        [l.before, y_parallel + AMPLITUDE],
        [b, y_parallel + AMPLITUDE],
        AMPLITUDE,
        2.0 * PI / (2.0 * l.converge),
        PI / 2.0,
        ramp(CL, CL),
    );
    let lbc = Lane::straight([b, y_parallel], [c, y_parallel], ramp(S, CL));
    let obstacle = lbc.position(l.parallel, 0.0);
    net.add_lane("j", "k", ljk)?;
    net.add_lane("k", "b", lkb)?;
    net.add_lane("b", "c", lbc)?;
    Ok(MergeRoad {
        network: net,
        obstacle,
    })
}

/// merge-v0's own config keys and their defaults (`MergeEnv.default_config`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MergeKeys {
    /// Reward weight of a collision (default -1).
    pub collision_reward: f64,
    /// Reward weight of the lane id (default 0.1; the ramp is lane 2 of `b -> c`).
    pub right_lane_reward: f64,
    /// Reward weight of the speed mapped from `reward_speed_range` (default 0.2).
    pub high_speed_reward: f64,
    /// Speeds mapped to 0 and 1 by the speed term \[m/s\] (default [20, 30]).
    pub reward_speed_range: [f64; 2],
    /// Reward weight of the merging vehicles' relative speed deficit (default -0.5).
    pub merging_speed_reward: f64,
    /// Reward weight of a lane change action, 0 or 2 (default -0.05).
    pub lane_change_reward: f64,
}

impl Default for MergeKeys {
    fn default() -> Self {
        MergeKeys {
            collision_reward: -1.0,
            right_lane_reward: 0.1,
            high_speed_reward: 0.2,
            reward_speed_range: [20.0, 30.0],
            merging_speed_reward: -0.5,
            lane_change_reward: -0.05,
        }
    }
}

impl ScenarioKeys for MergeKeys {
    fn reward_weight(&self, name: &str) -> f64 {
        crate::config::scenario::reward_weights!(
            self,
            name,
            f64: [
                collision_reward, right_lane_reward, high_speed_reward, merging_speed_reward,
                lane_change_reward
            ],
            whole: [],
            optional: []
        )
    }

    fn validate(&self) -> crate::Result<()> {
        for (key, value) in [
            ("collision_reward", self.collision_reward),
            ("right_lane_reward", self.right_lane_reward),
            ("high_speed_reward", self.high_speed_reward),
            ("merging_speed_reward", self.merging_speed_reward),
            ("lane_change_reward", self.lane_change_reward),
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
        if self.collision_reward + self.merging_speed_reward
            == self.high_speed_reward + self.right_lane_reward
        {
            return Err(crate::Error::config(
                "collision_reward",
                "collision_reward + merging_speed_reward must differ from high_speed_reward + \
                 right_lane_reward, the bounds the reward is mapped from",
            ));
        }
        Ok(())
    }
}

/// The ego's distance along `a -> b` lane 1 at reset, and its speed \[m\], \[m/s\].
const EGO_START: (f64, f64) = (30.0, 30.0);
/// The traffic on the highway at reset: distance along `a -> b` and speed, each jittered
/// by U(-5, 5) m and U(-1, 1) m/s, on a uniformly drawn lane (`_make_vehicles`).
const TRAFFIC: [(f64, f64); 3] = [(90.0, 29.0), (70.0, 31.0), (5.0, 31.5)];
/// The merging vehicle: distance along `j -> k`, speed and target speed.
const MERGING: (f64, f64, f64) = (110.0, 20.0, 30.0);
/// The ego passes the ramp at this x, which ends the episode \[m\].
const END_X: f64 = 370.0;

/// merge-v0 and merge-v1, which searches connected lanes for neighbours.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Merge {
    /// `merge-v0`.
    V0,
    /// `merge-v1` (`ConnectedLaneMergeEnv`).
    V1,
}

impl Scenario for Merge {
    type Keys = MergeKeys;

    fn id(&self) -> &'static str {
        match self {
            Merge::V0 => "merge-v0",
            Merge::V1 => "merge-v1",
        }
    }

    fn default_config(&self) -> ScenarioConfig<MergeKeys> {
        let mut config = ScenarioConfig::<MergeKeys>::default();
        config.common.neighbour_vehicles_connected_lanes = *self == Merge::V1;
        config
    }

    fn empty_world(&self, config: &ScenarioConfig<MergeKeys>) -> World {
        let MergeRoad { network, obstacle } = road().expect("merge-v0's road is well formed");
        let objects = vec![RoadObject::new(
            ObjectKind::Obstacle,
            &network,
            obstacle,
            0.0,
        )];
        World::new(
            network,
            Vec::new(),
            objects,
            config.common.neighbour_vehicles_connected_lanes,
        )
    }

    fn create(&self, config: &ScenarioConfig<MergeKeys>, rng: &mut Rng) -> (World, usize) {
        let mut world = self.empty_world(config);
        let net = &world.network;
        let node = |name: &str| net.node(name).expect("a node of merge-v0's road");
        let (a, b, j, k) = (node("a"), node("b"), node("j"), node("k"));
        let at = |from, to, id, s: f64| net.lane_at(LaneId { from, to, id }).position(s, 0.0);
        let ego = Vehicle::new_mdp(
            net,
            at(a, b, 1, EGO_START.0),
            0.0,
            EGO_START.1,
            &config.action.target_speeds,
        );
        let mut vehicles = vec![ego];
        for (s, speed) in TRAFFIC {
            let lane = rng.random_range(0..2);
            let position = at(a, b, lane, s + rng.random_range(-5.0..5.0));
            let speed = speed + rng.random_range(-1.0..1.0);
            vehicles.push(Vehicle::new_idm(net, position, 0.0, speed));
        }
        let mut merging = Vehicle::new_idm(net, at(j, k, 0, MERGING.0), 0.0, MERGING.1);
        merging.target_speed = MERGING.2;
        vehicles.push(merging);
        world.vehicles = vehicles;
        (world, 0)
    }

    fn rewards(
        &self,
        config: &ScenarioConfig<MergeKeys>,
        world: &World,
        ego: usize,
        action: Option<usize>,
    ) -> Rewards {
        merge_rewards(&config.keys, world, ego, action)
    }

    fn reward(&self, config: &ScenarioConfig<MergeKeys>, rewards: &Rewards) -> f64 {
        merge_reward(&config.keys, weighted_sum(config, rewards))
    }

    fn terminated(&self, _config: &ScenarioConfig<MergeKeys>, world: &World, ego: usize) -> bool {
        let v = &world.vehicles[ego];
        v.crashed || v.position[0] > END_X
    }

    fn truncated(
        &self,
        _config: &ScenarioConfig<MergeKeys>,
        _world: &World,
        _time: f64,
        _steps: u64,
    ) -> bool {
        false
    }
}

/// merge-v0's reward terms (`MergeEnv._rewards`): the merging term counts the vehicles on
/// `b -> c` lane 2, the ramp of the two-lane road, for any number of lanes, as the
/// reference.
fn merge_rewards(k: &MergeKeys, world: &World, ego: usize, action: Option<usize>) -> Rewards {
    let v = &world.vehicles[ego];
    let net = &world.network;
    let ramp = net
        .node("b")
        .zip(net.node("c"))
        .map(|(from, to)| LaneId { from, to, id: 2 });
    let merging: f64 = world
        .vehicles
        .iter()
        .filter(|w| Some(w.lane_index) == ramp)
        .map(|w| (w.target_speed - w.speed) / w.target_speed)
        .sum();
    vec![
        ("collision_reward", f64::from(u8::from(v.crashed))),
        ("right_lane_reward", v.lane_index.id as f64 / 1.0),
        (
            "high_speed_reward",
            lmap(v.speed, k.reward_speed_range, [0.0, 1.0]),
        ),
        (
            "lane_change_reward",
            f64::from(u8::from(matches!(action, Some(0 | 2)))),
        ),
        ("merging_speed_reward", merging),
    ]
}

/// merge-v0's reward (`MergeEnv._reward`): the weighted terms mapped from
/// `[collision + merging, high speed + right lane]` to [0, 1].
fn merge_reward(k: &MergeKeys, weighted: f64) -> f64 {
    lmap(
        weighted,
        [
            k.collision_reward + k.merging_speed_reward,
            k.high_speed_reward + k.right_lane_reward,
        ],
        [0.0, 1.0],
    )
}

/// merge-generic-v0's own config keys: merge-v0's and the road's sizes
/// (`MergeGenericEnv.default_config`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MergeGenericKeys {
    /// See [`MergeKeys`].
    pub collision_reward: f64,
    /// See [`MergeKeys`].
    pub right_lane_reward: f64,
    /// See [`MergeKeys`].
    pub high_speed_reward: f64,
    /// See [`MergeKeys`].
    pub reward_speed_range: [f64; 2],
    /// See [`MergeKeys`].
    pub merging_speed_reward: f64,
    /// See [`MergeKeys`].
    pub lane_change_reward: f64,
    /// Highway lanes (default 2).
    #[serde(deserialize_with = "crate::config::read::whole")]
    pub lanes_count: usize,
    /// Highway traffic, each placed in up to ten tries (default 3).
    #[serde(deserialize_with = "crate::config::read::whole")]
    pub vehicles_count: usize,
    /// The ramp before it swings in \[m\] (default 150).
    pub before_merge_length: f64,
    /// The swing \[m\] (default 80).
    pub converge_merge_length: f64,
    /// The ramp beside the highway \[m\] (default 80).
    pub parallel_merge_length: f64,
    /// The highway after the ramp, at least 90 \[m\] (default 150).
    pub after_merge_length: f64,
}

impl Default for MergeGenericKeys {
    fn default() -> Self {
        let m = MergeKeys::default();
        let l = MergeLengths::default();
        MergeGenericKeys {
            collision_reward: m.collision_reward,
            right_lane_reward: m.right_lane_reward,
            high_speed_reward: m.high_speed_reward,
            reward_speed_range: m.reward_speed_range,
            merging_speed_reward: m.merging_speed_reward,
            lane_change_reward: m.lane_change_reward,
            lanes_count: l.lanes,
            vehicles_count: 3,
            before_merge_length: l.before,
            converge_merge_length: l.converge,
            parallel_merge_length: l.parallel,
            after_merge_length: l.after,
        }
    }
}

/// The most lanes and traffic vehicles a merge-generic-v0 config may ask for.
pub const MAX_GENERIC_LANES: usize = 64;
/// See [`MAX_GENERIC_LANES`].
pub const MAX_GENERIC_VEHICLES: usize = 1000;
/// The longest segment of a merge-generic-v0 road \[m\].
pub const MAX_SEGMENT: f64 = 100_000.0;

impl MergeGenericKeys {
    /// The reward keys, as merge-v0's.
    fn merge(&self) -> MergeKeys {
        MergeKeys {
            collision_reward: self.collision_reward,
            right_lane_reward: self.right_lane_reward,
            high_speed_reward: self.high_speed_reward,
            reward_speed_range: self.reward_speed_range,
            merging_speed_reward: self.merging_speed_reward,
            lane_change_reward: self.lane_change_reward,
        }
    }

    fn lengths(&self) -> MergeLengths {
        MergeLengths {
            lanes: self.lanes_count,
            before: self.before_merge_length,
            converge: self.converge_merge_length,
            parallel: self.parallel_merge_length,
            after: self.after_merge_length,
        }
    }
}

impl ScenarioKeys for MergeGenericKeys {
    fn reward_weight(&self, name: &str) -> f64 {
        crate::config::scenario::reward_weights!(
            self,
            name,
            f64: [
                collision_reward, right_lane_reward, high_speed_reward, merging_speed_reward,
                lane_change_reward, before_merge_length, converge_merge_length,
                parallel_merge_length, after_merge_length
            ],
            whole: [lanes_count, vehicles_count],
            optional: []
        )
    }

    fn max_vehicles(&self, _common: &CommonKeys) -> usize {
        self.vehicles_count + 2
    }

    fn validate(&self) -> crate::Result<()> {
        self.merge().validate()?;
        let err = |key: &str, message: String| Err(crate::Error::config(key, message));
        if !(1..=MAX_GENERIC_LANES).contains(&self.lanes_count) {
            return err("lanes_count", format!("allowed: 1 to {MAX_GENERIC_LANES}"));
        }
        if self.vehicles_count > MAX_GENERIC_VEHICLES {
            return err(
                "vehicles_count",
                format!("allowed: 0 to {MAX_GENERIC_VEHICLES}"),
            );
        }
        for (key, value) in [
            ("before_merge_length", self.before_merge_length),
            ("converge_merge_length", self.converge_merge_length),
            ("parallel_merge_length", self.parallel_merge_length),
            ("after_merge_length", self.after_merge_length),
        ] {
            if !(value > 0.0 && value <= MAX_SEGMENT) {
                return err(
                    key,
                    format!("must be a positive length up to {MAX_SEGMENT} m, got {value}"),
                );
            }
        }
        if self.after_merge_length < 90.0 {
            return err(
                "after_merge_length",
                format!("must be at least 90, got {}", self.after_merge_length),
            );
        }
        Ok(())
    }
}

/// How merge-generic-v0 places its highway traffic: ten tries each, at least this far
/// along its lane from those placed on it before \[m\].
const GENERIC_TRIES: usize = 10;
/// See [`GENERIC_TRIES`].
const GENERIC_SAFE_DISTANCE: f64 = 15.0;

/// merge-generic-v0 and merge-generic-v1, which searches connected lanes for neighbours.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MergeGeneric {
    /// `merge-generic-v0`.
    V0,
    /// `merge-generic-v1` (`ConnectedLaneMergeGenericEnv`).
    V1,
}

impl Scenario for MergeGeneric {
    type Keys = MergeGenericKeys;

    fn id(&self) -> &'static str {
        match self {
            MergeGeneric::V0 => "merge-generic-v0",
            MergeGeneric::V1 => "merge-generic-v1",
        }
    }

    fn default_config(&self) -> ScenarioConfig<MergeGenericKeys> {
        let mut config = ScenarioConfig::<MergeGenericKeys>::default();
        config.common.neighbour_vehicles_connected_lanes = *self == MergeGeneric::V1;
        config
    }

    fn empty_world(&self, config: &ScenarioConfig<MergeGenericKeys>) -> World {
        let MergeRoad { network, obstacle } = generic_road(config.keys.lengths())
            .expect("merge-generic-v0's road is well formed for checked lengths");
        let objects = vec![RoadObject::new(
            ObjectKind::Obstacle,
            &network,
            obstacle,
            0.0,
        )];
        World::new(
            network,
            Vec::new(),
            objects,
            config.common.neighbour_vehicles_connected_lanes,
        )
    }

    /// The ego on `a -> b`'s last lane at 30 m and 30 m/s; the highway traffic at uniform
    /// places up to the ramp's end, 15 m apart on each lane, at 30 + U(-2, 2) m/s; the
    /// merging vehicle 60 m along the ramp at 20 m/s, target 30 (`_make_vehicles`).
    fn create(&self, config: &ScenarioConfig<MergeGenericKeys>, rng: &mut Rng) -> (World, usize) {
        let mut world = self.empty_world(config);
        let k = &config.keys;
        let net = &world.network;
        let node = |name: &str| net.node(name).expect("a node of merge-generic-v0's road");
        let (a, b, j, kk) = (node("a"), node("b"), node("j"), node("k"));
        let at = |from, to, id, s: f64| net.lane_at(LaneId { from, to, id }).position(s, 0.0);
        let lanes = k.lanes_count;
        let ego_s = EGO_START.0;
        let mut vehicles = vec![Vehicle::new_mdp(
            net,
            at(a, b, lanes - 1, ego_s),
            0.0,
            EGO_START.1,
            &config.action.target_speeds,
        )];
        let mut spawned: Vec<Vec<f64>> = vec![Vec::new(); lanes];
        spawned[lanes - 1].push(ego_s);
        let max_pos = k.before_merge_length + k.converge_merge_length + k.parallel_merge_length;
        for _ in 0..k.vehicles_count {
            for _ in 0..GENERIC_TRIES {
                let lane = rng.random_range(0..lanes);
                let s = rng.random_range(0.0..max_pos);
                if spawned[lane]
                    .iter()
                    .all(|p| (s - p).abs() > GENERIC_SAFE_DISTANCE)
                {
                    let speed = 30.0 + rng.random_range(-2.0..2.0);
                    vehicles.push(Vehicle::new_idm(net, at(a, b, lane, s), 0.0, speed));
                    spawned[lane].push(s);
                    break;
                }
            }
        }
        let mut merging = Vehicle::new_idm(net, at(j, kk, 0, ego_s + 30.0), 0.0, MERGING.1);
        merging.target_speed = MERGING.2;
        vehicles.push(merging);
        world.vehicles = vehicles;
        (world, 0)
    }

    fn rewards(
        &self,
        config: &ScenarioConfig<MergeGenericKeys>,
        world: &World,
        ego: usize,
        action: Option<usize>,
    ) -> Rewards {
        merge_rewards(&config.keys.merge(), world, ego, action)
    }

    fn reward(&self, config: &ScenarioConfig<MergeGenericKeys>, rewards: &Rewards) -> f64 {
        merge_reward(&config.keys.merge(), weighted_sum(config, rewards))
    }

    /// A crash, or the ego past the end of the road less 90 m (`end_position`).
    fn terminated(
        &self,
        config: &ScenarioConfig<MergeGenericKeys>,
        world: &World,
        ego: usize,
    ) -> bool {
        let k = &config.keys;
        let end = k.before_merge_length
            + k.converge_merge_length
            + k.parallel_merge_length
            + k.after_merge_length
            - 90.0;
        let v = &world.vehicles[ego];
        v.crashed || v.position[0] > end
    }

    fn truncated(
        &self,
        _config: &ScenarioConfig<MergeGenericKeys>,
        _world: &World,
        _time: f64,
        _steps: u64,
    ) -> bool {
        false
    }
}
