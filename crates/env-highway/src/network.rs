//! highway-env's road network (`road/road.py`'s `RoadNetwork`): a graph of named nodes
//! with lanes between them, the lane closest to a position, the lane that follows another
//! with and without a route, side lanes, routes between nodes and the roads a route
//! connects.
//!
//! The graph keeps the reference's order: nodes and roads in the order their first lane
//! was added (a Python dict's), lanes of a road in the order added. Where the reference
//! breaks a tie by that order (the closest lane, the next road) this does too; where it
//! sorts (the breadth-first search), this sorts the node names the same way.

use serde_json::Value;
use smallvec::SmallVec;

use crate::error::{Error, Result};
use crate::geometry::{IdmParams, Lanes};
use crate::lanes::{Lane, MAX_COORDINATE};

/// A node of the network, by its place in [`RoadNetwork::node_names`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct NodeId(pub u32);

/// A lane of the network: the reference's `(from, to, id)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct LaneId {
    /// The node the lane starts at.
    pub from: NodeId,
    /// The node it ends at.
    pub to: NodeId,
    /// Its place among the lanes of the road `from -> to`.
    pub id: usize,
}

/// A step of a route: a road, and the lane on it when the route names one (`None`: any).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct RouteStep {
    /// The node the road starts at.
    pub from: NodeId,
    /// The node it ends at.
    pub to: NodeId,
    /// The lane, if the route names one.
    pub id: Option<usize>,
}

impl From<LaneId> for RouteStep {
    fn from(l: LaneId) -> Self {
        RouteStep {
            from: l.from,
            to: l.to,
            id: Some(l.id),
        }
    }
}

/// The most nodes a network holds.
pub const MAX_NODES: usize = 1 << 16;
/// The most lanes a network holds.
pub const MAX_LANES: usize = 1 << 16;
/// The most partial paths a breadth-first search extends before it gives up with what it
/// found: the number of paths can grow exponentially with the network, and the reference,
/// which has no such bound, would search on.
pub const MAX_SEARCH: usize = 1 << 20;

/// The lanes from one node to another.
#[derive(Debug, Clone, PartialEq)]
struct Road {
    to: NodeId,
    lanes: Vec<Lane>,
    /// Each lane's [`Lane::bounds`].
    bounds: Vec<Option<[f64; 4]>>,
}

/// A graph of named nodes with lanes between them (`RoadNetwork`).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RoadNetwork {
    /// Node names, in the order first seen.
    names: Vec<String>,
    /// Per node, the roads leaving it in the order their first lane was added.
    roads: Vec<Vec<Road>>,
    /// The nodes with roads leaving them, in the order their first road was added (the
    /// reference's `graph` keys).
    origins: Vec<NodeId>,
    /// Per node, the nodes with a road arriving at it, in the order of `origins`.
    incoming: Vec<Vec<NodeId>>,
    lane_count: usize,
    /// The IDM parameters of the traffic on it.
    idm: IdmParams,
    /// Every lane's bounds in the reference's order, for the closest-lane search; built on
    /// the first search after a lane is added.
    bounds: BoundsCache,
}

/// Every lane with its [`Lane::bounds`] (`None`: always looked at), in the reference's
/// order. A cache: never part of a network's identity.
#[derive(Debug, Clone, Default)]
struct BoundsCache(std::sync::OnceLock<Vec<(LaneId, Option<[f64; 4]>)>>);

impl PartialEq for BoundsCache {
    fn eq(&self, _other: &Self) -> bool {
        true
    }
}

/// The square of the distance from a position to a box \[m^2\] (0 inside).
#[inline]
fn box_distance_squared(p: [f64; 2], b: &[f64; 4]) -> f64 {
    // The searches call this with finite positions and boxes only, where a comparison is
    // `f64::max` without its NaN cases (one instruction, not a branchy sequence).
    let max = |a: f64, b: f64| if a > b { a } else { b };
    let dx = max(max(b[0] - p[0], p[0] - b[2]), 0.0);
    let dy = max(max(b[1] - p[1], p[1] - b[3]), 0.0);
    dx * dx + dy * dy
}

impl RoadNetwork {
    /// An empty network.
    pub fn new() -> Self {
        RoadNetwork::default()
    }

    /// The IDM parameters of the traffic on this road.
    pub fn idm_params(&self) -> IdmParams {
        self.idm
    }

    /// Set the IDM parameters of the traffic on this road (what an env such as the
    /// intersection writes onto the reference's `IDMVehicle` class, kept per road here).
    pub fn set_idm_params(&mut self, idm: IdmParams) {
        self.idm = idm;
    }

    /// The node named `name`, if the network has it.
    pub fn node(&self, name: &str) -> Option<NodeId> {
        self.names
            .iter()
            .position(|n| n == name)
            .map(|i| NodeId(i as u32))
    }

    /// The name of a node.
    pub fn name(&self, node: NodeId) -> &str {
        &self.names[node.0 as usize]
    }

