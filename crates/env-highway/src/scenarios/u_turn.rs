//! u-turn-v0 (`envs/u_turn_env.py`): two lanes, a counter-clockwise half circle, and two
//! lanes back.

use crate::lanes::{DEFAULT_WIDTH, Lane};
use crate::network::RoadNetwork;

use super::{C, CL, N, S, deg2rad, lines};

/// Length of the straight parts \[m\] (`_make_road`'s default).
pub const LENGTH: f64 = 128.0;
/// Radius of the inner lane of the turn \[m\].
pub const RADIUS: f64 = 20.0;

/// The road of `_make_road(length)`: `a -> b` (lower, left to right), the turn `b -> c`,
/// and `c -> d` (upper, right to left).
pub fn road(length: f64) -> crate::Result<RoadNetwork> {
    let mut net = RoadNetwork::new();
    net.add_lane(
        "c",
        "d",
        Lane::straight([length, DEFAULT_WIDTH], [0.0, DEFAULT_WIDTH], lines(CL, S)),
    )?;
    net.add_lane(
        "c",
        "d",
        Lane::straight([length, 0.0], [0.0, 0.0], lines(N, CL)),
    )?;
    let center = [length, DEFAULT_WIDTH + 20.0];
    let alpha = 0.0;
    let radii = [RADIUS, RADIUS + DEFAULT_WIDTH];
    let line = [lines(C, S), lines(N, C)];
    for lane in 0..2 {
        net.add_lane(
            "b",
            "c",
            Lane::circular(
                center,
                radii[lane],
                deg2rad(90.0 - alpha),
                deg2rad(-90.0 + alpha),
                false,
                line[lane].clone(),
            ),
        )?;
    }
    let offset = 2.0 * RADIUS;
    let y0 = (2.0 * DEFAULT_WIDTH + offset) - DEFAULT_WIDTH;
    net.add_lane(
        "a",
        "b",
        Lane::straight([0.0, y0], [length, y0], lines(CL, S)),
    )?;
    let y1 = 2.0 * DEFAULT_WIDTH + offset;
    net.add_lane(
        "a",
        "b",
        Lane::straight([0.0, y1], [length, y1], lines(N, CL)),
    )?;
    Ok(net)
}
