//! The transition table (Gymnasium's `P`), built once per weather and shared by every env.

use std::sync::OnceLock;

use rl_core::Outcome;

use crate::map::{
    DROPOFF, EAST, IN_TAXI, LOCS, NORTH, NUM_ACTIONS, NUM_COLS, NUM_DESTINATIONS,
    NUM_PASSENGER_LOCS, NUM_ROWS, NUM_STATES, PICKUP, SOUTH, WEST, east_open, encode_unchecked,
    map_char, west_open,
};

/// Reward of every step that earns nothing else.
pub const STEP_REWARD: f64 = -1.0;
/// Reward of a dropoff at the destination with the passenger aboard.
pub const DELIVERY_REWARD: f64 = 20.0;
/// Reward of a pickup or dropoff where it is not allowed.
pub const ILLEGAL_ACTION_REWARD: f64 = -10.0;
/// Probability of moving the intended way when it rains (Gymnasium's `rainy_probability` default).
pub const RAINY_PROBABILITY: f64 = 0.8;
/// Probability that a fickle passenger changes destination (Gymnasium's `fickle_probability` default).
pub const FICKLE_PROBABILITY: f64 = 0.3;

/// All outcomes, flat, and where each `(state, action)` finds its own.
#[derive(Debug)]
pub(crate) struct Table {
    outcomes: Vec<Outcome>,
    /// `spans[state * 6 + action] = (start, len)` into `outcomes`.
    spans: Vec<(u32, u32)>,
    /// The states `reset` draws from, ascending.
    pub(crate) initial_states: Vec<usize>,
}

impl Table {
    /// The shared table for the given weather, built on first use.
    pub(crate) fn get(is_rainy: bool) -> &'static Table {
        static DRY: OnceLock<Table> = OnceLock::new();
        static RAINY: OnceLock<Table> = OnceLock::new();
        if is_rainy {
            RAINY.get_or_init(|| Table::build(true))
        } else {
            DRY.get_or_init(|| Table::build(false))
        }
    }

    fn build(is_rainy: bool) -> Table {
        let mut outcomes = Vec::with_capacity(NUM_STATES * NUM_ACTIONS * 3);
        let mut spans = Vec::with_capacity(NUM_STATES * NUM_ACTIONS);
        let mut initial_states = Vec::new();
        // Ascending state order: the loops run over the components in encoding order.
        for row in 0..NUM_ROWS {
            for col in 0..NUM_COLS {
                for pass_loc in 0..NUM_PASSENGER_LOCS {
                    for dest in 0..NUM_DESTINATIONS {
                        if pass_loc < IN_TAXI && pass_loc != dest {
                            initial_states.push(encode_unchecked(row, col, pass_loc, dest));
                        }
                        for action in 0..NUM_ACTIONS {
                            let start = outcomes.len();
                            if is_rainy {
                                rainy_outcomes(row, col, pass_loc, dest, action, &mut outcomes);
                            } else {
                                outcomes.push(dry_outcome(row, col, pass_loc, dest, action));
                            }
                            spans.push((start as u32, (outcomes.len() - start) as u32));
                        }
                    }
                }
            }
        }
        Table {
            outcomes,
            spans,
            initial_states,
        }
    }

    /// The outcomes of `action` in `state`; both must be in range.
    #[inline]
    pub(crate) fn outcomes(&self, state: usize, action: usize) -> &[Outcome] {
        let (start, len) = self.spans[state * NUM_ACTIONS + action];
        &self.outcomes[start as usize..(start + len) as usize]
    }
}

/// Pickup: the passenger boards if the taxi stands on their pad, otherwise -10.
fn pickup(row: usize, col: usize, pass_loc: usize) -> (usize, f64) {
    if pass_loc < IN_TAXI && (row, col) == LOCS[pass_loc] {
        (IN_TAXI, STEP_REWARD)
    } else {
        (pass_loc, ILLEGAL_ACTION_REWARD)
    }
}

/// Dropoff: +20 and the end at the destination; at another pad the passenger
/// just gets out (-1); anywhere else, or with nobody aboard, -10.
fn dropoff(row: usize, col: usize, pass_loc: usize, dest: usize) -> (usize, f64, bool) {
    let pad = LOCS.iter().position(|&loc| loc == (row, col));
    match pad {
        _ if pass_loc == IN_TAXI && (row, col) == LOCS[dest] => (dest, DELIVERY_REWARD, true),
        Some(pad) if pass_loc == IN_TAXI => (pad, STEP_REWARD, false),
        _ => (pass_loc, ILLEGAL_ACTION_REWARD, false),
    }
}

