//! Right of way on a regulated road (`road/regulation.py`, `RegulatedRoad`): twice a
//! simulated second, every pair of vehicles is predicted along its route at constant
//! speed for three seconds; where two may meet, the one on the lane of lower priority
//! (or, at equal priority, the one behind) yields, its target speed set to 0, if it is
//! traffic. The ego (`MDPVehicle`) never yields. A yielding vehicle is released at the
//! next regulation step (the reference's `YIELD_DURATION` is 0) and may be told again.
//! The intersection's env regulates its road with it.

use crate::error::{Error, Result};
use crate::geometry::Lanes;
use crate::network::RouteStep;
use crate::vehicle::{LENGTH, VehicleKind, WIDTH};
use crate::world::{NetVehicle, World};

/// Regulation steps per simulated second (`REGULATION_FREQUENCY`).
pub const REGULATION_FREQUENCY: u32 = 2;
/// Regulation steps a vehicle yields before it is released (`YIELD_DURATION`, 0).
pub const YIELD_DURATION: f64 = 0.0;
/// How far ahead conflicts are predicted \[s\] (`is_conflict_possible`'s `horizon`).
pub const HORIZON: f64 = 3.0;
/// The prediction's time step \[s\] (`is_conflict_possible`'s `step`).
pub const PREDICTION_STEP: f64 = 0.25;

/// A predicted trajectory: position and heading at each prediction time.
pub type Trajectory = Vec<([f64; 2], f64)>;

/// When a road regulates: every `int(1 / dt / REGULATION_FREQUENCY)` frames.
#[derive(Debug, Clone, PartialEq)]
pub struct Regulation {
    every: u64,
    frames: u64,
}

impl Regulation {
    /// The regulation of a road simulated at `simulation_frequency` frames per second; an
    /// error below 2 Hz, where the reference's period is 0 frames (it divides by zero).
    pub fn new(simulation_frequency: u32) -> Result<Self> {
        let dt = 1.0 / f64::from(simulation_frequency);
        let every = (1.0 / dt / f64::from(REGULATION_FREQUENCY)) as u64;
        if every == 0 {
            return Err(Error::config(
                "simulation_frequency",
                format!(
                    "a regulated road needs at least {REGULATION_FREQUENCY} frames per second, got {simulation_frequency}"
                ),
            ));
        }
        Ok(Regulation { every, frames: 0 })
    }

    /// Count one frame (`RegulatedRoad.step`, before the road's own step) and enforce the
    /// rules when it is a regulation frame; whether it was.
    pub fn frame(&mut self, world: &mut World) -> bool {
        self.frames += 1;
        let due = self.frames.is_multiple_of(self.every);
        if due {
            enforce_road_rules(world);
        }
        due
    }
}

/// Release the vehicles whose yield is over, then make the lower-priority vehicle of every
/// pair that may meet yield (`enforce_road_rules`), pairs in road order.
pub fn enforce_road_rules(world: &mut World) {
    for v in &mut world.vehicles {
        if let Some(timer) = v.yielding {
            if f64::from(timer) >= YIELD_DURATION * f64::from(REGULATION_FREQUENCY) {
                v.target_speed = world.network.lane_at(v.lane_index).sides.speed_limit;
                v.yielding = None;
            } else {
                v.yielding = Some(timer + 1);
            }
        }
    }
    let predictions: Vec<Option<Trajectory>> = world
        .vehicles
        .iter()
        .map(|v| predict_constant_speed(world, v))
        .collect();
    let n = world.vehicles.len();
    for i in 0..n.saturating_sub(1) {
        for j in i + 1..n {
            let (Some(a), Some(b)) = (&predictions[i], &predictions[j]) else {
                continue;
            };
            if !is_conflict_possible(a, b) {
                continue;
            }
            let y = respect_priorities(world, i, j);
            let v = &mut world.vehicles[y];
            if v.kind == VehicleKind::Idm {
                v.target_speed = 0.0;
                v.yielding = Some(0);
            }
        }
    }
}

/// The prediction times, `np.arange(step, horizon, step)`.
fn prediction_times() -> impl Iterator<Item = f64> {
    let n = ((HORIZON - PREDICTION_STEP) / PREDICTION_STEP).ceil() as usize;
    (0..n).map(|i| PREDICTION_STEP + i as f64 * PREDICTION_STEP)
}

/// Where a vehicle will be, and its heading, at each prediction time if it keeps its
/// speed along its route (its lane without one) (`predict_trajectory_constant_speed`);
/// `None` where the route leaves the network (the reference would raise).
pub fn predict_constant_speed(world: &World, v: &NetVehicle) -> Option<Trajectory> {
    let net = &world.network;
    let s = v.coordinates_on(net, v.lane_index).0;
    let own = [RouteStep {
        from: v.lane_index.from,
        to: v.lane_index.to,
        id: Some(v.lane_index.id),
    }];
    let route: &[RouteStep] = match &v.route {
        Some(r) if !r.is_empty() => r,
        _ => &own,
    };
    let longitudinals = prediction_times().map(|t| s + v.speed * t);
    net.positions_headings_along_route(route, longitudinals, 0.0, v.lane_index)
        .ok()
}

