//! The road: straight lanes and the straight-road network of highway-env (`road/lane.py`, `road/road.py`).
//!
//! Every lane of the highway goes from node `"0"` to node `"1"`; a lane index
//! `("0", "1", id)` is therefore stored as its `id` alone ([`LaneIndex`]).

use crate::geometry::{LaneGeometry, Lanes};

/// Default lane width \[m\] (`AbstractLane.DEFAULT_WIDTH`).
pub const LANE_WIDTH: f64 = 4.0;
/// Vehicle length used by the lane geometry \[m\] (`AbstractLane.VEHICLE_LENGTH`).
pub const LANE_VEHICLE_LENGTH: f64 = 5.0;
/// Length of the highway's lanes \[m\] (`RoadNetwork.straight_road_network`).
pub const ROAD_LENGTH: f64 = 10_000.0;
/// Speed limit of the highway's lanes \[m/s\] (`HighwayEnv._create_road`).
pub const SPEED_LIMIT: f64 = 30.0;
/// Coordinates up to this magnitude \[m\] let [`RoadNetwork::lanes_near`] pick the few
/// lanes near a position instead of looking at every lane (rounding at this size is
/// below 1e-6 m, far below the 4 m between lanes).
pub const MAX_INDEXED_COORDINATE: f64 = 1e9;
/// Origin node name of every highway lane.
pub const FROM_NODE: &str = "0";
/// Destination node name of every highway lane.
pub const TO_NODE: &str = "1";

/// The index of a lane of the straight road: the reference's `("0", "1", id)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct LaneIndex(pub usize);

impl LaneIndex {
    /// The lane id (the third element of the reference's tuple).
    pub fn id(self) -> usize {
        self.0
    }
}

/// Kind of line painted on a side of a lane (`LineType`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LineType {
    /// No line.
    None,
    /// Dashed line.
    Striped,
    /// Continuous line.
    Continuous,
    /// Continuous line at the border of the road.
    ContinuousLine,
}

/// A straight lane along the x axis, from `(start_x, y)` to `(start_x + length, y)`.
///
/// The highway's lanes all point along +x, so the reference's general
/// `local_coordinates` (a dot product with the unit direction `(1, 0)`) is
/// exactly `(x - start_x, y - y0)`, bit for bit.
#[derive(Debug, Clone, PartialEq)]
pub struct StraightLane {
    /// Start of the lane centre line \[m\].
    pub start: [f64; 2],
    /// Lane length \[m\].
    pub length: f64,
    /// Lane width \[m\].
    pub width: f64,
    /// Speed limit \[m/s\].
    pub speed_limit: f64,
    /// Lines on the (left, right) side.
    pub line_types: [LineType; 2],
    /// Lane changes into this lane are forbidden.
    pub forbidden: bool,
}

impl StraightLane {
    /// World position of local coordinates `(s, r)` \[m\].
    pub fn position(&self, longitudinal: f64, lateral: f64) -> [f64; 2] {
        // start + s * (1, 0) + r * (-0, 1), term by term as the reference.
        [
            self.start[0] + longitudinal * 1.0 + lateral * -0.0,
            self.start[1] + longitudinal * 0.0 + lateral * 1.0,
        ]
    }

    /// Local coordinates `(s, r)` of a world position \[m\].
    #[inline]
    pub fn local_coordinates(&self, position: [f64; 2]) -> (f64, f64) {
        (position[0] - self.start[0], position[1] - self.start[1])
    }

    /// Heading of the lane at `longitudinal` \[rad\]: 0 for the highway.
    pub fn heading_at(&self, _longitudinal: f64) -> f64 {
        0.0
    }

    /// Whether a position with local coordinates `(s, r)` is on the lane, with a lateral `margin` \[m\].
    #[inline]
    pub fn on_lane_local(&self, s: f64, r: f64, margin: f64) -> bool {
        r.abs() <= self.width / 2.0 + margin
            && -LANE_VEHICLE_LENGTH <= s
            && s < self.length + LANE_VEHICLE_LENGTH
    }

    /// Whether a world position is on the lane (`on_lane` with margin 0).
    pub fn on_lane(&self, position: [f64; 2]) -> bool {
        let (s, r) = self.local_coordinates(position);
        self.on_lane_local(s, r, 0.0)
    }

    /// Whether a vehicle at `position` may change into this lane (`is_reachable_from`).
    pub fn is_reachable_from(&self, position: [f64; 2]) -> bool {
        if self.forbidden {
            return false;
        }
        let (s, r) = self.local_coordinates(position);
        r.abs() <= 2.0 * self.width && 0.0 <= s && s < self.length + LANE_VEHICLE_LENGTH
    }

