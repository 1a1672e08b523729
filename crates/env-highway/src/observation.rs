//! Observations: Kinematics of the nearest vehicles, the bird's-eye OccupancyGrid, the
//! TimeToCollision grid and the stacked pictures of the GrayscaleObservation
//! (`envs/common/observation.py`, `envs/common/finite_mdp.py`).

use rl_core::rand::RngExt;
use rl_core::{BoxSpace, Rng};

use crate::config::{
    Feature, GrayscaleConfig, HighwayConfig, KinematicsConfig, ObservationConfig,
    OccupancyGridConfig, TimeToCollisionConfig, VehicleOrder,
};
use crate::geometry::Lanes;
use crate::network::LaneId;
use crate::render::View;
use crate::road::{LANE_WIDTH, wrap_to_pi};
use crate::traffic::Road;
use crate::vehicle::{LENGTH, MAX_SPEED, Vehicle, not_zero};
use crate::world::{Entity, NetVehicle, World};

/// The maximum distance of an observed vehicle \[m\] (`AbstractEnv.PERCEPTION_DISTANCE = 5 MAX_SPEED`).
pub const PERCEPTION_DISTANCE: f64 = 5.0 * MAX_SPEED;

pub use crate::config::LANE_PERCEPTION_DISTANCE;

/// `utils.lmap`: map `v` from `[x0, x1]` to `[y0, y1]`.
#[inline]
pub fn lmap(v: f64, x: [f64; 2], y: [f64; 2]) -> f64 {
    y[0] + (v - x[0]) * (y[1] - y[0]) / (x[1] - x[0])
}

/// A feature of `v` as `Vehicle.to_dict` computes it, before any origin is subtracted.
fn raw_feature(road: &Road, v: &Vehicle, f: Feature) -> f64 {
    match f {
        Feature::Presence => 1.0,
        Feature::X => v.position[0],
        Feature::Y => v.position[1],
        Feature::Vx => v.velocity()[0],
        Feature::Vy => v.velocity()[1],
        Feature::Heading => v.heading,
        Feature::CosH => v.direction()[0],
        Feature::SinH => v.direction()[1],
        // No vehicle has a route on the highway: the destination is the position itself.
        Feature::CosD | Feature::SinD => 0.0,
        Feature::LongOff | Feature::LatOff | Feature::AngOff => {
            let lane = road.network.lane(v.lane_index);
            let (s, r) = lane.local_coordinates(v.position);
            match f {
                Feature::LongOff => s,
                Feature::LatOff => r,
                _ => wrap_to_pi(v.heading - lane.heading_at(s)),
            }
        }
        Feature::OnRoad => 0.0,
    }
}

/// `to_dict(origin)`: x, y, vx and vy relative to `origin` when given.
fn feature(road: &Road, v: &Vehicle, origin: Option<&Vehicle>, f: Feature) -> f64 {
    let value = raw_feature(road, v, f);
    match (origin, f) {
        (Some(o), Feature::X | Feature::Y | Feature::Vx | Feature::Vy) => {
            value - raw_feature(road, o, f)
        }
        _ => value,
    }
}

/// The Kinematics normalisation ranges derived from the road (`normalize_obs`).
pub fn default_kinematics_ranges(lanes_count: usize) -> Vec<(Feature, [f64; 2])> {
    let y = LANE_WIDTH * lanes_count as f64;
    vec![
        (Feature::X, [-5.0 * MAX_SPEED, 5.0 * MAX_SPEED]),
        (Feature::Y, [-y, y]),
        (Feature::Vx, [-2.0 * MAX_SPEED, 2.0 * MAX_SPEED]),
        (Feature::Vy, [-2.0 * MAX_SPEED, 2.0 * MAX_SPEED]),
    ]
}

