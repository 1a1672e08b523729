//! Traffic behaviour: the Intelligent Driver Model and the MOBIL lane-change model (`vehicle/behavior.py`).

use crate::road::{LaneIndex, RoadNetwork, py_mod};
use crate::traffic::Road;
use crate::vehicle::{LENGTH, MAX_STEERING_ANGLE, Vehicle, clip, not_zero};

/// Maximum acceleration \[m/s^2\] (`IDMVehicle.ACC_MAX`).
pub const ACC_MAX: f64 = 6.0;
/// Desired maximum acceleration \[m/s^2\] (`COMFORT_ACC_MAX`).
pub const COMFORT_ACC_MAX: f64 = 3.0;
/// Desired maximum deceleration \[m/s^2\] (`COMFORT_ACC_MIN`).
pub const COMFORT_ACC_MIN: f64 = -5.0;
/// Desired jam distance to the front vehicle \[m\] (`DISTANCE_WANTED = 5 + LENGTH`).
pub const DISTANCE_WANTED: f64 = 5.0 + LENGTH;
/// Desired time gap to the front vehicle \[s\] (`TIME_WANTED`).
pub const TIME_WANTED: f64 = 1.5;
/// Default exponent of the velocity term [] (`DELTA`).
pub const DELTA: f64 = 4.0;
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

/// `utils.do_every`: the timer has passed the period.
#[inline]
fn do_every(duration: f64, timer: f64) -> bool {
    duration < timer
}

