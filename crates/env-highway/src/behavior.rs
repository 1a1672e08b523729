//! Traffic behaviour: the Intelligent Driver Model and the MOBIL lane-change model as
//! functions of a vehicle and its neighbours, and the IDM vehicle (`vehicle/behavior.py`);
//! `traffic` applies them on the road with the neighbours it finds.

use crate::geometry::{IdmParams, LaneGeometry, Lanes};
use crate::road::py_mod;
use crate::vehicle::{Body, LENGTH, Vehicle, VehicleKind, clip, not_zero};

/// Maximum acceleration \[m/s^2\] (`IDMVehicle.ACC_MAX`).
pub const ACC_MAX: f64 = 6.0;
/// Desired maximum acceleration \[m/s^2\] (`COMFORT_ACC_MAX`), unless the road's
/// [`IdmParams`] say otherwise.
pub const COMFORT_ACC_MAX: f64 = IdmParams::HIGHWAY_ENV.comfort_acc_max;
/// Desired maximum deceleration \[m/s^2\] (`COMFORT_ACC_MIN`), unless the road's say
/// otherwise.
pub const COMFORT_ACC_MIN: f64 = IdmParams::HIGHWAY_ENV.comfort_acc_min;
/// Desired jam distance to the front vehicle \[m\] (`DISTANCE_WANTED = 5 + LENGTH`), unless
/// the road's say otherwise.
pub const DISTANCE_WANTED: f64 = IdmParams::HIGHWAY_ENV.distance_wanted;
const _: () = assert!(DISTANCE_WANTED == 5.0 + LENGTH);
/// Desired time gap to the front vehicle \[s\] (`TIME_WANTED`).
pub const TIME_WANTED: f64 = 1.5;
/// Default exponent of the velocity term [] (`DELTA`), every vehicle's until randomised.
pub use crate::vehicle::DELTA;
/// Range of the randomised exponent [] (`DELTA_RANGE`).
pub const DELTA_RANGE: [f64; 2] = [3.5, 4.5];
/// MOBIL politeness [] (`POLITENESS`).
pub const POLITENESS: f64 = 0.0;
/// Minimum acceleration gain for a lane change \[m/s^2\] (`LANE_CHANGE_MIN_ACC_GAIN`).
pub const LANE_CHANGE_MIN_ACC_GAIN: f64 = 0.2;
/// Maximum braking imposed on the new follower \[m/s^2\] (`LANE_CHANGE_MAX_BRAKING_IMPOSED`).
pub const LANE_CHANGE_MAX_BRAKING_IMPOSED: f64 = 2.0;
/// Time between lane-change decisions \[s\] (`LANE_CHANGE_DELAY`).
pub const LANE_CHANGE_DELAY: f64 = 1.0;

/// The lane-change timer of a new IDM vehicle: `(sum(position) * pi) mod LANE_CHANGE_DELAY`.
pub fn initial_timer(position: [f64; 2]) -> f64 {
    py_mod(
        (position[0] + position[1]) * std::f64::consts::PI,
        LANE_CHANGE_DELAY,
    )
}

impl<N: Lanes> Vehicle<N> {
    /// A traffic vehicle (`IDMVehicle`) with its lane-change timer started at
    /// `(sum(position) * pi) mod LANE_CHANGE_DELAY`.
    pub fn new_idm(network: &N, position: [f64; 2], heading: f64, speed: f64) -> Self {
        let mut v = Vehicle::new(VehicleKind::Idm, network, position, heading, speed);
        v.timer = initial_timer(position);
        v
    }
}

/// `utils.do_every`: the timer has passed the period.
#[inline]
pub(crate) fn do_every(duration: f64, timer: f64) -> bool {
    duration < timer
}

/// IDM acceleration of `ego` behind `front` (`IDMVehicle.acceleration`), with the
/// exponent `delta` of the vehicle doing the reasoning (not necessarily `ego`).
pub fn acceleration<N: Lanes, F: Body + ?Sized>(
    network: &N,
    delta: f64,
    ego: Option<&Vehicle<N>>,
    front: Option<&F>,
) -> f64 {
    let Some(ego) = ego else {
        return 0.0;
    };
    with_front(
        network,
        free_road_acceleration(network, delta, ego),
        ego,
        front,
    )
}

/// The free-road term of the IDM: `COMFORT_ACC_MAX (1 - (v / v0)^delta)`.
#[inline]
fn free_road_acceleration<N: Lanes>(network: &N, delta: f64, ego: &Vehicle<N>) -> f64 {
    let speed_limit = network.lane_at(ego.lane_index).limit();
    let ego_target_speed = clip(ego.target_speed, 0.0, speed_limit);
    let speed = if 0.0 > ego.speed { 0.0 } else { ego.speed };
    let ratio = speed / not_zero(ego_target_speed).abs();
    // pow(0, delta) is +0 for delta > 0 and pow(1, delta) is 1 (C99, IEEE 754): a stopped
    // vehicle skips the call, the same bits.
    let power = if ratio == 0.0 && delta > 0.0 {
        0.0
    } else if ratio == 1.0 {
        1.0
    } else {
        ratio.powf(delta)
    };
    network.idm().comfort_acc_max * (1.0 - power)
}

/// The IDM acceleration from its free-road term, minus the interaction with `front`.
#[inline]
fn with_front<N: Lanes, F: Body + ?Sized>(
    network: &N,
    free: f64,
    ego: &Vehicle<N>,
    front: Option<&F>,
) -> f64 {
    let mut acc = free;
    if let Some(front) = front {
        let d = ego.lane_distance_to(front, network);
        let ratio = desired_gap(network, ego, front) / not_zero(d);
        acc -= network.idm().comfort_acc_max * (ratio * ratio);
    }
    acc
}

/// [`acceleration`] for several fronts of one ego, sharing the free-road term.
#[inline]
pub(crate) fn accelerations<N: Lanes, F: Body + ?Sized, const K: usize>(
    network: &N,
    delta: f64,
    ego: Option<&Vehicle<N>>,
    fronts: [Option<&F>; K],
) -> [f64; K] {
    match ego {
        None => [0.0; K],
        Some(ego) => {
            let free = free_road_acceleration(network, delta, ego);
            fronts.map(|f| with_front(network, free, ego, f))
        }
    }
}

/// Desired gap between `ego` and the vehicle ahead, with projected velocities (`desired_gap`).
#[inline]
pub fn desired_gap<N: Lanes>(network: &N, ego: &Vehicle<N>, front: &(impl Body + ?Sized)) -> f64 {
    let idm = network.idm();
    let ab = -idm.comfort_acc_max * idm.comfort_acc_min;
    let ev = ego.velocity();
    let fv = front.moving();
    let dir = ego.direction();
    let dv = (ev[0] - fv[0]) * dir[0] + (ev[1] - fv[1]) * dir[1];
    idm.distance_wanted + ego.speed * TIME_WANTED + ego.speed * dv / (2.0 * ab.sqrt())
}

/// An upper bound of [`desired_gap`] for an ego at `speed` behind any vehicle of speed
/// magnitude at most `max_abs_speed`, with room for rounding; `None` when not finite.
pub(crate) fn max_desired_gap(idm: IdmParams, speed: f64, max_abs_speed: f64) -> Option<f64> {
    let ab = -idm.comfort_acc_max * idm.comfort_acc_min;
    let s = speed.abs();
    let gap = idm.distance_wanted + s * TIME_WANTED + s * (s + max_abs_speed) / (2.0 * ab.sqrt());
    let bound = gap * 1.01 + 1.0;
    bound.is_finite().then_some(bound)
}