/// Whether two predicted trajectories come within a vehicle length and their enlarged
/// boxes (1.5 lengths by 0.9 widths) touch at some time (`is_conflict_possible`).
pub fn is_conflict_possible(a: &[([f64; 2], f64)], b: &[([f64; 2], f64)]) -> bool {
    a.iter().zip(b).any(|(&(p1, h1), &(p2, h2))| {
        let d = [p2[0] - p1[0], p2[1] - p1[1]];
        if (d[0] * d[0] + d[1] * d[1]).sqrt() > LENGTH {
            return false;
        }
        let (l, w) = (1.5 * LENGTH, 0.9 * WIDTH);
        rotated_rectangles_intersect((p1, l, w, h1), (p2, l, w, h2))
    })
}

/// A rectangle: centre, length, width, angle.
type Rect = ([f64; 2], f64, f64, f64);

/// `utils.rotated_rectangles_intersect`: either has a corner, an edge's middle or its
/// centre inside the other.
fn rotated_rectangles_intersect(r1: Rect, r2: Rect) -> bool {
    has_corner_inside(r1, r2) || has_corner_inside(r2, r1)
}

/// `utils.has_corner_inside`, with `rect_corners(..., include_midpoints=True,
/// include_center=True)`.
fn has_corner_inside((c1, l1, w1, a1): Rect, r2: Rect) -> bool {
    let (hl, hw) = (l1 / 2.0, w1 / 2.0);
    let points = [
        [-hl - 0.0, 0.0 - hw],
        [-hl + 0.0, 0.0 + hw],
        [hl + 0.0, 0.0 + hw],
        [hl - 0.0, 0.0 - hw],
        [0.0, 0.0],
        [-hl, -0.0],
        [hl, 0.0],
        [-0.0, -hw],
        [0.0, hw],
    ];
    let (c, s) = (a1.cos(), a1.sin());
    points.iter().any(|p| {
        let rotated = [c * p[0] + -s * p[1], s * p[0] + c * p[1]];
        point_in_rotated_rectangle([rotated[0] + c1[0], rotated[1] + c1[1]], r2)
    })
}

/// `utils.point_in_rotated_rectangle`, as the reference computes it: the offset from the
/// centre turned by `+angle` (not its inverse) and compared with the half sizes.
fn point_in_rotated_rectangle(point: [f64; 2], (center, length, width, angle): Rect) -> bool {
    let (c, s) = (angle.cos(), angle.sin());
    let d = [point[0] - center[0], point[1] - center[1]];
    let ru = [c * d[0] + -s * d[1], s * d[0] + c * d[1]];
    -length / 2.0 <= ru[0] && ru[0] <= length / 2.0 && -width / 2.0 <= ru[1] && ru[1] <= width / 2.0
}

/// Which of vehicles `i` and `j` yields (`respect_priorities`): the one on the lane of
/// lower priority, or at equal priority the one farther behind along the other's heading.
pub fn respect_priorities(world: &World, i: usize, j: usize) -> usize {
    let priority = |k: usize| {
        world
            .network
            .lane_at(world.vehicles[k].lane_index)
            .sides
            .priority
    };
    let (p1, p2) = (priority(i), priority(j));
    if p1 > p2 {
        j
    } else if p1 < p2 {
        i
    } else {
        let front = |from: usize, to: usize| {
            let (a, b) = (&world.vehicles[from], &world.vehicles[to]);
            let d = [b.position[0] - a.position[0], b.position[1] - a.position[1]];
            a.heading.cos() * d[0] + a.heading.sin() * d[1]
        };
        if front(i, j) > front(j, i) { i } else { j }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_period_is_the_reference_s_and_too_slow_a_road_is_refused() {
        assert_eq!(Regulation::new(15).unwrap().every, 7);
        assert_eq!(Regulation::new(5).unwrap().every, 2);
        assert!(Regulation::new(1).is_err());
        assert_eq!(prediction_times().count(), 11);
        assert_eq!(prediction_times().last(), Some(2.75));
    }

    #[test]
    fn boxes_meet_when_a_corner_or_middle_is_inside() {
        let at = |x: f64, h: f64| ([x, 0.0], 7.5, 1.8, h);
        assert!(rotated_rectangles_intersect(at(0.0, 0.0), at(7.0, 0.0)));
        assert!(!rotated_rectangles_intersect(at(0.0, 0.0), at(8.0, 0.0)));
        // Crossing at right angles through each other's centre.
        assert!(rotated_rectangles_intersect(
            at(0.0, 0.0),
            at(0.0, std::f64::consts::FRAC_PI_2)
        ));
    }
}