    /// Every node's name, in the order first seen.
    pub fn node_names(&self) -> &[String] {
        &self.names
    }

    /// The lanes in all.
    pub fn lane_count(&self) -> usize {
        self.lane_count
    }

    fn intern(&mut self, name: &str) -> Result<NodeId> {
        if let Some(node) = self.node(name) {
            return Ok(node);
        }
        if self.names.len() >= MAX_NODES {
            return Err(Error::Network(format!(
                "a network holds at most {MAX_NODES} nodes"
            )));
        }
        self.names.push(name.to_string());
        self.roads.push(Vec::new());
        self.incoming.push(Vec::new());
        Ok(NodeId(self.names.len() as u32 - 1))
    }

    /// Adds a lane from node `from` to node `to` (creating the nodes), after the road's
    /// lanes so far; returns its index (`add_lane`).
    pub fn add_lane(&mut self, from: &str, to: &str, lane: Lane) -> Result<LaneId> {
        if self.lane_count >= MAX_LANES {
            return Err(Error::Network(format!(
                "a network holds at most {MAX_LANES} lanes"
            )));
        }
        let (from, to) = (self.intern(from)?, self.intern(to)?);
        if self.roads[from.0 as usize].is_empty() {
            self.origins.push(from);
        }
        let roads = &mut self.roads[from.0 as usize];
        let road = match roads.iter().position(|r| r.to == to) {
            Some(i) => &mut roads[i],
            None => {
                roads.push(Road {
                    to,
                    lanes: Vec::new(),
                    bounds: Vec::new(),
                });
                let rank = |n: &NodeId| self.origins.iter().position(|o| o == n);
                let arriving = &mut self.incoming[to.0 as usize];
                let at = arriving.partition_point(|n| rank(n) < rank(&from));
                arriving.insert(at, from);
                roads.last_mut().expect("just pushed")
            }
        };
        road.bounds.push(lane.bounds());
        road.lanes.push(lane);
        self.lane_count += 1;
        self.bounds = BoundsCache::default();
        Ok(LaneId {
            from,
            to,
            id: road.lanes.len() - 1,
        })
    }

    /// The nodes roads leave, in the order their first road was added (the reference's
    /// `graph` keys).
    pub fn origins(&self) -> &[NodeId] {
        &self.origins
    }

    /// The nodes with a road arriving at `node`, in the order of [`RoadNetwork::origins`].
    pub fn incoming(&self, node: NodeId) -> &[NodeId] {
        self.incoming
            .get(node.0 as usize)
            .map_or(&[], Vec::as_slice)
    }

    /// Whether roads leave `node` (the reference's `node in graph`).
    pub fn has_roads_from(&self, node: NodeId) -> bool {
        self.roads
            .get(node.0 as usize)
            .is_some_and(|r| !r.is_empty())
    }

