//! highway-env's other discrete-action scenarios, each in a file of its own as the
//! reference has them (`envs/*.py`). Each file's `road` builds the network its env's
//! `_make_road` builds, lane for lane and in the same order, checked against the networks
//! recorded in `data/golden/road_network.json`, and its scenarios' keys, scenes, rewards
//! and ends. [`env`] is the env of a scenario, [`any`] the env of an id, and [`golden`]
//! replays recorded highway-env episodes of every id.

pub mod any;
pub mod env;
pub mod exit;
pub mod golden;
pub mod intersection;
pub mod intersection_env;
pub mod intersection_golden;
pub mod merge;
pub mod regulation_golden;
pub mod roundabout;
pub mod two_way;
pub mod u_turn;
pub mod views;

use crate::geometry::Lanes;
use crate::lanes::{DEFAULT_WIDTH, Lane, LaneSides, LineType};
use crate::network::{LaneId, RoadNetwork};
use crate::vehicle::Vehicle;
use crate::world::NetVehicle;

/// Adds `lanes` straight lanes along +x from `start` to `start + length`, 4 m apart, on the
/// road `from -> to` (`RoadNetwork.straight_road_network` with its default angle of 0):
/// a continuous line left of lane 0 and right of the last, striped lines between.
pub fn straight_road_network(
    net: &mut RoadNetwork,
    lanes: usize,
    start: f64,
    length: f64,
    speed_limit: f64,
    (from, to): (&str, &str),
) -> crate::Result<()> {
    for lane in 0..lanes {
        let y = lane as f64 * DEFAULT_WIDTH;
        let line_types = [
            if lane == 0 {
                LineType::ContinuousLine
            } else {
                LineType::Striped
            },
            if lane == lanes - 1 {
                LineType::ContinuousLine
            } else {
                LineType::None
            },
        ];
        let sides = LaneSides {
            line_types,
            speed_limit,
            ..LaneSides::default()
        };
        net.add_lane(
            from,
            to,
            Lane::straight([start, y], [start + length, y], sides),
        )?;
    }
    Ok(())
}

/// An IDM vehicle on a lane at a distance along it, heading with the lane
/// (`RoadObject.make_on_lane`).
pub(crate) fn idm_on_lane(
    net: &RoadNetwork,
    lane: LaneId,
    longitudinal: f64,
    speed: f64,
) -> NetVehicle {
    let l = net.lane_at(lane);
    Vehicle::new_idm(
        net,
        l.position(longitudinal, 0.0),
        l.heading_at(longitudinal),
        speed,
    )
}

/// Line types by name, as the reference's `c, s, n` shorthands.
pub(crate) const C: LineType = LineType::Continuous;
pub(crate) const CL: LineType = LineType::ContinuousLine;
pub(crate) const S: LineType = LineType::Striped;
pub(crate) const N: LineType = LineType::None;

/// Sides with these line types and the defaults otherwise.
pub(crate) fn lines(left: LineType, right: LineType) -> LaneSides {
    LaneSides {
        line_types: [left, right],
        ..LaneSides::default()
    }
}

/// `np.deg2rad`: `x * (pi / 180)`.
pub(crate) fn deg2rad(x: f64) -> f64 {
    x * (std::f64::consts::PI / 180.0)
}

#[cfg(test)]
mod tests;