/// The Kinematics observation of vehicle `ego`: `vehicles_count` rows of `features`, flat, row-major.
///
/// The first row is the ego in absolute coordinates, the others are the closest
/// vehicles (relative to the ego unless `absolute`); missing rows are zeros.
pub fn kinematics(road: &Road, ego: usize, cfg: &KinematicsConfig, rng: &mut Rng) -> Vec<f32> {
    let me = &road.vehicles[ego];
    let n_features = cfg.features.len();
    let others = road.close_vehicles_to(
        ego,
        PERCEPTION_DISTANCE,
        Some(cfg.vehicles_count - 1),
        cfg.see_behind,
        cfg.order == VehicleOrder::Sorted,
    );
    let origin = if cfg.absolute { None } else { Some(me) };
    let mut rows: Vec<f64> = Vec::with_capacity(cfg.vehicles_count * n_features);
    for &f in &cfg.features {
        rows.push(feature(road, me, None, f));
    }
    for &k in others.iter().take(cfg.vehicles_count - 1) {
        for &f in &cfg.features {
            rows.push(feature(road, &road.vehicles[k], origin, f));
        }
    }
    let defaults;
    let ranges = match &cfg.features_range {
        Some(r) => r,
        None => {
            defaults = default_kinematics_ranges(road.network.lanes_count());
            &defaults
        }
    };
    finish_kinematics(rows, cfg, ranges, rng)
}

/// The rest of `KinematicObservation.observe` from the rows of the ego and the observed
/// (`to_dict`, relative unless `absolute`): normalised with `ranges` and clipped, padded
/// with zero rows, the non-ego rows shuffled when asked, as float32.
pub(crate) fn finish_kinematics(
    mut rows: Vec<f64>,
    cfg: &KinematicsConfig,
    ranges: &[(Feature, [f64; 2])],
    rng: &mut Rng,
) -> Vec<f32> {
    let n_features = cfg.features.len();
    if cfg.normalize {
        for (f, range) in ranges {
            if let Some(col) = cfg.features.iter().position(|g| g == f) {
                for row in rows.chunks_mut(n_features) {
                    let mut x = lmap(row[col], *range, [-1.0, 1.0]);
                    if cfg.clip {
                        x = crate::vehicle::clip(x, -1.0, 1.0);
                    }
                    row[col] = x;
                }
            }
        }
    }
    rows.resize(cfg.vehicles_count * n_features, 0.0);
    if cfg.order == VehicleOrder::Shuffled {
        // np_random.shuffle(obs[1:]): Fisher-Yates over the non-ego rows.
        let n = cfg.vehicles_count - 1;
        for i in (1..n).rev() {
            let j = rng.random_range(0..=i);
            for c in 0..n_features {
                rows.swap((1 + i) * n_features + c, (1 + j) * n_features + c);
            }
        }
    }
    rows.into_iter().map(|x| x as f32).collect()
}

/// The direction from a world vehicle to the end of its route (`destination_direction`):
/// zero without a route or at the destination.
fn destination_direction(world: &World, v: &NetVehicle) -> [f64; 2] {
    let destination = match v.route.as_ref().and_then(|r| r.last()) {
        Some(last) => {
            let lane = world.network.lanes(last.from, last.to);
            match lane.get(last.id.unwrap_or(0)) {
                Some(lane) => lane.position(lane.length(), 0.0),
                None => v.position,
            }
        }
        None => v.position,
    };
    let d = [
        destination[0] - v.position[0],
        destination[1] - v.position[1],
    ];
    if d[0] != 0.0 || d[1] != 0.0 {
        let norm = (d[0] * d[0] + d[1] * d[1]).sqrt();
        [d[0] / norm, d[1] / norm]
    } else {
        [0.0, 0.0]
    }
}