    /// Whether `position` lies past the end of the lane (`after_end`).
    pub fn after_end(&self, position: [f64; 2]) -> bool {
        let (s, _) = self.local_coordinates(position);
        s > self.length - LANE_VEHICLE_LENGTH / 2.0
    }

    /// The reference's `distance_with_heading` with weight 1, term by term.
    #[inline]
    pub fn distance_with_heading(&self, position: [f64; 2], heading: f64) -> f64 {
        let (s, r) = self.local_coordinates(position);
        let angle = wrap_to_pi(heading - self.heading_at(s)).abs();
        r.abs() + py_max0(s - self.length) + py_max0(0.0 - s) + angle
    }
}

/// Python's `max(x, 0)`: `x` unless `0 > x`.
#[inline]
fn py_max0(x: f64) -> f64 {
    if 0.0 > x { 0.0 } else { x }
}

/// `((x + pi) mod 2 pi) - pi` with the floored modulo of numpy (`utils.wrap_to_pi`).
#[inline]
pub fn wrap_to_pi(x: f64) -> f64 {
    use std::f64::consts::PI;
    let y = x + PI;
    // The modulo of a value already in [0, 2 pi) is the value itself, exactly.
    let wrapped = if (0.0..2.0 * PI).contains(&y) {
        y
    } else {
        py_mod(y, 2.0 * PI)
    };
    wrapped - PI
}

/// Python's float modulo: the result has the sign of the divisor.
#[inline]
pub fn py_mod(a: f64, b: f64) -> f64 {
    let m = a % b;
    if m != 0.0 && ((b < 0.0) != (m < 0.0)) {
        m + b
    } else {
        m
    }
}

/// Python's float floor division `a // b` (CPython's `float_floor_div`): the quotient
/// from the same `fmod` as [`py_mod`], floored, rounded up when the floor is more than half
/// below it, and a zero carrying the sign of `a / b`.
pub fn py_floor_div(a: f64, b: f64) -> f64 {
    let m = a % b;
    let mut div = (a - m) / b;
    if m != 0.0 && ((b < 0.0) != (m < 0.0)) {
        div -= 1.0;
    }
    if div != 0.0 {
        let mut f = div.floor();
        if div - f > 0.5 {
            f += 1.0;
        }
        f
    } else {
        0.0f64.copysign(a / b)
    }
}

/// The straight-road network of `lanes_count` parallel lanes (`RoadNetwork.straight_road_network`).
#[derive(Debug, Clone, PartialEq)]
pub struct RoadNetwork {
    lanes: Vec<StraightLane>,
}

impl RoadNetwork {
    /// `lanes` lanes of `length` metres starting at x = 0, lane `i` centred on y = 4 i.
    /// A road has at least one lane: 0 counts as 1 (the env's config rejects 0).
    pub fn straight(lanes: usize, length: f64, speed_limit: f64) -> Self {
        let lanes = lanes.max(1);
        let lanes = (0..lanes)
            .map(|i| StraightLane {
                start: [0.0, i as f64 * LANE_WIDTH],
                length,
                width: LANE_WIDTH,
                speed_limit,
                line_types: [
                    if i == 0 {
                        LineType::ContinuousLine
                    } else {
                        LineType::Striped
                    },
                    if i + 1 == lanes {
                        LineType::ContinuousLine
                    } else {
                        LineType::None
                    },
                ],
                forbidden: false,
            })
            .collect();
        RoadNetwork { lanes }
    }

    /// The highway of `lanes` lanes: 10 km long, speed limit 30 m/s.
    pub fn highway(lanes: usize) -> Self {
        Self::straight(lanes, ROAD_LENGTH, SPEED_LIMIT)
    }

    /// Number of lanes.
    pub fn lanes_count(&self) -> usize {
        self.lanes.len()
    }

    /// All lanes, by id.
    pub fn lanes(&self) -> &[StraightLane] {
        &self.lanes
    }

    /// The lane of an index.
    #[inline]
    pub fn lane(&self, index: LaneIndex) -> &StraightLane {
        &self.lanes[index.0]
    }

