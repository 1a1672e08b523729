//! A road of highway-env's general network with its vehicles and objects (`road/road.py`'s
//! `Road` on any `RoadNetwork`): one simulation frame (every vehicle acts, every vehicle
//! steps, vehicle pairs then vehicles and objects collide), the neighbour search on one lane
//! or across connected lanes, the close-objects query of the observation, and IDM and MOBIL
//! (`behavior`'s models) with routes (`IDMVehicle.act`).
//!
//! The scenarios hold a handful of vehicles and objects, so every query looks at each of
//! them in road order as the reference does; highway-v0's many vehicles have the indexed
//! road of `traffic`.

use smallvec::SmallVec;

use crate::behavior::{
    ACC_MAX, LANE_CHANGE_DELAY, LANE_CHANGE_MAX_BRAKING_IMPOSED, LANE_CHANGE_MIN_ACC_GAIN,
    POLITENESS, acceleration, accelerations, desired_gap, do_every,
};
use crate::collision::is_colliding;
use crate::geometry::Lanes;
use crate::lanes::Lane;
use crate::network::{LaneId, NodeId, RoadNetwork, RouteStep};
use crate::objects::{ObjectKind, RoadObject};
use crate::vehicle::{Body, LENGTH, MAX_STEERING_ANGLE, Vehicle, VehicleKind, clip};

/// A vehicle on the general network.
pub type NetVehicle = Vehicle<RoadNetwork>;

/// Lateral margin beyond a lane's half-width within which a vehicle or object counts as on
/// the lane for the neighbour search \[m\] (`Road.neighbour_vehicles`: `on_lane(..., margin=1)`).
const NEIGHBOUR_LANE_MARGIN: f64 = 1.0;

/// The lanes of a neighbour search with their longitudinal offsets: on the stack for
/// the few that a lane and its connections make.
type SearchLanes<'a> = SmallVec<[(&'a Lane, f64); 6]>;
/// [`SearchLanes`] with each lane's index.
type SearchLaneIds<'a> = SmallVec<[(LaneId, &'a Lane, f64); 6]>;

/// From how many vehicles and objects the decisions of a frame look the neighbours up in
/// per-lane lists rather than scanning every entity each time (measured on the
/// scenarios: exit's 20-odd vehicles gain, merge's and roundabout's handful lose).
const LANE_LISTS_FROM: usize = 12;

/// The vehicles and objects on each lane that one frame's decisions search, with their
/// longitudinal coordinates (`on_lane` within the neighbour margin), vehicles first, in
/// their lists' order; landmarks, which no search sees, are on none. Nothing moves while
/// the vehicles decide, so each lane's list is made once a frame. A scratch buffer, never
/// part of a world's identity.
#[derive(Debug, Default)]
struct LaneMembers {
    /// Whether the frame uses the lists ([`LANE_LISTS_FROM`]).
    active: bool,
    lanes: Vec<(LaneId, Vec<(usize, f64)>)>,
    spare: Vec<Vec<(usize, f64)>>,
}

impl Clone for LaneMembers {
    fn clone(&self) -> Self {
        LaneMembers::default()
    }
}

impl PartialEq for LaneMembers {
    fn eq(&self, _other: &Self) -> bool {
        true
    }
}

impl LaneMembers {
    /// Forgets every lane's list (the entities are about to move).
    fn clear(&mut self) {
        self.spare
            .extend(self.lanes.drain(..).map(|(_, list)| list));
    }

    /// Where the list of lane `index` (which is `on`) is in `lanes`, made on first use.
    fn column(&mut self, world: &World, index: LaneId, on: &Lane) -> usize {
        if let Some(k) = self.lanes.iter().position(|(id, _)| *id == index) {
            return k;
        }
        let mut list = self.spare.pop().unwrap_or_default();
        list.clear();
        let vehicles = world.vehicles.iter().map(|v| Some(v.position));
        let objects = world
            .objects
            .iter()
            .map(|o| (o.kind != ObjectKind::Landmark).then_some(o.position));
        for (e, position) in vehicles.chain(objects).enumerate() {
            if let Some(p) = position
                && let Some((s, _)) = on.on_lane_coordinates(p, NEIGHBOUR_LANE_MARGIN)
            {
                list.push((e, s));
            }
        }
        self.lanes.push((index, list));
        self.lanes.len() - 1
    }
}