    /// The nodes the roads leaving `node` go to, in the reference's order.
    pub fn next_nodes(&self, node: NodeId) -> impl Iterator<Item = NodeId> + '_ {
        self.roads
            .get(node.0 as usize)
            .into_iter()
            .flatten()
            .map(|r| r.to)
    }

    /// The lanes of the road `from -> to`; empty when there is none.
    pub fn lanes(&self, from: NodeId, to: NodeId) -> &[Lane] {
        self.roads
            .get(from.0 as usize)
            .and_then(|roads| roads.iter().find(|r| r.to == to))
            .map_or(&[], |r| &r.lanes)
    }

    /// The lane of an index and its [`Lane::bounds`]; the index must be the network's.
    pub fn lane_with_bounds(&self, index: LaneId) -> (&Lane, Option<[f64; 4]>) {
        let road = self.roads[index.from.0 as usize]
            .iter()
            .find(|r| r.to == index.to)
            .expect("a lane index of this network");
        (&road.lanes[index.id], road.bounds[index.id])
    }

    /// The lane of an index (`get_lane`), or why there is none.
    pub fn lane(&self, index: LaneId) -> Result<&Lane> {
        self.lanes(index.from, index.to)
            .get(index.id)
            .ok_or_else(|| {
                Error::Network(format!(
                    "no lane ({}, {}, {}): the road has {} lanes",
                    self.name(index.from),
                    self.name(index.to),
                    index.id,
                    self.lanes(index.from, index.to).len()
                ))
            })
    }

    /// The lane of a route step, its lane or the road's only one (`get_lane` with a lane id
    /// of `None`).
    pub fn step_lane(&self, step: RouteStep) -> Result<(LaneId, &Lane)> {
        let lanes = self.lanes(step.from, step.to);
        let id = match step.id {
            Some(id) => id,
            None if lanes.len() == 1 => 0,
            None => {
                return Err(Error::Network(format!(
                    "the road ({}, {}) has {} lanes: a step on it must name one",
                    self.name(step.from),
                    self.name(step.to),
                    lanes.len()
                )));
            }
        };
        let index = LaneId {
            from: step.from,
            to: step.to,
            id,
        };
        Ok((index, self.lane(index)?))
    }

    /// Sets every lane's speed limit from its id on its road, as exit-v0 does after
    /// building its roads.
    pub fn set_speed_limits(&mut self, limit: impl Fn(usize) -> f64) {
        for road in self.roads.iter_mut().flatten() {
            for (id, lane) in road.lanes.iter_mut().enumerate() {
                lane.sides.speed_limit = limit(id);
            }
        }
    }

    /// Every lane with its index, in the reference's order (`lanes_dict`).
    pub fn lanes_with_ids(&self) -> impl Iterator<Item = (LaneId, &Lane)> + '_ {
        self.origins.iter().flat_map(move |&from| {
            self.roads[from.0 as usize].iter().flat_map(move |road| {
                road.lanes.iter().enumerate().map(move |(id, lane)| {
                    (
                        LaneId {
                            from,
                            to: road.to,
                            id,
                        },
                        lane,
                    )
                })
            })
        })
    }

    /// The lane closest to a position, weighing the angle to `heading` as one metre a
    /// radian when given (`get_closest_lane_index`); the first of equals. `None` for an
    /// empty network.
    ///
    /// Only lanes that can be closest are measured: a lane's box is never farther than its
    /// distance, so a lane whose box is farther (with a margin for rounding) than the
    /// distance of the lane of the nearest box cannot be the first minimum. A position or
    /// heading that is not finite, or such a distance, measures every lane.
    pub fn closest_lane_index(&self, position: [f64; 2], heading: Option<f64>) -> Option<LaneId> {
        let finite = position
            .iter()
            .all(|c| c.is_finite() && c.abs() <= MAX_COORDINATE)
            && heading.is_none_or(f64::is_finite);
        if !finite {
            return self.closest_lane_scan(position, heading);
        }
        let index = self.bounds_index();
        // Squared distances to the boxes: the comparisons need no square root.
        let lower = |b: &Option<[f64; 4]>| {
            b.as_ref()
                .map_or(f64::NEG_INFINITY, |b| box_distance_squared(position, b))
        };
        let mut nearest: Option<(LaneId, f64)> = None;
        for (id, b) in index {
            let l = lower(b);
            if nearest.is_none_or(|(_, n)| l < n) {
                nearest = Some((*id, l));
            }
        }
        let nearest = nearest?;
        let reach = self
            .lane_at(nearest.0)
            .distance_with_heading(position, heading, 1.0);
        match self.closest_within(index, position, heading, reach, None) {
            Some(best) => best.map(|(id, _)| id),
            None => self.closest_lane_scan(position, heading),
        }
    }

    /// [`RoadNetwork::closest_lane_index`] measuring `hint` first (the lane a vehicle was
    /// on a frame ago is nearly always the answer, and its distance bounds the search as
    /// tightly as any): the same lane.
    pub fn closest_lane_index_from(
        &self,
        hint: LaneId,
        position: [f64; 2],
        heading: Option<f64>,
    ) -> Option<LaneId> {
        self.closest_lane_and_coordinates_from(hint, position, heading)
            .map(|(id, _)| id)
    }

    /// [`RoadNetwork::closest_lane_index_from`] with the position's local coordinates on
    /// the lane found, where the search measured them.
    pub fn closest_lane_and_coordinates_from(
        &self,
        hint: LaneId,
        position: [f64; 2],
        heading: Option<f64>,
    ) -> Option<(LaneId, Option<(f64, f64)>)> {
        let finite = position
            .iter()
            .all(|c| c.is_finite() && c.abs() <= MAX_COORDINATE)
            && heading.is_none_or(f64::is_finite);
        let Some(lane) = self.lane(hint).ok().filter(|_| finite) else {
            return self
                .closest_lane_index(position, heading)
                .map(|id| (id, None));
        };
        let (s, r) = lane.local_coordinates(position);
        let reach = lane.distance_with_heading_of(s, r, heading, 1.0);
        let index = self.bounds_index();
        match self.closest_within(index, position, heading, reach, Some((hint, (s, r)))) {
            Some(best) => best.map(|(id, coordinates)| (id, Some(coordinates))),
            None => self
                .closest_lane_index(position, heading)
                .map(|id| (id, None)),
        }
    }

    fn bounds_index(&self) -> &[(LaneId, Option<[f64; 4]>)] {
        self.bounds.0.get_or_init(|| {
            self.lanes_with_ids()
                .map(|(id, _)| (id, self.lane_with_bounds(id).1))
                .collect()
        })
    }

    /// The first closest lane among those whose boxes are no farther than `reach`, some
    /// lane's distance (with a margin for rounding), with the position's coordinates on it;
    /// `None` when `reach` is not finite. `known`: a lane whose coordinates are measured
    /// already.
    fn closest_within(
        &self,
        index: &[(LaneId, Option<[f64; 4]>)],
        position: [f64; 2],
        heading: Option<f64>,
        reach: f64,
        known: Option<(LaneId, (f64, f64))>,
    ) -> Option<Option<(LaneId, (f64, f64))>> {
        let measure = |id: LaneId| {
            let lane = self.lane_at(id);
            let (s, r) = match known {
                Some((k, coordinates)) if k == id => coordinates,
                _ => lane.local_coordinates(position),
            };
            (lane.distance_with_heading_of(s, r, heading, 1.0), (s, r))
        };
        let margin = 1e-6 + 1e-9 * (reach.abs() + position[0].abs() + position[1].abs());
        let limit = reach + margin;
        if !limit.is_finite() {
            return None;
        }
        let limit = limit * limit;
        let mut best: Option<(LaneId, f64, (f64, f64))> = None;
        for (id, b) in index {
            let lower = b
                .as_ref()
                .map_or(f64::NEG_INFINITY, |b| box_distance_squared(position, b));
            if lower > limit {
                continue;
            }
            let (d, coordinates) = measure(*id);
            let better = match best {
                None => true,
                Some((_, b, _)) => d < b || (d.is_nan() && !b.is_nan()),
            };
            if better {
                best = Some((*id, d, coordinates));
            }
        }
        Some(best.map(|(index, _, coordinates)| (index, coordinates)))
    }

    /// [`RoadNetwork::closest_lane_index`] measuring every lane, as the reference does.
    pub fn closest_lane_scan(&self, position: [f64; 2], heading: Option<f64>) -> Option<LaneId> {
        let mut best: Option<(LaneId, f64)> = None;
        for (index, lane) in self.lanes_with_ids() {
            let d = lane.distance_with_heading(position, heading, 1.0);
            // numpy's argmin: the first minimum; a NaN distance wins as numpy's does.
            let better = match best {
                None => true,
                Some((_, b)) => d < b || (d.is_nan() && !b.is_nan()),
            };
            if better {
                best = Some((index, d));
            }
        }
        best.map(|(index, _)| index)
    }

    /// The lane to follow once `current` is done (`next_lane`). With a route: its first step
    /// is dropped when it is the current road, and the next step is followed when it starts
    /// where the current road ends (any other route is ignored, as the reference only
    /// warns). Without one, the road whose closest lane is nearest to `position` projected
    /// on the current lane's centre. On a road of as many lanes as the current one, the
    /// lane keeps its id (or takes the route's); otherwise it is the one nearest the
    /// projection. At a dead end, `current` itself.
    pub fn next_lane(
        &self,
        current: LaneId,
        route: Option<&mut Vec<RouteStep>>,
        position: [f64; 2],
    ) -> Result<LaneId> {
        let (from, to, id) = (current.from, current.to, current.id);
        let mut next: Option<(NodeId, Option<usize>)> = None;
        if let Some(route) = route
            && !route.is_empty()
        {
            if (route[0].from, route[0].to) == (from, to) {
                route.remove(0);
            }
            if let Some(step) = route.first()
                && step.from == to
            {
                next = Some((step.to, step.id));
            }
        }
        let lane = self.lane(current)?;
        let (long, _) = lane.local_coordinates(position);
        let projected = lane.position(long, 0.0);
        match next {
            None => {
                if !self.has_roads_from(to) {
                    return Ok(current);
                }
                let mut best: Option<(NodeId, usize, f64)> = None;
                for next_to in self.next_nodes(to) {
                    let (next_id, d) =
                        self.next_lane_given_next_road(from, to, id, next_to, None, projected)?;
                    // Python's `min`: the first of equals.
                    if best.is_none_or(|(_, _, b)| d < b) {
                        best = Some((next_to, next_id, d));
                    }
                }
                let (next_to, next_id, _) = best.expect("a node in the graph has a road");
                Ok(LaneId {
                    from: to,
                    to: next_to,
                    id: next_id,
                })
            }
            Some((next_to, next_id)) => {
                let (next_id, _) =
                    self.next_lane_given_next_road(from, to, id, next_to, next_id, projected)?;
                Ok(LaneId {
                    from: to,
                    to: next_to,
                    id: next_id,
                })
            }
        }
    }

    /// The lane of the road `to -> next_to` that follows lane `id` of `from -> to`, and its
    /// distance to `position` (`next_lane_given_next_road`).
    fn next_lane_given_next_road(
        &self,
        from: NodeId,
        to: NodeId,
        id: usize,
        next_to: NodeId,
        next_id: Option<usize>,
        position: [f64; 2],
    ) -> Result<(usize, f64)> {
        let next_lanes = self.lanes(to, next_to);
        if next_lanes.is_empty() {
            return Err(Error::Network(format!(
                "no road ({}, {})",
                self.name(to),
                self.name(next_to)
            )));
        }
        let next_id = if self.lanes(from, to).len() == next_lanes.len() {
            next_id.unwrap_or(id)
        } else {
            let mut best = (0, f64::INFINITY);
            for (l, lane) in next_lanes.iter().enumerate() {
                let d = lane.distance(position);
                if l == 0 || d < best.1 {
                    best = (l, d);
                }
            }
            best.0
        };
        let index = LaneId {
            from: to,
            to: next_to,
            id: next_id,
        };
        Ok((next_id, self.lane(index)?.distance(position)))
    }

    /// The paths from `start` to `goal`, shortest first, each path its nodes from `start`
    /// (`bfs_paths`), at most `limit` of them, after at most [`MAX_SEARCH`] partial paths.
    /// A start with no roads gives one empty path, as the reference's generator yields
    /// before it fails.
    pub fn bfs_paths(&self, start: NodeId, goal: NodeId, limit: usize) -> Vec<Vec<NodeId>> {
        let mut found = Vec::new();
        let mut queue = std::collections::VecDeque::from([(start, vec![start])]);
        let mut extended = 0;
        while let Some((node, path)) = queue.pop_front() {
            extended += 1;
            if found.len() >= limit || extended > MAX_SEARCH {
                break;
            }
            if !self.has_roads_from(node) {
                found.push(Vec::new());
                break;
            }
            let mut next: Vec<NodeId> = self
                .next_nodes(node)
                .filter(|n| !path.contains(n))
                .collect();
            next.sort_by(|a, b| self.name(*a).cmp(self.name(*b)));
            for n in next {
                if n == goal {
                    let mut p = path.clone();
                    p.push(n);
                    found.push(p);
                    if found.len() >= limit {
                        break;
                    }
                } else if self.has_roads_from(n) {
                    let mut p = path.clone();
                    p.push(n);
                    queue.push_back((n, p));
                }
            }
        }
        found
    }

    /// The shortest path from `start` to `goal` (`shortest_path`); empty when there is none.
    pub fn shortest_path(&self, start: NodeId, goal: NodeId) -> Vec<NodeId> {
        self.bfs_paths(start, goal, 1).pop().unwrap_or_default()
    }

    /// Every lane of the road of `lane` (`all_side_lanes`).
    pub fn all_side_lanes(&self, lane: LaneId) -> Vec<LaneId> {
        (0..self.lanes(lane.from, lane.to).len())
            .map(|id| LaneId { id, ..lane })
            .collect()
    }

    /// The lanes beside `lane` on its road, the one of lower id first (`side_lanes`).
    pub fn side_lanes(&self, lane: LaneId) -> Vec<LaneId> {
        let mut out = Vec::new();
        if lane.id > 0 {
            out.push(LaneId {
                id: lane.id - 1,
                ..lane
            });
        }
        if lane.id + 1 < self.lanes(lane.from, lane.to).len() {
            out.push(LaneId {
                id: lane.id + 1,
                ..lane
            });
        }
        out
    }

    /// Whether `a` is on the road of `b` (and the same lane, with `same_lane`).
    pub fn is_same_road(a: RouteStep, b: RouteStep, same_lane: bool) -> bool {
        (a.from, a.to) == (b.from, b.to) && (!same_lane || a.id == b.id)
    }

    /// Whether the road of `a` leads to the road of `b` (and the same lane, with
    /// `same_lane`).
    pub fn is_leading_to_road(a: RouteStep, b: RouteStep, same_lane: bool) -> bool {
        a.to == b.from && (!same_lane || a.id == b.id)
    }

    /// Whether `b` is on, or leads to, a road within `depth` roads of `a` along `route`,
    /// or along every road when the route says nothing there (`is_connected_road`). Its
    /// work grows as the roads leaving a node to the power `depth`; the scenarios ask for
    /// a depth of at most a few.
    pub fn is_connected_road(
        &self,
        a: RouteStep,
        b: RouteStep,
        route: &[RouteStep],
        same_lane: bool,
        depth: usize,
    ) -> bool {
        if Self::is_same_road(b, a, same_lane) || Self::is_leading_to_road(b, a, same_lane) {
            return true;
        }
        if depth == 0 {
            return false;
        }
        match route.first() {
            Some(first) if (first.from, first.to) == (a.from, a.to) => {
                self.is_connected_road(a, b, &route[1..], same_lane, depth)
            }
            Some(first) if first.from == a.to => {
                self.is_connected_road(*first, b, &route[1..], same_lane, depth - 1)
            }
            _ => self.next_nodes(a.to).any(|next| {
                let step = RouteStep {
                    from: a.to,
                    to: next,
                    id: a.id,
                };
                self.is_connected_road(step, b, route, same_lane, depth - 1)
            }),
        }
    }

    /// The position and heading `longitudinal` metres along `route` at `lateral`
    /// (`position_heading_along_route`): lanes are passed while the distance is longer
    /// than them; a step without a lane id takes `current`'s where the current road has
    /// that many lanes, else lane 0, as the reference does (an error where that lane is
    /// missing on the step's road, where the reference fails too).
    pub fn position_heading_along_route(
        &self,
        route: &[RouteStep],
        longitudinal: f64,
        lateral: f64,
        current: LaneId,
    ) -> Result<([f64; 2], f64)> {
        let along = self.positions_headings_along_route(
            route,
            std::iter::once(longitudinal),
            lateral,
            current,
        )?;
        Ok(along[0])
    }

    /// [`RoadNetwork::position_heading_along_route`] at each of `longitudinals`, the route's
    /// lanes looked up once, as far as a walk reaches: the same numbers, or the error of
    /// the first distance whose walk meets a lane the network lacks.
    pub fn positions_headings_along_route(
        &self,
        route: &[RouteStep],
        longitudinals: impl Iterator<Item = f64>,
        lateral: f64,
        current: LaneId,
    ) -> Result<Vec<([f64; 2], f64)>> {
        if route.is_empty() {
            return Err(Error::Network("an empty route".into()));
        }
        let default_id = if current.id < self.lanes(current.from, current.to).len() {
            current.id
        } else {
            0
        };
        let mut lanes: SmallVec<[&Lane; 4]> = SmallVec::new();
        let mut out = Vec::with_capacity(longitudinals.size_hint().0);
        for mut longitudinal in longitudinals {
            let mut k = 0;
            loop {
                if lanes.len() == k {
                    let step = route[k];
                    lanes.push(self.lane(LaneId {
                        from: step.from,
                        to: step.to,
                        id: step.id.unwrap_or(default_id),
                    })?);
                }
                if route.len() - k > 1 && longitudinal > lanes[k].length() {
                    longitudinal -= lanes[k].length();
                    k += 1;
                } else {
                    break;
                }
            }
            let lane = lanes[k];
            out.push((
                lane.position(longitudinal, lateral),
                lane.heading_at(longitudinal),
            ));
        }
        Ok(out)
    }

    /// The network of its roads in order, each `[from, to, [lane config, ...]]` (the
    /// reference's `graph` as a list: `[[f, t, [l.to_config() for l in lanes]] for f, ts in
    /// graph.items() for t, lanes in ts.items()]`). A list, not the `to_config()` object,
    /// because the order of the roads decides ties (the closest lane, the next road) and a
    /// JSON object's order is not kept by every reader.
    pub fn from_roads(roads: &Value) -> Result<Self> {
        let roads = roads.as_array().ok_or_else(|| {
            Error::Network("a network is a list of roads [from, to, [lanes]]".into())
        })?;
        let mut network = RoadNetwork::new();
        for road in roads {
            let (from, to, lanes) = match road.as_array().map(Vec::as_slice) {
                Some([Value::String(from), Value::String(to), Value::Array(lanes)]) => {
                    (from, to, lanes)
                }
                _ => {
                    return Err(Error::Network(format!(
                        "a road is [from, to, [lanes]] with node names as strings, got {road}"
                    )));
                }
            };
            for lane in lanes {
                let lane = Lane::from_config(lane)
                    .map_err(|e| Error::Network(format!("the road ({from}, {to}): {e}")))?;
                network.add_lane(from, to, lane)?;
            }
        }
        Ok(network)
    }
}

