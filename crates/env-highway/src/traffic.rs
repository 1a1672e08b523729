//! The road with its vehicles (`road/road.py`'s `Road`): one simulation frame
//! (every vehicle acts, every vehicle steps, pairwise collisions), neighbour search
//! and the close-vehicles query of the observation; IDM and MOBIL (`behavior`) applied to
//! each traffic vehicle with its neighbours (`IDMVehicle.act`).
//!
//! Vehicles keep the reference's road order (it decides tie-breaks and the order of
//! collision pairs); a second array keeps their indices sorted by longitudinal
//! position so that neighbour and collision queries look only at nearby vehicles.
//! Every lane of the highway starts at x = 0 and points along +x, so a vehicle's
//! longitudinal coordinate on any lane is exactly its x.

use crate::behavior::{
    ACC_MAX, LANE_CHANGE_DELAY, LANE_CHANGE_MAX_BRAKING_IMPOSED, LANE_CHANGE_MIN_ACC_GAIN,
    POLITENESS, acceleration, accelerations, desired_gap, do_every, max_desired_gap,
};
use crate::collision::is_colliding;
use crate::road::{LaneIndex, RoadNetwork};
use crate::vehicle::{MAX_STEERING_ANGLE, MetaAction, Vehicle, VehicleKind, clip, diagonal};

/// Lateral margin beyond a lane's half-width within which a vehicle counts as on the
/// lane for the neighbour search \[m\] (`Road.neighbour_vehicles`: `on_lane(..., margin=1)`).
const NEIGHBOUR_LANE_MARGIN: f64 = 1.0;
/// Extra distance kept by the broad phases so that rounding can never hide a candidate \[m\].
const BROAD_PHASE_MARGIN: f64 = 1.0;

/// The order of the index: by x, then road index; a NaN x before every number
/// (and NaNs kept in the order they had).
#[inline]
fn key_less(a: (f64, usize), b: (f64, usize)) -> bool {
    a.0 < b.0 || (a.0 == b.0 && a.1 < b.1) || (a.0.is_nan() && !b.0.is_nan())
}

/// Sort the index keys by [`key_less`], stably.
///
/// Between two frames the order barely changes, and an insertion sort is linear in
/// the keys plus the moves; when the moves exceed a few per key (the first build, a
/// scene listed in any order, a pile-up) a merge sort takes over from where the
/// insertion sort stopped. Both are stable, so NaN keys keep their order either way
/// and the result is the same.
fn sort_keys(keys: &mut [(f64, usize)]) {
    let mut moves_left = 4 * keys.len() + 64;
    for i in 1..keys.len() {
        let key = keys[i];
        let mut j = i;
        while j > 0 && key_less(key, keys[j - 1]) {
            if moves_left == 0 {
                keys[j] = key;
                keys.sort_by(|&a, &b| {
                    if key_less(a, b) {
                        std::cmp::Ordering::Less
                    } else if key_less(b, a) {
                        std::cmp::Ordering::Greater
                    } else {
                        std::cmp::Ordering::Equal
                    }
                });
                return;
            }
            moves_left -= 1;
            keys[j] = keys[j - 1];
            j -= 1;
        }
        keys[j] = key;
    }
}

/// A road network and the vehicles driving on it.
///
/// [`Road::act`] and [`Road::step`] keep the longitudinal index up to date; after
/// changing `vehicles` from outside, call [`Road::reindex`] before querying
/// neighbours or close vehicles directly (when the number of vehicles changed,
/// the queries notice and scan every vehicle instead).
#[derive(Debug, Clone, PartialEq)]
pub struct Road {
    /// The lanes.
    pub network: RoadNetwork,
    /// The vehicles, in road order.
    pub vehicles: Vec<Vehicle>,
    /// (x, road index) of every vehicle, sorted.
    order: Vec<(f64, usize)>,
    /// Per lane, the vehicles that count as on it for the neighbour search
    /// (within 1 m beyond the half-width), sorted as `order`.
    lane_members: Vec<Vec<(f64, usize)>>,
    /// The positions the index was built from.
    indexed_positions: Vec<[f64; 2]>,
    /// Where each vehicle sits in the member list of its own lane, if it is a member.
    own_lane_rank: Vec<Option<usize>>,
    /// Where each vehicle sits in `order`.
    rank: Vec<usize>,
    /// The y of each entry of `order` (its x is in the entry).
    order_y: Vec<f64>,
    /// The vehicles at a non-finite position, in road order.
    wild: Vec<usize>,
    /// The largest speed magnitude at the last [`Road::act`] \[m/s\]: bounds the gaps
    /// the lane-change abort looks at.
    max_abs_speed: f64,
}