/// A vehicle or an object of the world, by its place in its list.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Entity {
    /// `world.vehicles[k]`.
    Vehicle(usize),
    /// `world.objects[k]`.
    Object(usize),
}

/// A road network with the vehicles and objects on it.
#[derive(Debug, Clone, PartialEq)]
pub struct World {
    /// The lanes.
    pub network: RoadNetwork,
    /// The vehicles, in road order.
    pub vehicles: Vec<NetVehicle>,
    /// The objects (obstacles, landmarks), in road order.
    pub objects: Vec<RoadObject>,
    /// Search the lanes that continue and precede a lane for neighbours too
    /// (`neighbour_vehicles_connected_lanes`, the `*-v1` ids).
    pub connected_lanes: bool,
    /// The lanes' entities of the frame being decided.
    lane_members: LaneMembers,
}

impl World {
    /// A world of a network, its vehicles and objects.
    pub fn new(
        network: RoadNetwork,
        vehicles: Vec<NetVehicle>,
        objects: Vec<RoadObject>,
        connected_lanes: bool,
    ) -> Self {
        World {
            network,
            vehicles,
            objects,
            connected_lanes,
            lane_members: LaneMembers::default(),
        }
    }

    /// The vehicle or object as a body (its position and velocity).
    pub fn body(&self, e: Entity) -> &dyn Body {
        match e {
            Entity::Vehicle(k) => &self.vehicles[k],
            Entity::Object(k) => &self.objects[k],
        }
    }

    fn bodies<const K: usize>(&self, es: [Option<Entity>; K]) -> [Option<&dyn Body>; K] {
        es.map(|e| e.map(|e| self.body(e)))
    }

    /// The vehicle of an entity; an object is no vehicle, and the IDM gives it no
    /// acceleration (`acceleration` of a non-`Vehicle` is 0).
    fn vehicle(&self, e: Option<Entity>) -> Option<&NetVehicle> {
        match e {
            Some(Entity::Vehicle(k)) => Some(&self.vehicles[k]),
            _ => None,
        }
    }