/// A feature of a world vehicle or object as `to_dict` computes it, before any origin is
/// subtracted; NaN for what an object's dict does not have (pandas' missing value).
/// `intentions`: whether the destination is observed (`observe_intentions`; the ego's own
/// row always has it).
fn world_feature(world: &World, e: Entity, f: Feature, intentions: bool) -> f64 {
    match e {
        Entity::Vehicle(k) => {
            let v = &world.vehicles[k];
            match f {
                Feature::CosD | Feature::SinD if !intentions => 0.0,
                Feature::CosD => destination_direction(world, v)[0],
                Feature::SinD => destination_direction(world, v)[1],
                Feature::LongOff | Feature::LatOff | Feature::AngOff => {
                    let lane = world.network.lane_at(v.lane_index);
                    let (s, r) = lane.local_coordinates(v.position);
                    match f {
                        Feature::LongOff => s,
                        Feature::LatOff => r,
                        _ => lane.local_angle(v.heading, s),
                    }
                }
                Feature::Presence => 1.0,
                Feature::X => v.position[0],
                Feature::Y => v.position[1],
                Feature::Vx => v.velocity()[0],
                Feature::Vy => v.velocity()[1],
                Feature::Heading => v.heading,
                Feature::CosH => v.direction()[0],
                Feature::SinH => v.direction()[1],
                Feature::OnRoad => 0.0,
            }
        }
        Entity::Object(k) => {
            let o = &world.objects[k];
            match f {
                Feature::Presence => 1.0,
                Feature::X => o.position[0],
                Feature::Y => o.position[1],
                Feature::Vx | Feature::Vy | Feature::CosD | Feature::SinD => 0.0,
                Feature::CosH => o.heading.cos(),
                Feature::SinH => o.heading.sin(),
                _ => f64::NAN,
            }
        }
    }
}

/// The Kinematics normalisation ranges of a world's ego (`normalize_obs` without
/// `features_range`): y spans as many lane widths as the ego's road has lanes. The
/// reference computes them at the episode's first observation and keeps them.
pub fn world_kinematics_ranges(world: &World, ego: usize) -> Vec<(Feature, [f64; 2])> {
    let lanes = world
        .network
        .all_side_lanes(world.vehicles[ego].lane_index)
        .len();
    default_kinematics_ranges(lanes)
}

/// The Kinematics observation of vehicle `ego` of a world: the ego's row, then the
/// closest vehicles and objects (obstacles too unless `include_obstacles` is false).
pub fn world_kinematics(
    world: &World,
    ego: usize,
    cfg: &KinematicsConfig,
    ranges: &[(Feature, [f64; 2])],
    rng: &mut Rng,
) -> Vec<f32> {
    let others = world.close_objects_to(
        ego,
        PERCEPTION_DISTANCE,
        Some(cfg.vehicles_count - 1),
        cfg.see_behind,
        cfg.order == VehicleOrder::Sorted,
        !cfg.include_obstacles,
    );
    let rows = world_rows(world, ego, &others, cfg, None);
    finish_kinematics(rows, cfg, ranges, rng)
}

/// The rows of a world's Kinematics: the ego's (with `ego_x` for its `x` when given), then
/// each observed entity's, relative to the ego's own `to_dict` unless `absolute`.
fn world_rows(
    world: &World,
    ego: usize,
    others: &[Entity],
    cfg: &KinematicsConfig,
    ego_x: Option<f64>,
) -> Vec<f64> {
    let me = Entity::Vehicle(ego);
    let mut rows: Vec<f64> = Vec::with_capacity(cfg.vehicles_count * cfg.features.len());
    rows.extend(cfg.features.iter().map(|&f| match (f, ego_x) {
        (Feature::X, Some(x)) => x,
        _ => world_feature(world, me, f, true),
    }));
    for &e in others.iter().take(cfg.vehicles_count - 1) {
        for &f in &cfg.features {
            let value = world_feature(world, e, f, cfg.observe_intentions);
            let relative =
                !cfg.absolute && matches!(f, Feature::X | Feature::Y | Feature::Vx | Feature::Vy);
            rows.push(if relative {
                value - world_feature(world, me, f, true)
            } else {
                value
            });
        }
    }
    rows
}