impl Road {
    /// A road with the given vehicles, in road order.
    pub fn new(network: RoadNetwork, vehicles: Vec<Vehicle>) -> Self {
        let mut road = Road {
            network,
            vehicles,
            order: Vec::new(),
            lane_members: Vec::new(),
            indexed_positions: Vec::new(),
            own_lane_rank: Vec::new(),
            rank: Vec::new(),
            order_y: Vec::new(),
            wild: Vec::new(),
            max_abs_speed: 0.0,
        };
        road.reindex();
        road
    }

    /// Rebuild the longitudinal index; call after moving vehicles from outside.
    pub fn reindex(&mut self) {
        for v in &mut self.vehicles {
            v.refresh_direction();
        }
        let unchanged = self.indexed_positions.len() == self.vehicles.len()
            && self
                .indexed_positions
                .iter()
                .zip(&self.vehicles)
                .all(|(p, v)| {
                    p[0].to_bits() == v.position[0].to_bits()
                        && p[1].to_bits() == v.position[1].to_bits()
                });
        if unchanged {
            return;
        }
        self.indexed_positions.clear();
        self.indexed_positions
            .extend(self.vehicles.iter().map(|v| v.position));
        if self.order.len() != self.vehicles.len() {
            self.order = (0..self.vehicles.len()).map(|k| (0.0, k)).collect();
        }
        for key in &mut self.order {
            key.0 = self.vehicles[key.1].position[0];
        }
        sort_keys(&mut self.order);
        self.rank.resize(self.vehicles.len(), 0);
        self.order_y.clear();
        for (p, key) in self.order.iter().enumerate() {
            self.rank[key.1] = p;
            self.order_y.push(self.vehicles[key.1].position[1]);
        }
        self.wild.clear();
        let finite = |v: &Vehicle| v.position.iter().all(|c| c.is_finite());
        let wild = self.vehicles.iter().enumerate().filter(|(_, v)| !finite(v));
        self.wild.extend(wild.map(|(k, _)| k));
        let lanes = self.network.lanes();
        self.lane_members.resize_with(lanes.len(), Vec::new);
        for members in &mut self.lane_members {
            members.clear();
        }
        self.own_lane_rank.clear();
        self.own_lane_rank.resize(self.vehicles.len(), None);
        for &key in &self.order {
            let v = &self.vehicles[key.1];
            // Membership needs |r| <= 3 m; a lane two ids from the nearest one is at
            // least 6 m away (4 m apart, at most 2 m to the nearest), so only the
            // nearest lane and its neighbours can count the vehicle.
            for l in self.network.lanes_near(v.position, 1) {
                let (lane, members) = (&lanes[l], &mut self.lane_members[l]);
                let (s, r) = lane.local_coordinates(v.position);
                if lane.on_lane_local(s, r, NEIGHBOUR_LANE_MARGIN) {
                    if v.lane_index.0 == l {
                        self.own_lane_rank[key.1] = Some(members.len());
                    }
                    members.push(key);
                }
            }
        }
    }