    /// Visits the lanes searched for neighbours on `lane`, each with its index and the
    /// offset that brings its longitudinal coordinate into `lane`'s: the lane itself, then
    /// with connected lanes the lane of the same id (or the first) on each road leaving its
    /// end and on each road arriving at its start, in the reference's order.
    #[inline]
    fn each_search_lane<'a>(&'a self, lane: LaneId, mut visit: impl FnMut(LaneId, &'a Lane, f64)) {
        let net = &self.network;
        let own = net.lane_at(lane);
        visit(lane, own, 0.0);
        if !self.connected_lanes {
            return;
        }
        let pick = |lanes: &'_ [Lane]| -> Option<usize> {
            if lane.id < lanes.len() {
                Some(lane.id)
            } else if !lanes.is_empty() {
                Some(0)
            } else {
                None
            }
        };
        for next in net.next_nodes(lane.to) {
            let lanes = net.lanes(lane.to, next);
            if let Some(id) = pick(lanes) {
                let index = LaneId {
                    from: lane.to,
                    to: next,
                    id,
                };
                visit(index, &lanes[id], own.length());
            }
        }
        for &origin in net.incoming(lane.from) {
            let lanes = net.lanes(origin, lane.from);
            if let Some(id) = pick(lanes) {
                let index = LaneId {
                    from: origin,
                    to: lane.from,
                    id,
                };
                visit(index, &lanes[id], -lanes[id].length());
            }
        }
    }

    /// The lanes searched for neighbours on `lane` ([`World::each_search_lane`]).
    fn search_lanes(&self, lane: LaneId) -> SearchLanes<'_> {
        let mut out = SearchLanes::new();
        self.each_search_lane(lane, |_, on, offset| out.push((on, offset)));
        out
    }

    /// [`World::search_lanes`] with each lane's index.
    fn search_lane_ids(&self, lane: LaneId) -> SearchLaneIds<'_> {
        let mut out = SearchLaneIds::new();
        self.each_search_lane(lane, |index, on, offset| out.push((index, on, offset)));
        out
    }

    /// The vehicle or object just ahead of vehicle `i` on `lane`, and the one just behind
    /// (`Road.neighbour_vehicles`): `i` is projected on the lane; landmarks are not seen.
    /// Of equals, the last ahead and the first behind, as the reference.
    pub fn neighbour_vehicles(&self, i: usize, lane: LaneId) -> (Option<Entity>, Option<Entity>) {
        let searched = self.search_lanes(lane);
        let s = self.vehicles[i].coordinates_on(&self.network, lane).0;
        let mut front: Option<(f64, Entity)> = None;
        let mut rear: Option<(f64, Entity)> = None;
        let others = (0..self.vehicles.len())
            .filter(|&k| k != i)
            .map(|k| (Entity::Vehicle(k), self.vehicles[k].position))
            .chain(
                self.objects
                    .iter()
                    .enumerate()
                    .filter(|(_, o)| o.kind != ObjectKind::Landmark)
                    .map(|(k, o)| (Entity::Object(k), o.position)),
            );
        for (e, position) in others {
            for &(search, offset) in &searched {
                let Some((s_v, _)) = search.on_lane_coordinates(position, NEIGHBOUR_LANE_MARGIN)
                else {
                    continue;
                };
                let s_v = s_v + offset;
                if s <= s_v && front.is_none_or(|(f, _)| s_v <= f) {
                    front = Some((s_v, e));
                }
                if s_v < s && rear.is_none_or(|(r, _)| s_v > r) {
                    rear = Some((s_v, e));
                }
                break;
            }
        }
        (front.map(|f| f.1), rear.map(|r| r.1))
    }

    /// [`World::neighbour_vehicles`] during a frame's decisions: in a crowded world, from
    /// the entities each searched lane holds this frame (`lanes`), found once a lane.
    #[inline]
    fn neighbours(
        &self,
        i: usize,
        lane: LaneId,
        lanes: &mut LaneMembers,
    ) -> (Option<Entity>, Option<Entity>) {
        if !lanes.active {
            return self.neighbour_vehicles(i, lane);
        }
        self.listed_neighbours(i, lane, lanes)
    }

    /// [`World::neighbours`] from the lanes' lists.
    fn listed_neighbours(
        &self,
        i: usize,
        lane: LaneId,
        lanes: &mut LaneMembers,
    ) -> (Option<Entity>, Option<Entity>) {
        let searched = self.search_lane_ids(lane);
        let s = self.vehicles[i].coordinates_on(&self.network, lane).0;
        // Each entity on the first searched lane that holds it, in its list's order, as
        // the scan finds it.
        let mut found: SmallVec<[(usize, f64); 16]> = SmallVec::new();
        for (k, &(index, on, offset)) in searched.iter().enumerate() {
            let column = lanes.column(self, index, on);
            for &(e, s_v) in &lanes.lanes[column].1 {
                let earlier = k > 0 && found.iter().any(|&(f, _)| f == e);
                if e != i && !earlier {
                    found.push((e, s_v + offset));
                }
            }
        }
        if searched.len() > 1 {
            found.sort_unstable_by_key(|&(e, _)| e);
        }
        let mut front: Option<(f64, usize)> = None;
        let mut rear: Option<(f64, usize)> = None;
        for &(e, s_v) in &found {
            if s <= s_v && front.is_none_or(|(f, _)| s_v <= f) {
                front = Some((s_v, e));
            }
            if s_v < s && rear.is_none_or(|(r, _)| s_v > r) {
                rear = Some((s_v, e));
            }
        }
        let vehicles = self.vehicles.len();
        let entity = |e: usize| {
            if e < vehicles {
                Entity::Vehicle(e)
            } else {
                Entity::Object(e - vehicles)
            }
        };
        (front.map(|f| entity(f.1)), rear.map(|r| entity(r.1)))
    }

    /// The vehicles (and objects, unless `vehicles_only`) within `distance` of vehicle `i`
    /// (`Road.close_objects_to`): vehicles more than two lengths behind only if
    /// `see_behind`, objects only ahead of that; sorted by longitudinal distance when `sort`
    /// (vehicles before objects among equals), at most `count` (all when 0 or `None`).
    pub fn close_objects_to(
        &self,
        i: usize,
        distance: f64,
        count: Option<usize>,
        see_behind: bool,
        sort: bool,
        vehicles_only: bool,
    ) -> Vec<Entity> {
        let me = &self.vehicles[i];
        let net = &self.network;
        let near = |p: [f64; 2]| {
            let (dx, dy) = (p[0] - me.position[0], p[1] - me.position[1]);
            (dx * dx + dy * dy).sqrt() < distance
        };
        let mut found: Vec<(f64, Entity)> = Vec::new();
        for (k, v) in self.vehicles.iter().enumerate() {
            if near(v.position) && k != i {
                let d = me.lane_distance_to(v, net);
                if see_behind || -2.0 * LENGTH < d {
                    found.push((d, Entity::Vehicle(k)));
                }
            }
        }
        if !vehicles_only {
            for (k, o) in self.objects.iter().enumerate() {
                if near(o.position) {
                    let d = me.lane_distance_to(o, net);
                    if -2.0 * LENGTH < d {
                        found.push((d, Entity::Object(k)));
                    }
                }
            }
        }
        if sort {
            // Python's sorted: stable, by the absolute distance.
            found.sort_by(|a, b| a.0.abs().total_cmp(&b.0.abs()));
        }
        let mut out: Vec<Entity> = found.into_iter().map(|f| f.1).collect();
        if let Some(count) = count
            && count > 0
        {
            out.truncate(count);
        }
        out
    }

    /// Plans vehicle `i`'s route to `destination`: its lane, then the roads of the
    /// shortest path from its lane's end, any lane (`plan_route_to`); its lane alone when
    /// there is no path.
    pub fn plan_route_to(&mut self, i: usize, destination: NodeId) {
        let lane = self.vehicles[i].lane_index;
        let path = self.network.shortest_path(lane.to, destination);
        let mut route = vec![RouteStep::from(lane)];
        route.extend(path.windows(2).map(|w| RouteStep {
            from: w[0],
            to: w[1],
            id: None,
        }));
        self.vehicles[i].route = Some(route);
    }

    /// Every vehicle decides its command, in road order (`Road.act`).
    pub fn act(&mut self) {
        let mut lanes = std::mem::take(&mut self.lane_members);
        lanes.clear();
        lanes.active = self.vehicles.len() + self.objects.len() >= LANE_LISTS_FROM;
        for i in 0..self.vehicles.len() {
            match self.vehicles[i].kind {
                VehicleKind::Mdp => {
                    let network = &self.network;
                    self.vehicles[i].controlled_act(network);
                }
                VehicleKind::Idm => self.idm_act(i, &mut lanes),
            }
        }
        lanes.clear();
        self.lane_members = lanes;
    }

    /// Every vehicle moves by `dt`; then each pair of vehicles in road order, and each
    /// vehicle with each object, is checked for collision (`Road.step`).
    pub fn step(&mut self, dt: f64) {
        for v in &mut self.vehicles {
            v.step(dt, &self.network);
        }
        let n = self.vehicles.len();
        for i in 0..n {
            for j in i + 1..n {
                let (a, b) = (&self.vehicles[i], &self.vehicles[j]);
                if !(a.check_collisions || b.check_collisions) {
                    continue;
                }
                let test = is_colliding(a, b, dt);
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
            for k in 0..self.objects.len() {
                let (v, o) = (&self.vehicles[i], &self.objects[k]);
                let test = is_colliding(v, o, dt);
                let solid = o.solid();
                // An obstacle takes no share of the impact: the vehicle is pushed out whole.
                if test.will_intersect
                    && solid
                    && let Some(t) = test.translation
                {
                    self.vehicles[i].impact = Some(t);
                }
                if test.intersecting {
                    if solid {
                        self.vehicles[i].crashed = true;
                        self.objects[k].crashed = true;
                    } else {
                        self.objects[k].hit = true;
                    }
                }
            }
        }
    }

    /// `IDMVehicle.act` for vehicle `i`: follow the road (and route), MOBIL lane change,
    /// lane keeping, IDM on the current lane (and the target lane during a lane change).
    fn idm_act(&mut self, i: usize, lanes: &mut LaneMembers) {
        if self.vehicles[i].crashed {
            return;
        }
        self.vehicles[i].follow_road(&self.network);
        if self.vehicles[i].enable_lane_change {
            self.change_lane_policy(i, lanes);
        }
        let net = &self.network;
        let v = &self.vehicles[i];
        let steering = clip(
            v.steering_control(net, v.target_lane_index),
            -MAX_STEERING_ANGLE,
            MAX_STEERING_ANGLE,
        );
        let (front, _rear) = self.neighbours(i, v.lane_index, lanes);
        let mut acc = acceleration(net, v.delta, Some(v), front.map(|e| self.body(e)));
        if v.lane_index != v.target_lane_index {
            let (target_front, _rear) = self.neighbours(i, v.target_lane_index, lanes);
            let target_acc =
                acceleration(net, v.delta, Some(v), target_front.map(|e| self.body(e)));
            // Python's min(a, b) keeps a unless b < a.
            if target_acc < acc {
                acc = target_acc;
            }
        }
        let acc = clip(acc, -ACC_MAX, ACC_MAX);
        let v = &mut self.vehicles[i];
        v.action.steering = steering;
        v.action.acceleration = acc;
    }

    /// `change_lane_policy`: during a lane change on the same road, abort it when another
    /// vehicle is changing into the same lane just ahead; otherwise, once per
    /// `LANE_CHANGE_DELAY`, ask MOBIL about each side lane (a later yes overrides).
    fn change_lane_policy(&mut self, i: usize, lanes: &mut LaneMembers) {
        let me = &self.vehicles[i];
        let (lane, target) = (me.lane_index, me.target_lane_index);
        if lane != target {
            if RoadNetwork::same_road(lane, target) {
                let cuts_in = (0..self.vehicles.len()).any(|j| {
                    let v = &self.vehicles[j];
                    j != i && v.lane_index != target && v.target_lane_index == target && {
                        let d = me.lane_distance_to(v, &self.network);
                        let d_star = desired_gap(&self.network, me, v);
                        0.0 < d && d < d_star
                    }
                });
                if cuts_in {
                    self.vehicles[i].target_lane_index = lane;
                }
            }
            return;
        }
        if !do_every(LANE_CHANGE_DELAY, me.timer) {
            return;
        }
        self.vehicles[i].timer = 0.0;
        for candidate in self.network.side_lanes(lane) {
            let me = &self.vehicles[i];
            if !self
                .network
                .lane_at(candidate)
                .is_reachable_from(me.position)
            {
                continue;
            }
            if me.speed.abs() < 1.0 {
                continue;
            }
            if self.mobil(i, candidate, lanes) {
                self.vehicles[i].target_lane_index = candidate;
            }
        }
    }

    /// MOBIL (`IDMVehicle.mobil`): change to `lane` when it is safe for the new follower,
    /// and then either toward the lane the route names (if braking is safe for `i`) or, with
    /// no such route, for an acceleration gain of at least `LANE_CHANGE_MIN_ACC_GAIN`.
    fn mobil(&self, i: usize, lane: LaneId, lanes: &mut LaneMembers) -> bool {
        let net = &self.network;
        let me = &self.vehicles[i];
        let delta = me.delta;
        let me_body: &dyn Body = me;
        let (new_preceding, new_following) = self.neighbours(i, lane, lanes);
        let [new_following_a, new_following_pred_a] = accelerations(
            net,
            delta,
            self.vehicle(new_following),
            [self.body_of(new_preceding), Some(me_body)],
        );
        if new_following_pred_a < -LANE_CHANGE_MAX_BRAKING_IMPOSED {
            return false;
        }
        let (old_preceding, old_following) = self.neighbours(i, me.lane_index, lanes);
        let [new_preceding_b, old_preceding_b] = self.bodies([new_preceding, old_preceding]);
        let self_pred_a = acceleration(net, delta, Some(me), new_preceding_b);
        let routed = me
            .route
            .as_ref()
            .and_then(|r| r.first())
            .and_then(|step| step.id);
        if let Some(route_id) = routed {
            let target = me.target_lane_index.id as i64;
            let sign = |x: i64| x.signum();
            if sign(lane.id as i64 - target) != sign(route_id as i64 - target) {
                return false;
            }
            let unsafe_braking = self_pred_a < -LANE_CHANGE_MAX_BRAKING_IMPOSED;
            return !unsafe_braking;
        }
        let self_a = acceleration(net, delta, Some(me), old_preceding_b);
        let [old_following_a, old_following_pred_a] = accelerations(
            net,
            delta,
            self.vehicle(old_following),
            [Some(me_body), old_preceding_b],
        );
        let jerk = self_pred_a - self_a
            + POLITENESS
                * (new_following_pred_a - new_following_a + old_following_pred_a - old_following_a);
        let too_small = jerk < LANE_CHANGE_MIN_ACC_GAIN;
        !too_small
    }

    fn body_of(&self, e: Option<Entity>) -> Option<&dyn Body> {
        e.map(|e| self.body(e))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lanes::{Lane, LaneSides};

    /// Two roads in a row, `a -> b -> c`, of two lanes each, 100 m long.
    fn two_segments() -> RoadNetwork {
        let mut net = RoadNetwork::new();
        for (from, to, x0) in [("a", "b", 0.0), ("b", "c", 100.0)] {
            for y in [0.0, 4.0] {
                let lane = Lane::straight([x0, y], [x0 + 100.0, y], LaneSides::default());
                net.add_lane(from, to, lane).unwrap();
            }
        }
        net
    }

    fn idm(net: &RoadNetwork, x: f64, y: f64, speed: f64) -> NetVehicle {
        Vehicle::new_idm(net, [x, y], 0.0, speed)
    }

    #[test]
    fn a_vehicle_that_drives_into_an_obstacle_crashes_it_and_takes_the_whole_impact() {
        let net = two_segments();
        let obstacle = RoadObject::new(ObjectKind::Obstacle, &net, [50.0, 0.0], 0.0);
        let mut v = idm(&net, 46.0, 0.0, 20.0);
        v.enable_lane_change = false;
        let mut world = World::new(net, vec![v], vec![obstacle], false);
        assert_eq!(
            world.neighbour_vehicles(0, world.vehicles[0].lane_index).0,
            Some(Entity::Object(0))
        );
        world.act();
        assert!(
            world.vehicles[0].action.acceleration < -5.0,
            "brakes for it"
        );
        world.step(0.1);
        let (v, o) = (&world.vehicles[0], &world.objects[0]);
        assert!(v.crashed && o.crashed && !o.hit);
        let impact = v
            .impact
            .expect("pushed out of the obstacle at the next step");
        // The separating test's translation, whole: the 2 m of the two rectangles' widths,
        // where a pair of vehicles would each take half of it.
        let test = is_colliding(v, o, 0.1);
        assert_eq!(Some(impact), test.translation);
        assert_eq!(impact, [-0.0, -2.0]);
    }

    #[test]
    fn a_vehicle_s_remembered_coordinates_are_its_lane_s_until_it_moves() {
        let net = two_segments();
        let mut world = World::new(
            net,
            vec![idm(&two_segments(), 20.0, 0.3, 20.0)],
            vec![],
            false,
        );
        for _ in 0..30 {
            world.act();
            world.step(1.0 / 15.0);
            let v = &world.vehicles[0];
            let own = world
                .network
                .lane_at(v.lane_index)
                .local_coordinates(v.position);
            let kept = v.coordinates_on(&world.network, v.lane_index);
            assert_eq!(
                (kept.0.to_bits(), kept.1.to_bits()),
                (own.0.to_bits(), own.1.to_bits())
            );
        }
        // Moved by hand, or asked about another lane, it measures anew.
        let v = &mut world.vehicles[0];
        v.position[0] += 1.0;
        let lane = v.lane_index;
        let moved = world
            .network
            .lane_at(lane)
            .local_coordinates(world.vehicles[0].position);
        assert_eq!(
            world.vehicles[0].coordinates_on(&world.network, lane),
            moved
        );
        let other = LaneId {
            id: 1 - lane.id.min(1),
            ..lane
        };
        if world.network.lane(other).is_ok() {
            let there = world
                .network
                .lane_at(other)
                .local_coordinates(world.vehicles[0].position);
            assert_eq!(
                world.vehicles[0].coordinates_on(&world.network, other),
                there
            );
        }
    }

    #[test]
    fn the_lanes_lists_find_the_neighbours_the_scan_finds() {
        use crate::scenarios::any::AnyScenarioEnv;
        let mut checked = 0;
        for id in ["exit-v1", "exit-v0", "merge-v1", "roundabout-v1"] {
            let mut env = AnyScenarioEnv::new(id, &serde_json::json!({}), 4).unwrap();
            for t in 0..8 {
                let world = env.world();
                let mut lanes = LaneMembers {
                    active: true,
                    ..LaneMembers::default()
                };
                for (i, v) in world.vehicles.iter().enumerate() {
                    let mut asked = vec![v.lane_index, v.target_lane_index];
                    asked.extend(world.network.side_lanes(v.lane_index));
                    for lane in asked {
                        assert_eq!(
                            world.listed_neighbours(i, lane, &mut lanes),
                            world.neighbour_vehicles(i, lane),
                            "{id} step {t} vehicle {i} lane {lane:?}"
                        );
                        checked += 1;
                    }
                }
                if rl_core::Env::step(&mut env, [1, 3, 2, 0][t % 4])
                    .unwrap()
                    .done()
                {
                    break;
                }
            }
        }
        assert!(checked > 300, "{checked}");
    }

    #[test]
    fn a_landmark_is_hit_not_crashed_into_and_is_no_neighbour() {
        let net = two_segments();
        let goal = RoadObject::new(ObjectKind::Landmark, &net, [50.0, 0.0], 0.0);
        let v = idm(&net, 49.0, 0.0, 10.0);
        let mut world = World::new(net, vec![v], vec![goal], false);
        assert_eq!(
            world.neighbour_vehicles(0, world.vehicles[0].lane_index),
            (None, None)
        );
        world.step(0.1);
        assert!(world.objects[0].hit && !world.objects[0].crashed);
        assert!(!world.vehicles[0].crashed && world.vehicles[0].impact.is_none());
        // Seen by the observation, though, ahead of the vehicle.
        assert_eq!(
            world.close_objects_to(0, 200.0, None, false, true, false),
            vec![Entity::Object(0)]
        );
        assert!(
            world
                .close_objects_to(0, 200.0, None, false, true, true)
                .is_empty()
        );
    }

    #[test]
    fn connected_lanes_find_the_vehicles_of_the_next_and_previous_segments() {
        let net = two_segments();
        let vehicles = vec![
            idm(&net, 90.0, 4.0, 20.0),
            idm(&net, 120.0, 4.0, 20.0),
            idm(&net, 10.0, 0.0, 20.0),
        ];
        let mut world = World::new(net, vehicles, Vec::new(), false);
        let lane = world.vehicles[0].lane_index;
        assert_eq!(world.neighbour_vehicles(0, lane), (None, None));
        world.connected_lanes = true;
        assert_eq!(
            world.neighbour_vehicles(0, lane),
            (Some(Entity::Vehicle(1)), None)
        );
        // From the second segment, the first segment's lane 1 is behind.
        let lane = world.vehicles[1].lane_index;
        assert_eq!(
            world.neighbour_vehicles(1, lane),
            (None, Some(Entity::Vehicle(0)))
        );
        // Lane 0 of the first segment has vehicle 2 behind vehicle 0's projection.
        let lane0 = LaneId {
            id: 0,
            ..world.vehicles[0].lane_index
        };
        assert_eq!(
            world.neighbour_vehicles(0, lane0),
            (None, Some(Entity::Vehicle(2)))
        );
    }

    #[test]
    fn a_planned_route_is_followed_at_the_end_of_each_lane() {
        let mut net = two_segments();
        // A third road from b, to d, which the closest-lane rule would not pick.
        for y in [0.0, 4.0] {
            let lane = Lane::straight([100.0, y], [200.0, y + 60.0], LaneSides::default());
            net.add_lane("b", "d", lane).unwrap();
        }
        let d = net.node("d").unwrap();
        let mut v = idm(&net, 98.0, 4.0, 10.0);
        v.enable_lane_change = false;
        let mut world = World::new(net, vec![v], Vec::new(), false);
        world.plan_route_to(0, d);
        let route = world.vehicles[0].route.clone().unwrap();
        assert_eq!(route.len(), 2);
        assert_eq!(route[1].id, None);
        assert_eq!(world.network.name(route[1].to), "d");
        world.act();
        let target = world.vehicles[0].target_lane_index;
        assert_eq!((world.network.name(target.to), target.id), ("d", 1));
        assert_eq!(
            world.vehicles[0].route.as_ref().unwrap().len(),
            1,
            "the first step is done"
        );
        // Without the route, the road whose lane is closest is followed: b -> c.
        let mut world2 = world.clone();
        world2.vehicles[0].route = None;
        world2.vehicles[0].target_lane_index = world2.vehicles[0].lane_index;
        world2.act();
        assert_eq!(
            world2.network.name(world2.vehicles[0].target_lane_index.to),
            "c"
        );
    }
}