/// exit-v0's observation (`ExitObservation`): Kinematics of the ego and the closest
/// vehicles (no objects, sorted by distance whatever `order` says), whose ego row has for
/// `x` the distance along the last lane of `1 -> 2`, the lane the exit leaves from; the
/// others are relative to the ego's position, not to that distance.
pub fn world_exit_kinematics(
    world: &World,
    ego: usize,
    cfg: &KinematicsConfig,
    ranges: &[(Feature, [f64; 2])],
    rng: &mut Rng,
) -> Vec<f32> {
    let net = &world.network;
    let exit_lane = net
        .node("1")
        .zip(net.node("2"))
        .map(|(from, to)| net.lanes(from, to))
        .and_then(<[_]>::last);
    let others = world.close_objects_to(
        ego,
        PERCEPTION_DISTANCE,
        Some(cfg.vehicles_count - 1),
        cfg.see_behind,
        true,
        true,
    );
    let position = world.vehicles[ego].position;
    let ego_x = exit_lane.map(|lane| lane.local_coordinates(position).0);
    let rows = world_rows(world, ego, &others, cfg, ego_x);
    finish_kinematics(rows, cfg, ranges, rng)
}

/// Depth of the road search of the world's TimeToCollision grid (`compute_ttc_grid`'s
/// `is_connected_road(..., depth=3)`).
const TTC_ROAD_DEPTH: usize = 3;

/// The TimeToCollision observation of vehicle `ego` of a world (`compute_ttc_grid`): the
/// vehicles on roads connected to the ego's within three roads along its route mark
/// their lane when their road has as many lanes as the ego's, every lane otherwise. A
/// vehicle on a lane id beyond the ego's road's lanes marks none (the reference would
/// index past its grid).
pub fn world_time_to_collision(
    world: &World,
    ego: usize,
    cfg: &TimeToCollisionConfig,
    policy_frequency: u32,
) -> Vec<f32> {
    let v = &world.vehicles[ego];
    let net = &world.network;
    let speeds = &v.target_speeds;
    let lanes_of = |lane: LaneId| net.lanes(lane.from, lane.to).len();
    let (n_speeds, n_lanes) = (speeds.len(), lanes_of(v.lane_index));
    let cells = cfg.time_cells(policy_frequency);
    let quantum = 1.0 / f64::from(policy_frequency);
    let mut grid = vec![0.0f64; n_speeds * n_lanes * cells];
    let dir = v.direction();
    let margin = LENGTH / 2.0 + LENGTH / 2.0;
    let route = v.route.as_deref().unwrap_or_default();
    for (s, &ego_speed) in speeds.iter().enumerate() {
        for (j, other) in world.vehicles.iter().enumerate() {
            if j == ego || ego_speed == other.speed {
                continue;
            }
            let other_dir = other.direction();
            let projected = other.speed * (other_dir[0] * dir[0] + other_dir[1] * dir[1]);
            for (m, cost) in [(0.0, 1.0), (-margin, 0.5), (margin, 0.5)] {
                let distance = v.lane_distance_to(other, net) + m;
                let ttc = distance / not_zero(ego_speed - projected);
                let connected = || {
                    net.is_connected_road(
                        v.lane_index.into(),
                        other.lane_index.into(),
                        route,
                        false,
                        TTC_ROAD_DEPTH,
                    )
                };
                if ttc < 0.0 || !connected() {
                    continue;
                }
                let lanes = if lanes_of(other.lane_index) == n_lanes {
                    let id = other.lane_index.id;
                    id..(id + 1).min(n_lanes).max(id)
                } else {
                    0..n_lanes
                };
                let t = ttc / quantum;
                for time in [t.trunc(), t.ceil()] {
                    if time >= 0.0 && time < cells as f64 {
                        for lane in lanes.clone() {
                            let cell = &mut grid[(s * n_lanes + lane) * cells + time as usize];
                            *cell = cell.max(cost);
                        }
                    }
                }
            }
        }
    }
    ttc_window(
        &grid,
        [n_speeds, n_lanes, cells],
        v.speed_index,
        v.lane_index.id,
    )
}

