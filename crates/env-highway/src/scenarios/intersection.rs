//! intersection-v0's road (`envs/intersection_env.py`, `_make_road`): a four-way crossing
//! of two two-way roads, each approach with its right turn, left turn and straight lane
//! across, and lane priorities that give the horizontal road the right of way. The first
//! floor of the intersection: no id builds an env on it yet.

use crate::lanes::{DEFAULT_WIDTH, Lane, LaneSides, LineType};
use crate::network::RoadNetwork;

use super::{C, N, S, deg2rad};

/// Radius of a right turn \[m\] (`lane_width + 5`).
pub const RIGHT_TURN_RADIUS: f64 = DEFAULT_WIDTH + 5.0;
/// Radius of a left turn \[m\] (`right_turn_radius + lane_width`).
pub const LEFT_TURN_RADIUS: f64 = RIGHT_TURN_RADIUS + DEFAULT_WIDTH;
/// Distance from the centre to where an approach ends \[m\].
pub const OUTER_DISTANCE: f64 = RIGHT_TURN_RADIUS + DEFAULT_WIDTH / 2.0;
/// Length of an approach and of an exit \[m\] (`50 + 50`).
pub const ACCESS_LENGTH: f64 = 50.0 + 50.0;
/// Speed limit of every lane \[m/s\].
pub const SPEED_LIMIT: f64 = 10.0;

/// A rotation by `angle` about the origin, applied as the reference's `rotation @ v`.
#[derive(Debug, Clone, Copy)]
struct Rotation {
    cos: f64,
    sin: f64,
}

impl Rotation {
    fn new(angle: f64) -> Self {
        Rotation {
            cos: angle.cos(),
            sin: angle.sin(),
        }
    }

    fn apply(self, v: [f64; 2]) -> [f64; 2] {
        [
            self.cos * v[0] + -self.sin * v[1],
            self.sin * v[0] + self.cos * v[1],
        ]
    }
}

fn sides(left: LineType, right: LineType, priority: i64) -> LaneSides {
    LaneSides {
        line_types: [left, right],
        priority,
        speed_limit: SPEED_LIMIT,
        ..LaneSides::default()
    }
}

/// The road of `_make_road`. Nodes are `o` (outer) or `ir` / `il` (inner right / left)
/// with the corner: 0 south, 1 west, 2 north, 3 east. Priorities: 3 on the horizontal
/// road's straight lanes and right turns, 2 on its left turns, 1 and 0 on the vertical
/// road's.
pub fn road() -> crate::Result<RoadNetwork> {
    let w = DEFAULT_WIDTH;
    let mut net = RoadNetwork::new();
    for corner in 0..4usize {
        let angle = deg2rad(90.0 * corner as f64);
        let priority = if corner % 2 == 1 { 3 } else { 1 };
        let rotation = Rotation::new(angle);
        let (before, after, across) = ((corner + 3) % 4, (corner + 1) % 4, (corner + 2) % 4);
        let (o, ir) = (format!("o{corner}"), format!("ir{corner}"));
        // Incoming.
        net.add_lane(
            &o,
            &ir,
            Lane::straight(
                rotation.apply([w / 2.0, ACCESS_LENGTH + OUTER_DISTANCE]),
                rotation.apply([w / 2.0, OUTER_DISTANCE]),
                sides(S, C, priority),
            ),
        )?;
        // Right turn.
        net.add_lane(
            &ir,
            &format!("il{before}"),
            Lane::circular(
                rotation.apply([OUTER_DISTANCE, OUTER_DISTANCE]),
                RIGHT_TURN_RADIUS,
                angle + deg2rad(180.0),
                angle + deg2rad(270.0),
                true,
                sides(N, C, priority),
            ),
        )?;
        // Left turn.
        net.add_lane(
            &ir,
            &format!("il{after}"),
            Lane::circular(
                rotation.apply([-LEFT_TURN_RADIUS + w / 2.0, LEFT_TURN_RADIUS - w / 2.0]),
                LEFT_TURN_RADIUS,
                angle + deg2rad(0.0),
                angle + deg2rad(-90.0),
                false,
                sides(N, N, priority - 1),
            ),
        )?;
        // Straight across.
        net.add_lane(
            &ir,
            &format!("il{across}"),
            Lane::straight(
                rotation.apply([w / 2.0, OUTER_DISTANCE]),
                rotation.apply([w / 2.0, -OUTER_DISTANCE]),
                sides(S, N, priority),
            ),
        )?;
        // Exit, towards the outer node of the corner before.
        let start = rotation.apply([ACCESS_LENGTH + OUTER_DISTANCE, w / 2.0]);
        let end = rotation.apply([OUTER_DISTANCE, w / 2.0]);
        net.add_lane(
            &format!("il{before}"),
            &format!("o{before}"),
            Lane::straight(end, start, sides(N, C, priority)),
        )?;
    }
    Ok(net)
}