    /// The lane closest to a position and heading (`get_closest_lane_index`):
    /// the first lane of smallest `distance_with_heading`.
    ///
    /// Only the lanes of [`RoadNetwork::lanes_near`] can be closest, so only they
    /// are compared: the cost does not grow with the number of lanes.
    pub fn closest_lane_index(&self, position: [f64; 2], heading: f64) -> LaneIndex {
        let candidates = if heading.is_finite() {
            self.lanes_near(position, 2)
        } else {
            0..self.lanes.len()
        };
        self.closest_lane_among(candidates, position, heading)
    }

    /// [`RoadNetwork::closest_lane_index`] over the lanes of `candidates`, as the
    /// reference compares them all.
    fn closest_lane_among(
        &self,
        candidates: std::ops::Range<usize>,
        position: [f64; 2],
        heading: f64,
    ) -> LaneIndex {
        // Every lane of the highway has heading 0: the angle term is common to all
        // lanes, computed once and added last, as `distance_with_heading` does.
        let angle = wrap_to_pi(heading - 0.0).abs();
        let mut best = candidates.start;
        let mut best_distance = f64::INFINITY;
        for i in candidates {
            let lane = &self.lanes[i];
            let (s, r) = lane.local_coordinates(position);
            let d = r.abs() + py_max0(s - lane.length) + py_max0(0.0 - s) + angle;
            // numpy's argmin keeps the first minimum (and a NaN wins).
            if d < best_distance || (d.is_nan() && !best_distance.is_nan()) {
                best = i;
                best_distance = d;
            }
        }
        LaneIndex(best)
    }

    /// The lanes whose centre line is at most `reach` lanes from the one nearest to
    /// `position` laterally: ids `c - reach ..= c + reach` where `c` is the nearest, or
    /// every lane when the position is not finite or beyond `MAX_INDEXED_COORDINATE`.
    ///
    /// Every lane starts at x = 0, has the same length and lies `LANE_WIDTH` beside the
    /// previous one, so a lane `k` ids further from the position than lane `c` is at
    /// least `4 (k - 1)` m further laterally and differs in nothing else: with
    /// coordinates below `MAX_INDEXED_COORDINATE`, rounding (below 1e-6 m) cannot
    /// close that gap for `k >= 2`.
    pub fn lanes_near(&self, position: [f64; 2], reach: usize) -> std::ops::Range<usize> {
        let n = self.lanes.len();
        let moderate = |c: f64| c.is_finite() && c.abs() <= MAX_INDEXED_COORDINATE;
        if !(moderate(position[0]) && moderate(position[1])) {
            return 0..n;
        }
        let nearest = (position[1] / LANE_WIDTH)
            .round()
            .clamp(0.0, (n - 1) as f64) as usize;
        nearest.saturating_sub(reach)..(nearest + reach + 1).min(n)
    }

    /// The lanes next to a lane, left (id - 1) first, then right (`side_lanes`).
    pub fn side_lanes(&self, index: LaneIndex) -> impl Iterator<Item = LaneIndex> + use<> {
        let left = (index.0 > 0).then(|| LaneIndex(index.0 - 1));
        let right = (index.0 + 1 < self.lanes.len()).then(|| LaneIndex(index.0 + 1));
        left.into_iter().chain(right)
    }

    /// The lane to follow after the end of `index` (`next_lane`): the straight road
    /// has no successor road, so the reference keeps the current lane.
    pub fn next_lane(&self, index: LaneIndex) -> LaneIndex {
        index
    }
}

/// The straight lane as a vehicle sees it: its own methods, which are the general
/// straight lane's arithmetic for +x.
impl LaneGeometry for StraightLane {
    #[inline]
    fn local_coordinates(&self, position: [f64; 2]) -> (f64, f64) {
        StraightLane::local_coordinates(self, position)
    }
    #[inline]
    fn heading_at(&self, longitudinal: f64) -> f64 {
        StraightLane::heading_at(self, longitudinal)
    }
    #[inline]
    fn is_on_lane(&self, position: [f64; 2]) -> bool {
        self.on_lane(position)
    }
    #[inline]
    fn reachable_from(&self, position: [f64; 2]) -> bool {
        self.is_reachable_from(position)
    }
    #[inline]
    fn is_after_end(&self, position: [f64; 2]) -> bool {
        self.after_end(position)
    }
    #[inline]
    fn limit(&self) -> f64 {
        self.speed_limit
    }
}

/// The straight road: one road of parallel lanes, nothing to plan.
impl Lanes for RoadNetwork {
    type Index = LaneIndex;
    type Lane = StraightLane;
    type Route = ();