/// The OccupancyGrid observation: `features.len() x nx x ny`, flat, row-major.
pub fn occupancy_grid(road: &Road, ego: usize, cfg: &OccupancyGridConfig) -> Vec<f32> {
    let [nx, ny] = cfg.grid_shape();
    let n_layers = cfg.features.len();
    let mut grid = vec![f64::NAN; n_layers * nx * ny];
    let me = &road.vehicles[ego];
    let ranges = cfg.features_range.clone().unwrap_or_else(|| {
        vec![
            (Feature::Vx, [-2.0 * MAX_SPEED, 2.0 * MAX_SPEED]),
            (Feature::Vy, [-2.0 * MAX_SPEED, 2.0 * MAX_SPEED]),
        ]
    });
    let range_of = |f: Feature| ranges.iter().find(|(g, _)| *g == f).map(|(_, r)| *r);
    let value = |v: &Vehicle, f: Feature| {
        let x = feature(road, v, Some(me), f);
        match range_of(f) {
            Some(r) => lmap(x, r, [-1.0, 1.0]),
            None => x,
        }
    };
    let (c, s) = (me.heading.cos(), me.heading.sin());
    let to_index = |mut p: [f64; 2]| -> Option<(usize, usize)> {
        if cfg.align_to_vehicle_axes {
            p = [c * p[0] + s * p[1], -s * p[0] + c * p[1]];
        }
        let i = ((p[0] - cfg.grid_size[0][0]) / cfg.grid_step[0]).floor();
        let j = ((p[1] - cfg.grid_size[1][0]) / cfg.grid_step[1]).floor();
        (i >= 0.0 && j >= 0.0 && (i as usize) < nx && (j as usize) < ny)
            .then_some((i as usize, j as usize))
    };
    for (layer, &f) in cfg.features.iter().enumerate() {
        if f == Feature::OnRoad {
            let spacing = cfg.grid_step[0].min(cfg.grid_step[1]);
            for lane in road.network.lanes() {
                let (origin, _) = lane.local_coordinates(me.position);
                let (start, stop) = (
                    origin - LANE_PERCEPTION_DISTANCE,
                    origin + LANE_PERCEPTION_DISTANCE,
                );
                let count = ((stop - start) / spacing).ceil().max(0.0) as usize;
                for k in 0..count {
                    let w = crate::vehicle::clip(start + k as f64 * spacing, 0.0, lane.length);
                    let p = lane.position(w, 0.0);
                    if let Some((i, j)) = to_index([p[0] - me.position[0], p[1] - me.position[1]]) {
                        grid[(layer * nx + i) * ny + j] = 1.0;
                    }
                }
            }
            continue;
        }
        for v in road.vehicles.iter().rev() {
            let mut x = value(v, Feature::X);
            let mut y = value(v, Feature::Y);
            if let Some(r) = range_of(Feature::X) {
                x = lmap(x, [-1.0, 1.0], r);
            }
            if let Some(r) = range_of(Feature::Y) {
                y = lmap(y, [-1.0, 1.0], r);
            }
            if let Some((i, j)) = to_index([x, y]) {
                grid[(layer * nx + i) * ny + j] = value(v, f);
            }
        }
    }
    grid.into_iter()
        .map(|mut x| {
            if cfg.clip {
                x = crate::vehicle::clip(x, -1.0, 1.0);
            }
            if cfg.as_image {
                x = ((crate::vehicle::clip(x, -1.0, 1.0) + 1.0) / 2.0 * 255.0).trunc();
            }
            if x.is_nan() { 0.0 } else { x as f32 }
        })
        .collect()
}

/// The observation space of a configuration, as the reference declares it
/// (`KinematicObservation.space`, `OccupancyGridObservation.space`).
///
/// Kinematics: `Box(-inf, inf, [vehicles_count, features])`, even where the
/// values are normalised and clipped. OccupancyGrid: `Box(-inf, inf, [layers, nx, ny])`,
/// or `[0, 255]` as an image (whose values the reference returns as `uint8`). A tuple's
/// parts' spaces, one after the other ([`joined`]).
pub fn space(config: &HighwayConfig) -> BoxSpace<Vec<f32>> {
    space_of(config, &config.observation)
}