/// IDM acceleration of `ego` behind `front` (`IDMVehicle.acceleration`), with the
/// exponent `delta` of the vehicle doing the reasoning (not necessarily `ego`).
pub fn acceleration(
    network: &RoadNetwork,
    delta: f64,
    ego: Option<&Vehicle>,
    front: Option<&Vehicle>,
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
fn free_road_acceleration(network: &RoadNetwork, delta: f64, ego: &Vehicle) -> f64 {
    let speed_limit = network.lane(ego.lane_index).speed_limit;
    let ego_target_speed = clip(ego.target_speed, 0.0, speed_limit);
    let speed = if 0.0 > ego.speed { 0.0 } else { ego.speed };
    COMFORT_ACC_MAX * (1.0 - (speed / not_zero(ego_target_speed).abs()).powf(delta))
}

/// The IDM acceleration from its free-road term, minus the interaction with `front`.
#[inline]
fn with_front(network: &RoadNetwork, free: f64, ego: &Vehicle, front: Option<&Vehicle>) -> f64 {
    let mut acc = free;
    if let Some(front) = front {
        let d = ego.lane_distance_to(front, network);
        let ratio = desired_gap(ego, front) / not_zero(d);
        acc -= COMFORT_ACC_MAX * (ratio * ratio);
    }
    acc
}

/// [`acceleration`] for several fronts of one ego, sharing the free-road term.
#[inline]
fn accelerations<const N: usize>(
    network: &RoadNetwork,
    delta: f64,
    ego: Option<&Vehicle>,
    fronts: [Option<&Vehicle>; N],
) -> [f64; N] {
    match ego {
        None => [0.0; N],
        Some(ego) => {
            let free = free_road_acceleration(network, delta, ego);
            fronts.map(|f| with_front(network, free, ego, f))
        }
    }
}

/// Desired gap between `ego` and the vehicle ahead, with projected velocities (`desired_gap`).
pub fn desired_gap(ego: &Vehicle, front: &Vehicle) -> f64 {
    let ab = -COMFORT_ACC_MAX * COMFORT_ACC_MIN;
    let ev = ego.velocity();
    let fv = front.velocity();
    let dir = ego.direction();
    let dv = (ev[0] - fv[0]) * dir[0] + (ev[1] - fv[1]) * dir[1];
    DISTANCE_WANTED + ego.speed * TIME_WANTED + ego.speed * dv / (2.0 * ab.sqrt())
}

/// An upper bound of [`desired_gap`] for an ego at `speed` behind any vehicle of speed
/// magnitude at most `max_abs_speed`, with room for rounding; `None` when not finite.
fn max_desired_gap(speed: f64, max_abs_speed: f64) -> Option<f64> {
    let ab = -COMFORT_ACC_MAX * COMFORT_ACC_MIN;
    let s = speed.abs();
    let gap = DISTANCE_WANTED + s * TIME_WANTED + s * (s + max_abs_speed) / (2.0 * ab.sqrt());
    let bound = gap * 1.01 + 1.0;
    bound.is_finite().then_some(bound)
}

impl Road {
    /// `IDMVehicle.act` for vehicle `i`: MOBIL lane change, lane keeping, IDM on the
    /// current lane (and the target lane during a lane change).
    pub(crate) fn idm_act(&mut self, i: usize) {
        if self.vehicles[i].crashed {
            return;
        }
        self.vehicles[i].follow_road(&self.network);
        if self.vehicles[i].enable_lane_change {
            self.change_lane_policy(i);
        }
        let v = &self.vehicles[i];
        let steering = clip(
            v.steering_control(&self.network, v.target_lane_index),
            -MAX_STEERING_ANGLE,
            MAX_STEERING_ANGLE,
        );
        let get = |k: Option<usize>| k.map(|k| &self.vehicles[k]);
        let (front, _rear) = self.neighbour_vehicles(i, v.lane_index);
        let acc = if v.lane_index != v.target_lane_index {
            let (target_front, _rear) = self.neighbour_vehicles(i, v.target_lane_index);
            let [acc, target_acc] = accelerations(
                &self.network,
                v.delta,
                Some(v),
                [get(front), get(target_front)],
            );
            // Python's min(a, b) keeps a unless b < a.
            if target_acc < acc { target_acc } else { acc }
        } else {
            acceleration(&self.network, v.delta, Some(v), get(front))
        };
        let acc = clip(acc, -ACC_MAX, ACC_MAX);
        let v = &mut self.vehicles[i];
        v.action.steering = steering;
        v.action.acceleration = acc;
    }

    /// `change_lane_policy`: abort an ongoing lane change when someone else is
    /// changing into the same lane just ahead; otherwise, once per
    /// `LANE_CHANGE_DELAY`, ask MOBIL about each side lane.
    fn change_lane_policy(&mut self, i: usize) {
        let me = &self.vehicles[i];
        if me.lane_index != me.target_lane_index {
            let abort = self.lane_change_aborted(i);
            if abort {
                let lane = self.vehicles[i].lane_index;
                self.vehicles[i].target_lane_index = lane;
            }
            return;
        }
        if !do_every(LANE_CHANGE_DELAY, me.timer) {
            return;
        }
        self.vehicles[i].timer = 0.0;
        let lane_index = self.vehicles[i].lane_index;
        for candidate in self.network.side_lanes(lane_index) {
            let me = &self.vehicles[i];
            if !self.network.lane(candidate).is_reachable_from(me.position) {
                continue;
            }
            if me.speed.abs() < 1.0 {
                continue;
            }
            if self.mobil(i, candidate) {
                self.vehicles[i].target_lane_index = candidate;
            }
        }
    }

    /// Whether vehicle `i`, changing lanes, gives way: another vehicle not yet on the
    /// target lane is changing into it ahead of `i`, closer than the desired gap.
    fn lane_change_aborted(&self, i: usize) -> bool {
        let me = &self.vehicles[i];
        let cuts_in = |j: usize| self.cuts_in(i, j);
        // Only vehicles ahead within the largest desired gap can cut in: look them up
        // in the index (every lane starts at x = 0, so the lane distance is the gap in x).
        let nearby = max_desired_gap(me.speed, self.max_abs_speed())
            .map(|gap| (me.position[0], me.position[0] + gap))
            .filter(|(x0, x1)| x0.is_finite() && x1.is_finite())
            .and_then(|(x0, x1)| self.vehicles_between(x0, x1));
        match nearby {
            Some(mut nearby) => nearby.any(cuts_in),
            None => (0..self.vehicles.len()).any(cuts_in),
        }
    }

    /// Whether vehicle `j` cuts in ahead of vehicle `i`, as `change_lane_policy` tests it.
    fn cuts_in(&self, i: usize, j: usize) -> bool {
        let me = &self.vehicles[i];
        let v = &self.vehicles[j];
        let target = me.target_lane_index;
        j != i && v.lane_index != target && v.target_lane_index == target && {
            let d = me.lane_distance_to(v, &self.network);
            let d_star = desired_gap(me, v);
            0.0 < d && d < d_star
        }
    }

    /// MOBIL: change lane when it is safe for the new follower and gains at least
    /// `LANE_CHANGE_MIN_ACC_GAIN` (politeness 0, no route).
    fn mobil(&self, i: usize, lane_index: LaneIndex) -> bool {
        let net = &self.network;
        let me = &self.vehicles[i];
        let delta = me.delta;
        let get = |k: Option<usize>| k.map(|k| &self.vehicles[k]);
        let (new_preceding, new_following) = self.neighbour_vehicles(i, lane_index);
        let (new_preceding, new_following) = (get(new_preceding), get(new_following));
        let [new_following_a, new_following_pred_a] =
            accelerations(net, delta, new_following, [new_preceding, Some(me)]);
        if new_following_pred_a < -LANE_CHANGE_MAX_BRAKING_IMPOSED {
            return false;
        }
        let (old_preceding, old_following) = self.neighbour_vehicles(i, me.lane_index);
        let (old_preceding, old_following) = (get(old_preceding), get(old_following));
        let [self_pred_a, self_a] =
            accelerations(net, delta, Some(me), [new_preceding, old_preceding]);
        let [old_following_a, old_following_pred_a] =
            accelerations(net, delta, old_following, [Some(me), old_preceding]);
        let jerk = self_pred_a - self_a
            + POLITENESS
                * (new_following_pred_a - new_following_a + old_following_pred_a - old_following_a);
        let too_small = jerk < LANE_CHANGE_MIN_ACC_GAIN;
        !too_small
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rl_core::rand::RngExt;

    #[test]
    fn the_lane_change_abort_sees_what_a_scan_of_every_vehicle_sees() {
        let mut rng = rl_core::rng_from_seed(8);
        let (mut aborted, mut kept) = (0, 0);
        for _ in 0..30 {
            let net = RoadNetwork::highway(4);
            let vehicles = (0..80)
                .map(|_| {
                    let p = [rng.random_range(0.0..300.0), rng.random_range(-1.0..13.0)];
                    Vehicle::new_idm(&net, p, 0.0, rng.random_range(-5.0..45.0))
                })
                .collect();
            let mut road = Road::new(net, vehicles);
            // Acting indexes the road and notes the top speed; it moves nobody.
            road.act();
            for v in &mut road.vehicles {
                v.target_lane_index = LaneIndex(rng.random_range(0..4));
            }
            for i in 0..road.vehicles.len() {
                if road.vehicles[i].lane_index == road.vehicles[i].target_lane_index {
                    continue;
                }
                let scan = (0..road.vehicles.len()).any(|j| road.cuts_in(i, j));
                assert_eq!(road.lane_change_aborted(i), scan, "vehicle {i}");
                if scan {
                    aborted += 1;
                } else {
                    kept += 1;
                }
            }
        }
        assert!(aborted > 20 && kept > 20, "{aborted} aborted, {kept} kept");
    }
}