    /// The vehicles with `x0 < x <= x1`, from the index when it is up to date, in
    /// longitudinal order; `None` when it is not (the caller then scans every vehicle).
    pub(crate) fn vehicles_between(
        &self,
        x0: f64,
        x1: f64,
    ) -> Option<impl Iterator<Item = usize> + '_> {
        if self.order.len() != self.vehicles.len()
            || self.indexed_positions.len() != self.vehicles.len()
        {
            return None;
        }
        // NaN keys sort first, and are not above x0.
        let start = self
            .order
            .partition_point(|key| key.0.is_nan() || key.0 <= x0);
        Some(
            self.order[start..]
                .iter()
                .take_while(move |key| key.0 <= x1)
                .map(|key| key.1),
        )
    }

    /// The largest speed magnitude at the last [`Road::act`] \[m/s\].
    pub(crate) fn max_abs_speed(&self) -> f64 {
        self.max_abs_speed
    }

    /// Vehicle indices sorted by longitudinal position.
    pub fn longitudinal_order(&self) -> impl Iterator<Item = usize> + '_ {
        self.order.iter().map(|key| key.1)
    }

    /// The vehicles ahead of and behind vehicle `i` on `lane_index`
    /// (`Road.neighbour_vehicles`): a vehicle counts as on the lane within 1 m
    /// beyond the lane's half-width; among equal positions the front is the last
    /// in road order and the rear the first.
    pub fn neighbour_vehicles(
        &self,
        i: usize,
        lane_index: LaneIndex,
    ) -> (Option<usize>, Option<usize>) {
        if self.order.len() != self.vehicles.len() {
            return self.neighbour_vehicles_scan(i, lane_index);
        }
        let lane = self.network.lane(lane_index);
        let s = lane.local_coordinates(self.vehicles[i].position).0;
        // Only the lane's members; the longitudinal coordinate on every lane is x.
        let members = &self.lane_members[lane_index.0];
        // The usual query is a vehicle's own lane: start from its own rank there
        // (checked, so a changed lane index falls back to the binary search).
        let rank = self.own_lane_rank.get(i).copied().flatten().filter(|&p| {
            self.vehicles[i].lane_index == lane_index && members.get(p).is_some_and(|k| k.1 == i)
        });
        let start = match rank {
            Some(mut p) => {
                while p > 0 && members[p - 1].0 == s {
                    p -= 1;
                }
                p
            }
            None => members.partition_point(|key| key.0 < s),
        };
        let mut front: Option<(f64, usize)> = None;
        for &key in &members[start..] {
            if let Some(f) = front
                && key.0 != f.0
            {
                break;
            }
            if key.1 != i {
                front = Some(key);
            }
        }
        let mut rear: Option<(f64, usize)> = None;
        for &key in members[..start].iter().rev() {
            if let Some(r) = rear
                && key.0 != r.0
            {
                break;
            }
            rear = Some(key);
        }
        let (front, rear) = (front.map(|f| f.1), rear.map(|r| r.1));
        (front, rear)
    }

    /// [`Road::neighbour_vehicles`] as the reference computes it: one pass over all
    /// vehicles in road order (used when the index is out of date, and by the tests).
    pub fn neighbour_vehicles_scan(
        &self,
        i: usize,
        lane_index: LaneIndex,
    ) -> (Option<usize>, Option<usize>) {
        let lane = self.network.lane(lane_index);
        let s = lane.local_coordinates(self.vehicles[i].position).0;
        let mut front: Option<(f64, usize)> = None;
        let mut rear: Option<(f64, usize)> = None;
        for (k, v) in self.vehicles.iter().enumerate() {
            if k == i {
                continue;
            }
            let (sv, rv) = lane.local_coordinates(v.position);
            if !lane.on_lane_local(sv, rv, NEIGHBOUR_LANE_MARGIN) {
                continue;
            }
            if s <= sv && front.is_none_or(|(fs, _)| sv <= fs) {
                front = Some((sv, k));
            }
            if sv < s && rear.is_none_or(|(rs, _)| sv > rs) {
                rear = Some((sv, k));
            }
        }
        (front.map(|f| f.1), rear.map(|r| r.1))
    }

    /// The vehicles within `distance` of vehicle `i` (`Road.close_objects_to`), at most
    /// `count`, sorted by longitudinal distance (ties in road order) when `sort`;
    /// vehicles more than two lengths behind are left out unless `see_behind`.
    pub fn close_vehicles_to(
        &self,
        i: usize,
        distance: f64,
        count: Option<usize>,
        see_behind: bool,
        sort: bool,
    ) -> Vec<usize> {
        let me = &self.vehicles[i];
        let lo = me.position[0] - distance - BROAD_PHASE_MARGIN;
        let hi = me.position[0] + distance + BROAD_PHASE_MARGIN;
        let indexed = self.order.len() == self.vehicles.len();
        let candidates: Vec<usize> = if indexed {
            let start = self.order.partition_point(|key| key.0 < lo);
            self.order[start..]
                .iter()
                .take_while(|key| key.0 <= hi)
                .map(|key| key.1)
                .collect()
        } else {
            (0..self.vehicles.len()).collect()
        };
        let mut found: Vec<(f64, usize)> = Vec::new();
        for k in candidates {
            let v = &self.vehicles[k];
            let dx = v.position[0] - me.position[0];
            let dy = v.position[1] - me.position[1];
            let within = (dx * dx + dy * dy).sqrt() < distance;
            if !within || k == i {
                continue;
            }
            let lane_distance = me.lane_distance_to(v, &self.network);
            if see_behind || -2.0 * crate::vehicle::LENGTH < lane_distance {
                found.push((lane_distance.abs(), k));
            }
        }
        if sort {
            found.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        } else {
            found.sort_by_key(|f| f.1);
        }
        let mut out: Vec<usize> = found.into_iter().map(|f| f.1).collect();
        if let Some(count) = count
            && count > 0
        {
            out.truncate(count);
        }
        out
    }

    /// Apply a high-level action to the controlled vehicle `i`.
    pub fn apply_meta_action(&mut self, i: usize, action: MetaAction) {
        let network = &self.network;
        self.vehicles[i].apply_meta_action(network, action);
    }

    /// Every vehicle decides its command, in road order (`Road.act`).
    pub fn act(&mut self) {
        self.reindex();
        self.max_abs_speed = self
            .vehicles
            .iter()
            .map(|v| v.speed.abs())
            .fold(0.0, f64::max);
        for i in 0..self.vehicles.len() {
            match self.vehicles[i].kind {
                VehicleKind::Mdp => {
                    let network = &self.network;
                    self.vehicles[i].controlled_act(network);
                }
                VehicleKind::Idm => self.idm_act(i),
            }
        }
    }

    /// Every vehicle moves by `dt`, then all pairs are checked for collisions in
    /// road order (`Road.step`).
    pub fn step(&mut self, dt: f64) {
        for v in &mut self.vehicles {
            v.step(dt, &self.network);
        }
        self.reindex();
        self.handle_collisions(dt);
    }

    /// The vehicles `j > i` in road order that vehicle `i` can possibly touch within
    /// `dt` (the reference tests every pair), into `out`, in road order.
    ///
    /// The reference's test of a pair `(i, j)` first rejects `j` further than the
    /// diagonal plus `i`'s travel over `dt`; the reach adds a margin. The partners
    /// are the vehicles within reach of `i` in x, found on both sides of `i` in the
    /// index, less those further than the reach in y. A vehicle at a non-finite
    /// position can make the distance NaN, which the check lets through and the
    /// rectangle test may find touching at any distance: it pairs with every vehicle.
    fn collision_partners(&self, i: usize, dt: f64, out: &mut Vec<usize>) {
        out.clear();
        let me = &self.vehicles[i];
        let flagged = |j: usize| me.check_collisions || self.vehicles[j].check_collisions;
        if self.wild.binary_search(&i).is_ok() {
            out.extend((i + 1..self.vehicles.len()).filter(|&j| flagged(j)));
            return;
        }
        let p = self.rank[i];
        let reach = diagonal() + me.speed * dt + BROAD_PHASE_MARGIN;
        let (x, y) = (self.order[p].0, self.order_y[p]);
        // `a > b` is false when either is NaN: a NaN speed's reach takes in everyone.
        let beyond = |distance: f64| distance > reach;
        // Only `j > i` is kept; the index's y saves a look at the vehicles that are far.
        let mut take = |q: usize| {
            let j = self.order[q].1;
            if j > i && !beyond((self.order_y[q] - y).abs()) && flagged(j) {
                out.push(j);
            }
        };
        let n = self.order.len();
        let mut q = p + 1;
        while q < n && !beyond(self.order[q].0 - x) {
            take(q);
            q += 1;
        }
        let mut q = p;
        while q > 0 && !beyond(x - self.order[q - 1].0) {
            take(q - 1);
            q -= 1;
        }
        let first_wild = self.wild.partition_point(|&j| j <= i);
        out.extend(self.wild[first_wild..].iter().filter(|&&j| flagged(j)));
        out.sort_unstable();
        out.dedup();
    }

    /// The pairs `(i, j)`, `i < j` in road order, that the reference would test and
    /// that can possibly touch, in the reference's order.
    #[cfg(test)]
    fn collision_candidates(&self, dt: f64) -> Vec<(usize, usize)> {
        let mut pairs = Vec::new();
        let mut partners = Vec::new();
        for i in 0..self.vehicles.len() {
            self.collision_partners(i, dt, &mut partners);
            pairs.extend(partners.iter().map(|&j| (i, j)));
        }
        pairs
    }

    /// Every pair that can touch, tested in the reference's order: `(i, j)`, `i < j`,
    /// sorted (a later impact on a vehicle replaces an earlier one).
    fn handle_collisions(&mut self, dt: f64) {
        let mut partners = Vec::new();
        for i in 0..self.vehicles.len() {
            self.collision_partners(i, dt, &mut partners);
            for &j in &partners {
                let test = is_colliding(&self.vehicles[i], &self.vehicles[j], dt);
                if test.will_intersect
                    && let Some(t) = test.translation
                {
                    self.vehicles[i].impact = Some([t[0] / 2.0, t[1] / 2.0]);
                    self.vehicles[j].impact = Some([-t[0] / 2.0, -t[1] / 2.0]);
                }
                if test.intersecting {
                    self.vehicles[i].crashed = true;
                    self.vehicles[j].crashed = true;
                }
            }
        }
    }
}