/// The space of `observation` (the config's or a part of it) on the highway of `config`.
pub(crate) fn space_of(
    config: &HighwayConfig,
    observation: &ObservationConfig,
) -> BoxSpace<Vec<f32>> {
    match observation {
        ObservationConfig::TupleObservation(t) => joined(
            t.observation_configs
                .iter()
                .map(|part| space_of(config, part)),
        ),
        ObservationConfig::MultiAgentObservation(_) => {
            space_of(config, &observation.for_agents(config.controlled_vehicles))
        }
        ObservationConfig::Kinematics(k) | ObservationConfig::ExitObservation(k) => {
            BoxSpace::uniform(
                f32::NEG_INFINITY,
                f32::INFINITY,
                vec![k.vehicles_count, k.features.len()],
            )
        }
        ObservationConfig::OccupancyGrid(g) => {
            let [nx, ny] = g.grid_shape();
            let shape = vec![g.features.len(), nx, ny];
            if g.as_image {
                BoxSpace::uniform(0.0, 255.0, shape)
            } else {
                BoxSpace::uniform(f32::NEG_INFINITY, f32::INFINITY, shape)
            }
        }
        ObservationConfig::TimeToCollision(t) => {
            let rows = ttc_speed_rows(config.action.target_speeds.len());
            let cells = t.time_cells(config.policy_frequency);
            BoxSpace::uniform(0.0, 1.0, vec![rows, TTC_LANES, cells])
        }
        ObservationConfig::GrayscaleObservation(g) => grayscale_space(g),
    }
}

/// Observe with each part of `observation` in turn (itself when it is not a tuple):
/// `part(k, leaf, stack)` observes the `k`-th leaf with its stack of pictures, and the
/// values are the parts' one after the other.
pub fn observe_parts(
    observation: &ObservationConfig,
    frames: &mut [FrameStack],
    mut part: impl FnMut(usize, &ObservationConfig, &mut FrameStack) -> Vec<f32>,
) -> Vec<f32> {
    if !matches!(observation, ObservationConfig::TupleObservation(_)) {
        return part(0, observation, &mut frames[0]);
    }
    let mut out = Vec::new();
    for (k, (leaf, stack)) in observation.leaves().into_iter().zip(frames).enumerate() {
        out.extend(part(k, leaf, stack));
    }
    out
}

/// How an observation's flat values split into its parts: Python's `Tuple` of arrays for
/// a TupleObservation, one array otherwise.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Layout {
    /// One array of this shape; `image` when its values are whole levels 0..=255, which
    /// cross to Python as `uint8` (a GrayscaleObservation, an OccupancyGrid `as_image`).
    Part {
        /// The array's shape.
        shape: Vec<usize>,
        /// Whether it crosses as `uint8`.
        image: bool,
    },
    /// A tuple of these, in order.
    Tuple(Vec<Layout>),
}

impl Layout {
    /// The layout of `observation`, each part shaped by its space (`space_of_part`).
    pub fn of(
        observation: &ObservationConfig,
        space_of_part: &dyn Fn(&ObservationConfig) -> BoxSpace<Vec<f32>>,
    ) -> Layout {
        match observation {
            ObservationConfig::TupleObservation(t) => Layout::Tuple(
                t.observation_configs
                    .iter()
                    .map(|part| Layout::of(part, space_of_part))
                    .collect(),
            ),
            leaf => Layout::Part {
                shape: space_of_part(leaf).shape().to_vec(),
                image: matches!(leaf, ObservationConfig::GrayscaleObservation(_))
                    || matches!(leaf, ObservationConfig::OccupancyGrid(g) if g.as_image),
            },
        }
    }