/// The general network as vehicles drive it. Its vehicles' lanes are indices the network
/// gave (the closest lane, the next lane, a side lane), so they name lanes it has.
impl Lanes for RoadNetwork {
    type Index = LaneId;
    type Lane = Lane;
    type Route = Option<Vec<RouteStep>>;

    fn lane_at(&self, index: LaneId) -> &Lane {
        &self.lanes(index.from, index.to)[index.id]
    }
    #[inline]
    fn idm(&self) -> IdmParams {
        self.idm
    }
    fn closest_lane(&self, position: [f64; 2], heading: f64) -> LaneId {
        self.closest_lane_index(position, Some(heading))
            .expect("a network vehicles drive on has lanes")
    }
    const REMEMBERS_COORDINATES: bool = true;
    fn closest_lane_from(&self, current: LaneId, position: [f64; 2], heading: f64) -> LaneId {
        self.closest_lane_index_from(current, position, Some(heading))
            .expect("a network vehicles drive on has lanes")
    }
    fn closest_lane_and_coordinates_from(
        &self,
        current: LaneId,
        position: [f64; 2],
        heading: f64,
    ) -> (LaneId, Option<(f64, f64)>) {
        self.closest_lane_and_coordinates_from(current, position, Some(heading))
            .expect("a network vehicles drive on has lanes")
    }
    /// A route step naming a road the network does not have is a route the network did
    /// not plan; the lane is kept, where the reference raises.
    fn lane_after(
        &self,
        current: LaneId,
        route: &mut Option<Vec<RouteStep>>,
        position: [f64; 2],
    ) -> LaneId {
        self.next_lane(current, route.as_mut(), position)
            .unwrap_or(current)
    }
    fn lane_beside(&self, index: LaneId, step: i64) -> LaneId {
        let n = self.lanes(index.from, index.to).len() as i64;
        LaneId {
            id: (index.id as i64 + step).clamp(0, n - 1) as usize,
            ..index
        }
    }
    fn same_road(a: LaneId, b: LaneId) -> bool {
        (a.from, a.to) == (b.from, b.to)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lanes::LaneSides;

    fn straight(x0: f64, x1: f64, y: f64) -> Lane {
        Lane::straight([x0, y], [x1, y], LaneSides::default())
    }

    /// a -> b (2 lanes) -> c (2 lanes) and b -> d (1 lane).
    fn fork() -> RoadNetwork {
        let mut net = RoadNetwork::new();
        for y in [0.0, 4.0] {
            net.add_lane("a", "b", straight(0.0, 100.0, y)).unwrap();
        }
        for y in [0.0, 4.0] {
            net.add_lane("b", "c", straight(100.0, 200.0, y)).unwrap();
        }
        net.add_lane("b", "d", straight(100.0, 200.0, 30.0))
            .unwrap();
        net
    }

    #[test]
    fn the_next_lane_keeps_its_id_on_a_road_of_as_many_lanes_and_follows_a_route() {
        let net = fork();
        let [a, b, c, d] = ["a", "b", "c", "d"].map(|n| net.node(n).unwrap());
        let current = LaneId {
            from: a,
            to: b,
            id: 1,
        };
        // Without a route: the road whose lane is nearest, the same id on it.
        assert_eq!(
            net.next_lane(current, None, [99.0, 4.0]).unwrap(),
            LaneId {
                from: b,
                to: c,
                id: 1
            }
        );
        // Along a route to d, the single lane there.
        let mut route = vec![
            RouteStep {
                from: a,
                to: b,
                id: None,
            },
            RouteStep {
                from: b,
                to: d,
                id: None,
            },
        ];
        assert_eq!(
            net.next_lane(current, Some(&mut route), [99.0, 4.0])
                .unwrap(),
            LaneId {
                from: b,
                to: d,
                id: 0
            }
        );
        // The finished step was dropped.
        assert_eq!(route.len(), 1);
        // A dead end keeps the lane.
        let end = LaneId {
            from: b,
            to: c,
            id: 0,
        };
        assert_eq!(net.next_lane(end, None, [199.0, 0.0]).unwrap(), end);
    }

    #[test]
    fn routes_are_found_breadth_first_in_name_order() {
        let mut net = fork();
        net.add_lane("c", "e", straight(200.0, 300.0, 0.0)).unwrap();
        net.add_lane("d", "e", straight(200.0, 300.0, 30.0))
            .unwrap();
        let [a, b, c, d, e] = ["a", "b", "c", "d", "e"].map(|n| net.node(n).unwrap());
        assert_eq!(
            net.bfs_paths(a, e, 10),
            vec![vec![a, b, c, e], vec![a, b, d, e]]
        );
        assert_eq!(net.shortest_path(a, e), vec![a, b, c, e]);
        // A start without roads: one empty path, as the reference's generator yields.
        assert_eq!(net.bfs_paths(e, a, 10), vec![Vec::<NodeId>::new()]);
        assert!(net.shortest_path(c, a).is_empty());
    }

    #[test]
    fn side_lanes_and_connected_roads() {
        let net = fork();
        let [a, b, c, d] = ["a", "b", "c", "d"].map(|n| net.node(n).unwrap());
        let l = LaneId {
            from: a,
            to: b,
            id: 0,
        };
        assert_eq!(net.side_lanes(l), vec![LaneId { id: 1, ..l }]);
        assert_eq!(net.all_side_lanes(l).len(), 2);
        let step = |from, to, id| RouteStep { from, to, id };
        // b -> d is one road on from a -> b: connected at depth 1, not 0.
        assert!(!net.is_connected_road(step(a, b, Some(0)), step(b, d, Some(0)), &[], false, 0));
        assert!(net.is_connected_road(step(a, b, Some(0)), step(b, d, Some(0)), &[], false, 1));
        // Along a route to c only, d is not reached.
        let route = [step(a, b, None), step(b, c, None)];
        assert!(!net.is_connected_road(step(a, b, Some(0)), step(b, d, Some(0)), &route, false, 1));
    }

    #[test]
    fn lanes_that_are_not_there_are_errors_naming_them() {
        let net = fork();
        let [a, b] = ["a", "b"].map(|n| net.node(n).unwrap());
        let err = net
            .lane(LaneId {
                from: a,
                to: b,
                id: 5,
            })
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("no lane (a, b, 5): the road has 2 lanes"),
            "{err}"
        );
        let err = net
            .step_lane(RouteStep {
                from: a,
                to: b,
                id: None,
            })
            .unwrap_err()
            .to_string();
        assert!(err.contains("must name one"), "{err}");
        assert!(
            RoadNetwork::new()
                .closest_lane_index([0.0, 0.0], None)
                .is_none()
        );
    }

