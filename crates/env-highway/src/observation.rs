//! Observations: Kinematics of the nearest vehicles and the bird's-eye OccupancyGrid
//! (`envs/common/observation.py`).

use rl_core::rand::RngExt;
use rl_core::{BoxSpace, Rng};

use crate::config::{
    Feature, KinematicsConfig, ObservationConfig, OccupancyGridConfig, VehicleOrder,
};
use crate::road::{LANE_WIDTH, wrap_to_pi};
use crate::traffic::Road;
use crate::vehicle::{MAX_SPEED, Vehicle};

/// The maximum distance of an observed vehicle \[m\] (`AbstractEnv.PERCEPTION_DISTANCE = 5 MAX_SPEED`).
pub const PERCEPTION_DISTANCE: f64 = 5.0 * MAX_SPEED;

/// How far the `on_road` layer samples each lane ahead of and behind the ego \[m\]
/// (`OccupancyGridObservation.fill_road_layer_by_lanes`: `lane_perception_distance = 100`).
pub const LANE_PERCEPTION_DISTANCE: f64 = 100.0;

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
    if cfg.normalize {
        let defaults;
        let ranges = match &cfg.features_range {
            Some(r) => r,
            None => {
                defaults = default_kinematics_ranges(road.network.lanes_count());
                &defaults
            }
        };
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
/// or `[0, 255]` as an image (whose values the reference returns as `uint8`).
pub fn space(cfg: &ObservationConfig) -> BoxSpace<Vec<f32>> {
    match cfg {
        ObservationConfig::Kinematics(k) => BoxSpace::uniform(
            f32::NEG_INFINITY,
            f32::INFINITY,
            vec![k.vehicles_count, k.features.len()],
        ),
        ObservationConfig::OccupancyGrid(g) => {
            let [nx, ny] = g.grid_shape();
            let shape = vec![g.features.len(), nx, ny];
            if g.as_image {
                BoxSpace::uniform(0.0, 255.0, shape)
            } else {
                BoxSpace::uniform(f32::NEG_INFINITY, f32::INFINITY, shape)
            }
        }
    }
}