    /// Values in the whole observation.
    pub fn len(&self) -> usize {
        match self {
            Layout::Part { shape, .. } => shape.iter().product(),
            Layout::Tuple(parts) => parts.iter().map(Layout::len).sum(),
        }
    }

    /// Whether the observation has no values.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// The space of a TupleObservation in Rust: its parts' values one after the other, flat,
/// each within its part's bounds (Python splits them back into a `Tuple` of the parts).
pub fn joined(parts: impl IntoIterator<Item = BoxSpace<Vec<f32>>>) -> BoxSpace<Vec<f32>> {
    let (mut low, mut high) = (Vec::new(), Vec::new());
    for part in parts {
        low.extend_from_slice(part.low());
        high.extend_from_slice(part.high());
    }
    let n = low.len();
    BoxSpace::new(low, high, vec![n])
}

/// A GrayscaleObservation's space: `Box(0, 255, [stack_size, width, height])`, whose
/// values cross to Python as `uint8`.
pub fn grayscale_space(g: &GrayscaleConfig) -> BoxSpace<Vec<f32>> {
    BoxSpace::uniform(0.0, 255.0, g.shape().to_vec())
}

/// The window of a GrayscaleObservation: its own size, its scale and centring, else the
/// env's (`GrayscaleObservation.__init__`'s viewer config).
pub fn grayscale_view(g: &GrayscaleConfig, scaling: f64, centering_position: [f64; 2]) -> View {
    View {
        width: g.observation_shape[0],
        height: g.observation_shape[1],
        scaling: g.scaling_or(scaling),
        centering_position: g.centering_position.unwrap_or(centering_position),
    }
}

/// The pictures of a GrayscaleObservation (`GrayscaleObservation.obs`): all zero after a
/// reset, each observation rolling them one picture towards the front and putting the new
/// one last. Kept as a ring of gray levels, so a picture is written once.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FrameStack {
    levels: Vec<u8>,
    /// Levels in one picture.
    picture: usize,
    /// The slot the next picture goes into (the oldest).
    next: usize,
}

impl FrameStack {
    /// Zero pictures for an observation that is not a tuple (none for another type than
    /// GrayscaleObservation).
    pub fn new(leaf: &ObservationConfig) -> Self {
        match leaf {
            ObservationConfig::GrayscaleObservation(g) => FrameStack {
                levels: vec![0; g.stack_size * g.picture_values()],
                picture: g.picture_values(),
                next: 0,
            },
            _ => FrameStack::default(),
        }
    }

    /// One stack per part of `observation` ([`ObservationConfig::leaves`]), all zero.
    pub fn for_parts(observation: &ObservationConfig) -> Vec<FrameStack> {
        observation
            .leaves()
            .into_iter()
            .map(FrameStack::new)
            .collect()
    }

    /// Draw the newest picture into the ring with `draw` (given the slot to fill), and
    /// return the whole stack, oldest first.
    pub fn push(&mut self, draw: impl FnOnce(&mut [u8])) -> Vec<f32> {
        let n = self.picture;
        let slots = self.levels.len().checked_div(n).unwrap_or(0);
        if slots == 0 {
            return Vec::new();
        }
        let slot = self.next;
        draw(&mut self.levels[slot * n..(slot + 1) * n]);
        self.next = (slot + 1) % slots;
        let mut out = Vec::with_capacity(self.levels.len());
        let (newer, older) = self.levels.split_at(self.next * n);
        out.extend(older.iter().map(|&v| f32::from(v)));
        out.extend(newer.iter().map(|&v| f32::from(v)));
        out
    }
}

/// Lanes of a TimeToCollision observation: the ego's and one each side.
pub const TTC_LANES: usize = 3;

/// Speed rows of a TimeToCollision observation: the ego's target speed and one each side,
/// as the reference's repeat-and-slice gives them (2 with a single target speed, whose one
/// row is repeated once).
pub fn ttc_speed_rows(target_speeds: usize) -> usize {
    if target_speeds == 1 { 2 } else { 3 }
}

