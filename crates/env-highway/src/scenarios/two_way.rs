//! two-way-v0 (`envs/two_way_env.py`): a two-lane road with one lane of oncoming traffic.

use crate::lanes::{DEFAULT_WIDTH, Lane};
use crate::network::RoadNetwork;

use super::{CL, N, S, lines};

/// Length of the road \[m\] (`_make_road`'s default).
pub const LENGTH: f64 = 800.0;

/// The road of `_make_road(length)`: lanes 0 and 1 from `a` to `b`, and the oncoming lane
/// from `b` back to `a` on top of lane 0.
pub fn road(length: f64) -> crate::Result<RoadNetwork> {
    let mut net = RoadNetwork::new();
    net.add_lane(
        "a",
        "b",
        Lane::straight([0.0, 0.0], [length, 0.0], lines(CL, S)),
    )?;
    net.add_lane(
        "a",
        "b",
        Lane::straight([0.0, DEFAULT_WIDTH], [length, DEFAULT_WIDTH], lines(N, CL)),
    )?;
    net.add_lane(
        "b",
        "a",
        Lane::straight([length, 0.0], [0.0, 0.0], lines(N, N)),
    )?;
    Ok(net)
}