fn dry_outcome(row: usize, col: usize, pass_loc: usize, dest: usize, action: usize) -> Outcome {
    let (mut new_row, mut new_col, mut new_pass) = (row, col, pass_loc);
    let mut reward = STEP_REWARD;
    let mut terminated = false;
    match action {
        SOUTH => new_row = (row + 1).min(NUM_ROWS - 1),
        NORTH => new_row = row.saturating_sub(1),
        EAST if east_open(row, col) => new_col = (col + 1).min(NUM_COLS - 1),
        WEST if west_open(row, col) => new_col = col.saturating_sub(1),
        PICKUP => (new_pass, reward) = pickup(row, col, pass_loc),
        DROPOFF => (new_pass, reward, terminated) = dropoff(row, col, pass_loc, dest),
        _ => {}
    }
    Outcome {
        probability: 1.0,
        next_state: encode_unchecked(new_row, new_col, new_pass, dest),
        reward,
        terminated,
    }
}

/// Clamp `value + delta` to `0..=max`.
fn clamp_step(value: usize, delta: isize, max: usize) -> usize {
    value.saturating_add_signed(delta).min(max)
}

/// Where a sideways slip from `(row, col)` by `(dr, dc)` ends: clamped to the
/// grid, and back where it started if an east or west slip meets a wall.
/// The wall is looked up from the square reached, as Gymnasium's `_calc_new_position` does.
fn slip(row: usize, col: usize, (dr, dc): (isize, isize)) -> (usize, usize) {
    let new_row = clamp_step(row, dr, NUM_ROWS - 1);
    let new_col = clamp_step(col, dc, NUM_COLS - 1);
    if dc == 1 && map_char(1 + new_row, 2 * new_col) != b':' {
        return (row, col);
    }
    if dc == -1 && map_char(1 + new_row, 2 * new_col + 2) != b':' {
        return (row, col);
    }
    (new_row, new_col)
}

/// Rainy moves: the intended square with 0.8, the square to the heading's
/// left and to its right with 0.1 each (three entries, as Gymnasium lists
/// them, even where they coincide). A move blocked by the border or a wall
/// stays put in all three. Pickup and dropoff stay deterministic.
fn rainy_outcomes(
    row: usize,
    col: usize,
    pass_loc: usize,
    dest: usize,
    action: usize,
    out: &mut Vec<Outcome>,
) {
    if action == PICKUP || action == DROPOFF {
        out.push(dry_outcome(row, col, pass_loc, dest, action));
        return;
    }
    // (forward, left, right) for each heading, left and right as seen by the driver.
    let (forward, left, right) = match action {
        SOUTH => ((1, 0), (0, 1), (0, -1)),
        NORTH => ((-1, 0), (0, -1), (0, 1)),
        EAST => ((0, 1), (-1, 0), (1, 0)),
        _ => ((0, -1), (1, 0), (-1, 0)),
    };
    let possible = match action {
        SOUTH => row < NUM_ROWS - 1,
        NORTH => row > 0,
        EAST => east_open(row, col),
        _ => west_open(row, col),
    };
    let (intended, left_pos, right_pos) = if possible {
        let intended = (
            clamp_step(row, forward.0, NUM_ROWS - 1),
            clamp_step(col, forward.1, NUM_COLS - 1),
        );
        (intended, slip(row, col, left), slip(row, col, right))
    } else {
        ((row, col), (row, col), (row, col))
    };
    let lateral = (1.0 - RAINY_PROBABILITY) / 2.0;
    for (probability, (r, c)) in [
        (RAINY_PROBABILITY, intended),
        (lateral, left_pos),
        (lateral, right_pos),
    ] {
        out.push(Outcome {
            probability,
            next_state: encode_unchecked(r, c, pass_loc, dest),
            reward: STEP_REWARD,
            terminated: false,
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dry_table_has_one_certain_outcome_everywhere() {
        let table = Table::get(false);
        for s in 0..NUM_STATES {
            for a in 0..NUM_ACTIONS {
                let o = table.outcomes(s, a);
                assert_eq!(o.len(), 1);
                assert_eq!(o[0].probability, 1.0);
            }
        }
        assert_eq!(table.initial_states.len(), 300);
    }

    #[test]
    fn rainy_lateral_probability_is_computed_as_the_reference_does() {
        let table = Table::get(true);
        let o = table.outcomes(328, SOUTH);
        // Values printed from Gymnasium 1.4.0: P[328][0] with is_rainy=True.
        assert_eq!(o[0].next_state, 428);
        assert_eq!(o[1].next_state, 348);
        assert_eq!(o[2].next_state, 328);
        assert_eq!(o[1].probability, 0.09999999999999998);
    }
}