/// The TimeToCollision observation (`TimeToCollisionObservation.observe` over
/// `compute_ttc_grid`): for each target speed of the ego and each lane of its road, 1 where
/// a vehicle would be met at that time cell (0.5 half a car length either side), the
/// speeds and lanes next to the ego's sliced out, lanes off the road padded with ones.
/// On the one straight road every vehicle is on a road connected to the ego's, with as
/// many lanes, so each marks its own lane.
pub fn time_to_collision(
    road: &Road,
    ego: usize,
    cfg: &TimeToCollisionConfig,
    policy_frequency: u32,
) -> Vec<f32> {
    let v = &road.vehicles[ego];
    let speeds = &v.target_speeds;
    let (n_speeds, n_lanes) = (speeds.len(), road.network.lanes_count());
    let cells = cfg.time_cells(policy_frequency);
    let quantum = 1.0 / f64::from(policy_frequency);
    let mut grid = vec![0.0f64; n_speeds * n_lanes * cells];
    let dir = v.direction();
    let margin = LENGTH / 2.0 + LENGTH / 2.0;
    for (s, &ego_speed) in speeds.iter().enumerate() {
        for (j, other) in road.vehicles.iter().enumerate() {
            if j == ego || ego_speed == other.speed {
                continue;
            }
            let other_dir = other.direction();
            let projected = other.speed * (other_dir[0] * dir[0] + other_dir[1] * dir[1]);
            let lane = other.lane_index.id();
            for (m, cost) in [(0.0, 1.0), (-margin, 0.5), (margin, 0.5)] {
                let distance = v.lane_distance_to(other, &road.network) + m;
                let ttc = distance / not_zero(ego_speed - projected);
                if ttc < 0.0 || lane >= n_lanes {
                    continue;
                }
                let t = ttc / quantum;
                for time in [t.trunc(), t.ceil()] {
                    if time >= 0.0 && time < cells as f64 {
                        let cell = &mut grid[(s * n_lanes + lane) * cells + time as usize];
                        *cell = cell.max(cost);
                    }
                }
            }
        }
    }
    ttc_window(
        &grid,
        [n_speeds, n_lanes, cells],
        v.speed_index,
        v.lane_index.id(),
    )
}

/// The observation's window of a TimeToCollision grid of `[speeds, lanes, cells]`
/// (`TimeToCollisionObservation.observe`): the lanes padded with ones either side, the
/// lowest and highest speed rows repeated, then the ego's speed and lane and their
/// neighbours.
fn ttc_window(
    grid: &[f64],
    [n_speeds, n_lanes, cells]: [usize; 3],
    speed_index: usize,
    lane_id: usize,
) -> Vec<f32> {
    // Pad the lanes with ones either side and take the ego's lane and its neighbours.
    let value = |s: usize, padded_lane: usize, t: usize| -> f64 {
        if (n_lanes..2 * n_lanes).contains(&padded_lane) {
            grid[(s * n_lanes + padded_lane - n_lanes) * cells + t]
        } else {
            1.0
        }
    };
    // Repeat the lowest and highest speed rows `n_speeds` more times (once, for a single
    // speed) and take the ego's speed row and its neighbours.
    let repeated = if n_speeds == 1 { 1 } else { 1 + n_speeds };
    let source_row = |p: usize| -> usize {
        if n_speeds == 1 || p < repeated {
            0
        } else if p < repeated + n_speeds - 2 {
            p - repeated + 1
        } else {
            n_speeds - 1
        }
    };
    let rows = ttc_speed_rows(n_speeds);
    let first_row = n_speeds + speed_index - 1;
    let first_lane = n_lanes + lane_id - 1;
    let mut out = Vec::with_capacity(rows * TTC_LANES * cells);
    for r in 0..rows {
        let s = source_row(first_row + r);
        for c in 0..TTC_LANES {
            for t in 0..cells {
                out.push(value(s, first_lane + c, t) as f32);
            }
        }
    }
    out
}