/// The traffic's behaviour on this road: IDM and MOBIL (`behavior`'s models) applied to
/// each vehicle with the neighbours this road finds (`IDMVehicle.act`).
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
        let nearby = max_desired_gap(
            crate::geometry::IdmParams::HIGHWAY_ENV,
            me.speed,
            self.max_abs_speed(),
        )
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
            let d_star = desired_gap(&self.network, me, v);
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
    use rl_core::rand::RngExt as _;

    fn road(positions: &[[f64; 2]]) -> Road {
        let net = RoadNetwork::highway(3);
        let vehicles = positions
            .iter()
            .map(|&p| Vehicle::new_idm(&net, p, 0.0, 20.0))
            .collect();
        Road::new(net, vehicles)
    }

    #[test]
    fn indexed_neighbour_search_matches_the_all_pairs_scan() {
        let mut positions = Vec::new();
        let mut rng = rl_core::rng_from_seed(5);
        for _ in 0..60 {
            // Coarse positions make ties and lane-straddling vehicles common.
            let x = (rng.random_range(0..40) as f64) * 2.5;
            let y = (rng.random_range(0..17) as f64) * 0.5;
            positions.push([x, y]);
        }
        let road = road(&positions);
        for i in 0..positions.len() {
            for lane in 0..3 {
                assert_eq!(
                    road.neighbour_vehicles(i, LaneIndex(lane)),
                    road.neighbour_vehicles_scan(i, LaneIndex(lane)),
                    "vehicle {i} lane {lane}"
                );
            }
        }
    }

    #[test]
    fn the_broad_phase_keeps_every_pair_that_can_touch() {
        use crate::collision::is_colliding;
        let mut rng = rl_core::rng_from_seed(9);
        let mut touching = 0;
        for round in 0..20 {
            let net = RoadNetwork::highway(3);
            let mut vehicles: Vec<Vehicle> = (0..40)
                .map(|_| {
                    let p = [rng.random_range(0.0..80.0), rng.random_range(-2.0..10.0)];
                    let mut v = Vehicle::new_idm(
                        &net,
                        p,
                        rng.random_range(-0.5..0.5),
                        rng.random_range(-5.0..40.0),
                    );
                    v.check_collisions = rng.random_range(0..4) > 0;
                    v
                })
                .collect();
            // A vehicle at a NaN x or y touches everything in the rectangle test, two
            // at an infinite y may touch at any x; a NaN speed lets the distance pass.
            let (k, l) = (rng.random_range(0..20), rng.random_range(20..40));
            match round % 5 {
                0 => vehicles[k].position[0] = f64::NAN,
                1 => vehicles[k].position[1] = f64::NAN,
                2 => vehicles[k].speed = f64::NAN,
                3 => {
                    vehicles[k].position = [0.0, f64::INFINITY];
                    vehicles[l].position = [80.0, f64::INFINITY];
                }
                _ => {}
            }
            let road = Road::new(net, vehicles);
            let dt = 1.0 / 15.0;
            let candidates = road.collision_candidates(dt);
            assert!(
                candidates.windows(2).all(|w| w[0] < w[1]),
                "pairs in road order"
            );
            for i in 0..road.vehicles.len() {
                for j in i + 1..road.vehicles.len() {
                    let (a, b) = (&road.vehicles[i], &road.vehicles[j]);
                    if !(a.check_collisions || b.check_collisions) {
                        continue;
                    }
                    let t = is_colliding(a, b, dt);
                    if t.intersecting || t.will_intersect {
                        touching += 1;
                        assert!(
                            candidates.binary_search(&(i, j)).is_ok(),
                            "round {round}: missed ({i}, {j})"
                        );
                    }
                }
            }
        }
        assert!(
            touching > 100,
            "the scenes are dense enough to test: {touching}"
        );
    }

    /// The index's sort as it was, an insertion sort: what [`sort_keys`] must give.
    fn insertion_sorted(mut keys: Vec<(f64, usize)>) -> Vec<(f64, usize)> {
        for i in 1..keys.len() {
            let key = keys[i];
            let mut j = i;
            while j > 0 && key_less(key, keys[j - 1]) {
                keys[j] = keys[j - 1];
                j -= 1;
            }
            keys[j] = key;
        }
        keys
    }

    #[test]
    fn sorting_the_index_gives_the_insertion_sort_in_every_case() {
        let mut rng = rl_core::rng_from_seed(4);
        let mut merged = 0;
        for round in 0..200 {
            let n = rng.random_range(0..300);
            let mut keys: Vec<(f64, usize)> = (0..n)
                .map(|k| {
                    let x = match rng.random_range(0..20) {
                        0 => f64::NAN,
                        1 => -0.0,
                        2 => 0.0,
                        _ => (rng.random_range(0..50) as f64) * 0.5,
                    };
                    (x, k)
                })
                .collect();
            if round % 2 == 0 {
                // Nearly sorted, as between two frames.
                keys = insertion_sorted(keys);
                for _ in 0..3 {
                    if n > 1 {
                        let k = rng.random_range(0..n - 1);
                        keys[k].0 += 0.75;
                    }
                }
            }
            let mut sorted = keys.clone();
            sort_keys(&mut sorted);
            let expected = insertion_sorted(keys);
            let bits = |v: &[(f64, usize)]| -> Vec<(u64, usize)> {
                v.iter().map(|k| (k.0.to_bits(), k.1)).collect()
            };
            assert_eq!(bits(&sorted), bits(&expected), "round {round}");
            merged += usize::from(round % 2 == 1 && n > 100);
        }
        assert!(
            merged > 20,
            "{merged} rounds scrambled enough for the merge sort"
        );
    }

    #[test]
    fn queries_on_an_out_of_date_index_fall_back_to_a_scan() {
        let mut road = road(&[[100.0, 0.0], [120.0, 0.0], [90.0, 4.0]]);
        // Fewer vehicles than indexed: no stale index entry is used.
        road.vehicles.truncate(2);
        assert_eq!(road.neighbour_vehicles(0, LaneIndex(0)), (Some(1), None));
        assert_eq!(road.close_vehicles_to(0, 200.0, None, false, true), vec![1]);
        road.reindex();
        // More vehicles than indexed: the newcomer is seen.
        let extra = Vehicle::new_idm(&road.network, [110.0, 0.0], 0.0, 20.0);
        road.vehicles.push(extra);
        assert_eq!(road.neighbour_vehicles(0, LaneIndex(0)), (Some(2), None));
        assert_eq!(
            road.close_vehicles_to(0, 200.0, None, false, true),
            vec![2, 1]
        );
        road.reindex();
        assert_eq!(road.neighbour_vehicles(0, LaneIndex(0)), (Some(2), None));
    }

    #[test]
    fn close_vehicles_are_sorted_and_hide_what_is_behind() {
        let road = road(&[
            [100.0, 0.0],
            [90.0, 4.0],
            [95.0, 0.0],
            [130.0, 8.0],
            [101.0, 4.0],
            [400.0, 0.0],
        ]);
        assert_eq!(
            road.close_vehicles_to(0, 200.0, Some(4), false, true),
            vec![4, 2, 3]
        );
        assert_eq!(
            road.close_vehicles_to(0, 200.0, Some(2), true, true),
            vec![4, 2]
        );
        assert_eq!(
            road.close_vehicles_to(0, 200.0, None, true, true),
            vec![4, 2, 1, 3]
        );
    }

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