    #[test]
    fn the_pruned_and_hinted_closest_lane_searches_find_what_a_scan_of_every_lane_finds() {
        use crate::scenarios::{exit, merge, roundabout, two_way, u_turn};
        use rl_core::rand::RngExt;
        let networks = [
            merge::road().unwrap().network,
            roundabout::road().unwrap(),
            roundabout::generic_road(35.0, 3).unwrap(),
            exit::road(
                exit::DEFAULT_LANES,
                exit::ROAD_LENGTH,
                exit::EXIT_POSITION,
                exit::EXIT_LENGTH,
            )
            .unwrap(),
            two_way::road(two_way::LENGTH).unwrap(),
            u_turn::road(u_turn::LENGTH).unwrap(),
        ];
        let mut rng = rl_core::rng_from_seed(11);
        let mut checked = 0;
        for net in &networks {
            // Points on and near lanes (where ties and near-ties are), and anywhere.
            let lanes: Vec<LaneId> = net.lanes_with_ids().map(|(id, _)| id).collect();
            for _ in 0..3000 {
                let p = if rng.random_bool(0.7) {
                    let lane = net.lane_at(lanes[rng.random_range(0..lanes.len())]);
                    let s = rng.random_range(-20.0..lane.length() + 20.0);
                    let r = (rng.random_range(-12.0..12.0_f64) * 2.0).round() / 2.0;
                    lane.position(s, r)
                } else {
                    [
                        rng.random_range(-600.0..1200.0),
                        rng.random_range(-300.0..300.0),
                    ]
                };
                let hint = lanes[rng.random_range(0..lanes.len())];
                for heading in [None, Some(0.0), Some(rng.random_range(-4.0..4.0))] {
                    let scan = net.closest_lane_scan(p, heading);
                    assert_eq!(
                        net.closest_lane_index(p, heading),
                        scan,
                        "{p:?} {heading:?}"
                    );
                    // From any lane, and from the answer itself (a vehicle's usual hint).
                    for hint in [hint, scan.unwrap()] {
                        assert_eq!(
                            net.closest_lane_index_from(hint, p, heading),
                            scan,
                            "{p:?} {heading:?} from {hint:?}"
                        );
                        // The coordinates the search hands on are the lane's own.
                        let (id, known) = net
                            .closest_lane_and_coordinates_from(hint, p, heading)
                            .unwrap();
                        let (s, r) = net.lane_at(id).local_coordinates(p);
                        let (ks, kr) = known.unwrap();
                        assert_eq!((ks.to_bits(), kr.to_bits()), (s.to_bits(), r.to_bits()));
                    }
                    checked += 1;
                }
            }
            for p in [[f64::NAN, 0.0], [1e12, 3.0], [0.0, f64::INFINITY]] {
                assert_eq!(
                    net.closest_lane_index(p, Some(0.1)),
                    net.closest_lane_scan(p, Some(0.1))
                );
                assert_eq!(
                    net.closest_lane_index_from(lanes[0], p, Some(0.1)),
                    net.closest_lane_scan(p, Some(0.1))
                );
            }
        }
        assert!(checked >= 50_000);
    }