    #[inline]
    fn lane_at(&self, index: LaneIndex) -> &StraightLane {
        self.lane(index)
    }
    #[inline]
    fn closest_lane(&self, position: [f64; 2], heading: f64) -> LaneIndex {
        self.closest_lane_index(position, heading)
    }
    #[inline]
    fn lane_after(&self, current: LaneIndex, _route: &mut (), _position: [f64; 2]) -> LaneIndex {
        self.next_lane(current)
    }
    #[inline]
    fn lane_beside(&self, index: LaneIndex, step: i64) -> LaneIndex {
        LaneIndex((index.0 as i64 + step).clamp(0, self.lanes_count() as i64 - 1) as usize)
    }
    #[inline]
    fn same_road(_a: LaneIndex, _b: LaneIndex) -> bool {
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lanes_are_four_metres_apart_and_ten_km_long() {
        let net = RoadNetwork::highway(4);
        assert_eq!(net.lanes_count(), 4);
        let lane = net.lane(LaneIndex(2));
        assert_eq!(lane.position(100.0, 0.0), [100.0, 8.0]);
        assert_eq!(lane.local_coordinates([50.0, 9.0]), (50.0, 1.0));
        assert!(lane.on_lane([50.0, 9.9]));
        assert!(!lane.on_lane([50.0, 10.1]));
        assert!(lane.on_lane([10_004.0, 8.0]));
        assert!(!lane.on_lane([10_005.0, 8.0]));
        assert!(lane.is_reachable_from([0.0, 0.0]));
        assert!(!lane.is_reachable_from([-0.1, 8.0]));
        assert!(lane.after_end([9_998.0, 8.0]));
        assert_eq!(net.lanes()[0].line_types[0], LineType::ContinuousLine);
        assert_eq!(net.lanes()[3].line_types[1], LineType::ContinuousLine);
    }

    #[test]
    fn closest_lane_breaks_ties_to_the_lower_id() {
        let net = RoadNetwork::highway(3);
        assert_eq!(net.closest_lane_index([10.0, 2.0], 0.0), LaneIndex(0));
        assert_eq!(net.closest_lane_index([10.0, 2.0001], 0.0), LaneIndex(1));
        assert_eq!(net.closest_lane_index([10.0, 30.0], 0.3), LaneIndex(2));
        assert_eq!(net.closest_lane_index([10.0, -3.0], 0.0), LaneIndex(0));
    }

    #[test]
    fn the_nearby_lanes_give_the_closest_lane_of_a_scan_of_every_lane() {
        use rl_core::rand::RngExt;
        let mut rng = rl_core::rng_from_seed(3);
        let mut checked = 0;
        for lanes in [1, 2, 3, 7, 40] {
            let net = RoadNetwork::highway(lanes);
            let width = lanes as f64 * LANE_WIDTH;
            let mut positions = vec![
                [10.0, 2.0],
                [10.0, 6.0],
                [-3.0, -2.0],
                [1e9, 4.0 * lanes as f64 + 2.0],
                [f64::NAN, 1.0],
                [1.0, f64::INFINITY],
                [1e12, 2.0],
            ];
            for _ in 0..2000 {
                let x = rng.random_range(-50.0..10_100.0);
                // Coarse values make exact ties between two lanes common.
                let y = (rng.random_range(-40.0..width + 40.0) * 4.0_f64).round() / 4.0;
                positions.push([x, y]);
            }
            for p in positions {
                for heading in [0.0, 0.3, -2.0, f64::NAN] {
                    let all = net.closest_lane_among(0..lanes, p, heading);
                    assert_eq!(net.closest_lane_index(p, heading), all, "{p:?} {heading}");
                    checked += 1;
                }
            }
        }
        assert!(checked > 40_000);
    }

    #[test]
    fn side_lanes_list_left_then_right() {
        let net = RoadNetwork::highway(3);
        let s: Vec<_> = net.side_lanes(LaneIndex(1)).collect();
        assert_eq!(s, vec![LaneIndex(0), LaneIndex(2)]);
        let s: Vec<_> = net.side_lanes(LaneIndex(0)).collect();
        assert_eq!(s, vec![LaneIndex(1)]);
    }

    #[test]
    fn wrap_to_pi_uses_the_floored_modulo() {
        assert!((wrap_to_pi(3.0 * std::f64::consts::PI) + std::f64::consts::PI).abs() < 1e-12);
        assert!((wrap_to_pi(-0.5) + 0.5).abs() < 1e-15);
        assert_eq!(py_mod(-1.0, 3.0), 2.0);
    }
}
