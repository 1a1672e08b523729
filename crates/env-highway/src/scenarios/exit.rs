//! exit-v0 (`envs/exit_env.py`): a highway with an extra lane where an exit curves away.

use std::f64::consts::PI;

use crate::lanes::{DEFAULT_WIDTH, Lane, LaneSides};
use crate::network::RoadNetwork;

use super::straight_road_network;

/// Lanes of exit-v0's highway (its `lanes_count`).
pub const DEFAULT_LANES: usize = 6;
/// Length of the road \[m\] (`_create_road`'s default).
pub const ROAD_LENGTH: f64 = 1000.0;
/// Where the exit lane begins \[m\].
pub const EXIT_POSITION: f64 = 400.0;
/// Length of the stretch with the extra lane \[m\].
pub const EXIT_LENGTH: f64 = 100.0;
/// Radius of the exit's curve \[m\].
pub const EXIT_RADIUS: f64 = 150.0;

/// The road of `_create_road(road_length, exit_position, exit_length)` for `lanes` lanes:
/// `0 -> 1`, then `lanes + 1` lanes on `1 -> 2`, then `2 -> 3`, every lane's speed limit
/// `26 - 3.4 * id`, and the forbidden quarter circle `2 -> exit`.
pub fn road(
    lanes: usize,
    road_length: f64,
    exit_position: f64,
    exit_length: f64,
) -> crate::Result<RoadNetwork> {
    let mut net = RoadNetwork::new();
    straight_road_network(&mut net, lanes, 0.0, exit_position, 30.0, ("0", "1"))?;
    straight_road_network(
        &mut net,
        lanes + 1,
        exit_position,
        exit_length,
        30.0,
        ("1", "2"),
    )?;
    straight_road_network(
        &mut net,
        lanes,
        exit_position + exit_length,
        road_length - exit_position - exit_length,
        30.0,
        ("2", "3"),
    )?;
    net.set_speed_limits(|id| 26.0 - 3.4 * id as f64);
    let start = [exit_position + exit_length, lanes as f64 * DEFAULT_WIDTH];
    let center = [start[0] + 0.0, start[1] + EXIT_RADIUS];
    let lane = Lane::circular(
        center,
        EXIT_RADIUS,
        3.0 * PI / 2.0,
        2.0 * PI,
        true,
        LaneSides {
            forbidden: true,
            ..LaneSides::default()
        },
    );
    net.add_lane("2", "exit", lane)?;
    Ok(net)
}
