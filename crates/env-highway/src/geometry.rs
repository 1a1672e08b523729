//! What a vehicle asks of the road it drives on, as two traits: [`LaneGeometry`] (one
//! lane's coordinates) and [`Lanes`] (the lanes of a road, how they follow each other).
//!
//! The kinematics, the controllers and the IDM and MOBIL models (`vehicle`, `behavior`) are
//! written once against them. highway-v0's straight road (`road::RoadNetwork`) implements
//! them with its lanes along +x, and highway-env's general network
//! (`network::RoadNetwork`) with lanes of every kind; each call is resolved at compile
//! time, so highway-v0's hot path is the code it was.

use std::fmt::Debug;

/// One lane, as a vehicle sees it (`AbstractLane`).
pub trait LaneGeometry {
    /// Local coordinates `(longitudinal, lateral)` of a world position \[m\].
    fn local_coordinates(&self, position: [f64; 2]) -> (f64, f64);
    /// Heading of the lane at a longitudinal coordinate \[rad\].
    fn heading_at(&self, longitudinal: f64) -> f64;
    /// Whether a position is on the lane (`on_lane` with margin 0).
    fn is_on_lane(&self, position: [f64; 2]) -> bool;
    /// Whether a vehicle at a position may change into the lane (`is_reachable_from`).
    fn reachable_from(&self, position: [f64; 2]) -> bool;
    /// Whether a position is past the lane's end, less half a vehicle (`after_end`).
    fn is_after_end(&self, position: [f64; 2]) -> bool;
    /// [`LaneGeometry::is_after_end`] of a position whose longitudinal coordinate on the
    /// lane is known.
    fn is_after_end_at(&self, position: [f64; 2], longitudinal: f64) -> bool {
        let _ = longitudinal;
        self.is_after_end(position)
    }
    /// The lane's speed limit \[m/s\].
    fn limit(&self) -> f64;
}

/// The IDM's class-level parameters that an env may change for its traffic (the
/// reference writes them onto `IDMVehicle`; intersection-v0 does, for a lower jam
/// distance and other accelerations). Here they belong to the road the traffic drives.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IdmParams {
    /// Desired maximum acceleration \[m/s^2\] (`COMFORT_ACC_MAX`).
    pub comfort_acc_max: f64,
    /// Desired maximum deceleration \[m/s^2\] (`COMFORT_ACC_MIN`).
    pub comfort_acc_min: f64,
    /// Desired jam distance to the front vehicle \[m\] (`DISTANCE_WANTED`).
    pub distance_wanted: f64,
}

impl IdmParams {
    /// `IDMVehicle`'s own values: 3, -5 and `5 + LENGTH`.
    pub const HIGHWAY_ENV: IdmParams = IdmParams {
        comfort_acc_max: 3.0,
        comfort_acc_min: -5.0,
        distance_wanted: 5.0 + 5.0,
    };
}

impl Default for IdmParams {
    fn default() -> Self {
        IdmParams::HIGHWAY_ENV
    }
}

/// The lanes of a road, as vehicles drive them (`RoadNetwork`).
pub trait Lanes {
    /// A lane's index: the reference's `(from, to, id)`.
    type Index: Copy + PartialEq + Debug;
    /// A lane.
    type Lane: LaneGeometry;
    /// A vehicle's planned route (`ControlledVehicle.route`); `()` where there is nothing
    /// to plan.
    type Route: Clone + PartialEq + Debug + Default;
    /// Whether a vehicle keeps its coordinates on its lane from one step for the next
    /// frame's questions: worth it where a lane's coordinates cost trigonometry (arcs),
    /// not on the straight highway.
    const REMEMBERS_COORDINATES: bool = false;

    /// The lane of an index the road gave.
    fn lane_at(&self, index: Self::Index) -> &Self::Lane;
    /// The IDM parameters of the road's traffic (the reference's by default).
    #[inline]
    fn idm(&self) -> IdmParams {
        IdmParams::HIGHWAY_ENV
    }
    /// The lane closest to a position and heading (`get_closest_lane_index`).
    fn closest_lane(&self, position: [f64; 2], heading: f64) -> Self::Index;
    /// [`Lanes::closest_lane`] for a vehicle that was on `current`: the same lane, found
    /// sooner where the road can use the hint.
    fn closest_lane_from(
        &self,
        current: Self::Index,
        position: [f64; 2],
        heading: f64,
    ) -> Self::Index {
        let _ = current;
        self.closest_lane(position, heading)
    }
    /// [`Lanes::closest_lane_from`] with the position's local coordinates on the lane
    /// found, where the search measured them.
    fn closest_lane_and_coordinates_from(
        &self,
        current: Self::Index,
        position: [f64; 2],
        heading: f64,
    ) -> (Self::Index, Option<(f64, f64)>) {
        (self.closest_lane_from(current, position, heading), None)
    }
    /// The lane to follow after `current` (`next_lane`), following and consuming `route`.
    fn lane_after(
        &self,
        current: Self::Index,
        route: &mut Self::Route,
        position: [f64; 2],
    ) -> Self::Index;
    /// The lane `step` ids from `index` on its road, clipped to the road's lanes (the
    /// target of `LANE_LEFT`, -1, and `LANE_RIGHT`, +1).
    fn lane_beside(&self, index: Self::Index, step: i64) -> Self::Index;
    /// Whether two lanes are on the same road (`lane_index[:2] == other[:2]`).
    fn same_road(a: Self::Index, b: Self::Index) -> bool;
}