    #[test]
    fn the_roads_arriving_at_a_node_are_listed_in_the_order_of_the_origins() {
        use crate::scenarios::{roundabout, u_turn};
        let mut crossed = RoadNetwork::new();
        let lane = || Lane::straight([0.0, 0.0], [10.0, 0.0], Default::default());
        // "b" becomes an origin after "a", but its road to "z" is added first.
        for (from, to) in [("a", "x"), ("b", "z"), ("a", "z"), ("c", "z"), ("b", "x")] {
            crossed.add_lane(from, to, lane()).unwrap();
        }
        for net in [
            crossed,
            roundabout::road().unwrap(),
            u_turn::road(u_turn::LENGTH).unwrap(),
        ] {
            for k in 0..net.node_names().len() {
                let node = NodeId(k as u32);
                let expected: Vec<NodeId> = net
                    .origins()
                    .iter()
                    .copied()
                    .filter(|&o| !net.lanes(o, node).is_empty())
                    .collect();
                assert_eq!(net.incoming(node), expected, "{}", net.name(node));
            }
        }
    }

    #[test]
    fn on_lane_coordinates_answers_as_local_coordinates_then_on_lane_at() {
        use crate::scenarios::{roundabout, u_turn};
        use rl_core::rand::RngExt;
        let mut rng = rl_core::rng_from_seed(5);
        let mut on = 0;
        for net in [
            roundabout::road().unwrap(),
            u_turn::road(u_turn::LENGTH).unwrap(),
        ] {
            for (_, lane) in net.lanes_with_ids() {
                for _ in 0..2000 {
                    let p = lane.position(
                        rng.random_range(-10.0..lane.length() + 10.0),
                        rng.random_range(-6.0..6.0),
                    );
                    for margin in [0.0, 1.0] {
                        let (s, r) = lane.local_coordinates(p);
                        let two_steps = lane.on_lane_at(s, r, margin).then_some((s, r));
                        assert_eq!(lane.on_lane_coordinates(p, margin), two_steps, "{p:?}");
                        on += usize::from(two_steps.is_some());
                    }
                }
                assert_eq!(lane.on_lane_coordinates([f64::NAN, 0.0], 1.0), None);
            }
        }
        assert!(on > 10_000, "{on}");
    }
}
