//! The 5 x 5 map with its walls and four pads, the state encoding and the action mask.

use crate::{Error, Result};

/// The map as Gymnasium draws it (gymnasium/envs/toy_text/taxi.py, `MAP`).
///
/// Row `1 + r`, column `2 * c + 1` is the cell of grid square `(r, c)`; the
/// characters either side of it are `:` where the taxi may pass and `|`
/// where a wall blocks an east or west move. North and south moves meet no
/// walls, only the border.
pub const MAP: [&str; 7] = [
    "+---------+",
    "|R: | : :G|",
    "| : | : : |",
    "| : : : : |",
    "| | : | : |",
    "|Y| : |B: |",
    "+---------+",
];

/// Grid rows.
pub const NUM_ROWS: usize = 5;
/// Grid columns.
pub const NUM_COLS: usize = 5;
/// Passenger locations: the four pads and "in the taxi".
pub const NUM_PASSENGER_LOCS: usize = 5;
/// Destinations: the four pads.
pub const NUM_DESTINATIONS: usize = 4;
/// Number of states, `25 * 5 * 4`.
pub const NUM_STATES: usize = NUM_ROWS * NUM_COLS * NUM_PASSENGER_LOCS * NUM_DESTINATIONS;
/// Number of actions.
pub const NUM_ACTIONS: usize = 6;

/// The pads `(row, col)` in index order: 0 Red, 1 Green, 2 Yellow, 3 Blue.
pub const LOCS: [(usize, usize); 4] = [(0, 0), (0, 4), (4, 0), (4, 3)];
/// The passenger location that means "in the taxi".
pub const IN_TAXI: usize = 4;

/// Action 0: move south (down).
pub const SOUTH: usize = 0;
/// Action 1: move north (up).
pub const NORTH: usize = 1;
/// Action 2: move east (right).
pub const EAST: usize = 2;
/// Action 3: move west (left).
pub const WEST: usize = 3;
/// Action 4: pick the passenger up.
pub const PICKUP: usize = 4;
/// Action 5: drop the passenger off.
pub const DROPOFF: usize = 5;
/// The action names Gymnasium's ANSI render prints after a step.
pub const ACTION_NAMES: [&str; NUM_ACTIONS] =
    ["South", "North", "East", "West", "Pickup", "Dropoff"];

/// The map character at text row `r`, text column `c`.
#[inline]
pub(crate) fn map_char(r: usize, c: usize) -> u8 {
    MAP[r].as_bytes()[c]
}

/// No wall between grid square `(row, col)` and its east neighbour.
#[inline]
pub(crate) fn east_open(row: usize, col: usize) -> bool {
    map_char(1 + row, 2 * col + 2) == b':'
}

/// No wall between grid square `(row, col)` and its west neighbour.
#[inline]
pub(crate) fn west_open(row: usize, col: usize) -> bool {
    map_char(1 + row, 2 * col) == b':'
}

/// `encode` without range checks, for in-range components.
#[inline]
pub(crate) const fn encode_unchecked(
    taxi_row: usize,
    taxi_col: usize,
    pass_loc: usize,
    dest: usize,
) -> usize {
    ((taxi_row * NUM_COLS + taxi_col) * NUM_PASSENGER_LOCS + pass_loc) * NUM_DESTINATIONS + dest
}

/// `decode` without the range check, for states below 500.
#[inline]
pub(crate) const fn decode_unchecked(state: usize) -> (usize, usize, usize, usize) {
    let dest = state % NUM_DESTINATIONS;
    let rest = state / NUM_DESTINATIONS;
    let pass_loc = rest % NUM_PASSENGER_LOCS;
    let rest = rest / NUM_PASSENGER_LOCS;
    (rest / NUM_COLS, rest % NUM_COLS, pass_loc, dest)
}

/// The state index of a taxi at `(taxi_row, taxi_col)` with the passenger at
/// `pass_loc` (0-3 a pad, 4 in the taxi) and destination `dest` (0-3):
/// `((taxi_row * 5 + taxi_col) * 5 + pass_loc) * 4 + dest`, as Gymnasium's `encode`.
///
/// ```
/// assert_eq!(env_taxi::encode(3, 1, 2, 0).unwrap(), 328);
/// assert!(env_taxi::encode(5, 0, 0, 0).is_err());
/// ```
pub fn encode(taxi_row: usize, taxi_col: usize, pass_loc: usize, dest: usize) -> Result<usize> {
    for (name, value, bound) in [
        ("taxi_row", taxi_row, NUM_ROWS),
        ("taxi_col", taxi_col, NUM_COLS),
        ("pass_loc", pass_loc, NUM_PASSENGER_LOCS),
        ("dest", dest, NUM_DESTINATIONS),
    ] {
        if value >= bound {
            return Err(Error::InvalidComponent { name, value, bound });
        }
    }
    Ok(encode_unchecked(taxi_row, taxi_col, pass_loc, dest))
}

/// The components `(taxi_row, taxi_col, pass_loc, dest)` of a state, as Gymnasium's `decode`.
///
/// ```
/// assert_eq!(env_taxi::decode(328).unwrap(), (3, 1, 2, 0));
/// assert!(env_taxi::decode(500).is_err());
/// ```
pub fn decode(state: usize) -> Result<(usize, usize, usize, usize)> {
    if state >= NUM_STATES {
        return Err(Error::InvalidState { state });
    }
    Ok(decode_unchecked(state))
}

/// Which actions change the state, as Gymnasium's `action_mask` (`info["action_mask"]`):
/// a move that is not blocked by the border or a wall, a pickup where the
/// passenger waits, a dropoff at any pad with the passenger aboard.
///
/// A state outside `0..500` has no legal action: the mask is all `false`.
pub fn action_mask(state: usize) -> [bool; NUM_ACTIONS] {
    let Ok((row, col, pass_loc, dest)) = decode(state) else {
        return [false; NUM_ACTIONS];
    };
    let at_pad = LOCS.contains(&(row, col));
    [
        row < NUM_ROWS - 1,
        row > 0,
        col < NUM_COLS - 1 && east_open(row, col),
        col > 0 && west_open(row, col),
        pass_loc < IN_TAXI && (row, col) == LOCS[pass_loc],
        pass_loc == IN_TAXI && ((row, col) == LOCS[dest] || at_pad),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn walls_are_where_the_map_draws_them() {
        // Row 0: a wall east of column 1; row 4: walls east of columns 0 and 2.
        assert!(!east_open(0, 1));
        assert!(!west_open(0, 2));
        assert!(east_open(0, 0));
        assert!(!east_open(4, 0));
        assert!(!east_open(4, 2));
        assert!(east_open(4, 3));
        // The border is a wall too.
        assert!(!east_open(2, 4));
        assert!(!west_open(2, 0));
    }

    #[test]
    fn encode_rejects_each_component_out_of_range() {
        assert_eq!(
            encode(0, 5, 0, 0),
            Err(Error::InvalidComponent {
                name: "taxi_col",
                value: 5,
                bound: 5
            })
        );
        assert!(encode(0, 0, 5, 0).is_err());
        assert!(encode(0, 0, 0, 4).is_err());
        assert_eq!(encode(4, 4, 4, 3), Ok(499));
    }

    #[test]
    fn mask_of_a_nonexistent_state_is_empty() {
        assert_eq!(action_mask(500), [false; 6]);
    }
}
