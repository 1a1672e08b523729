//! Taxi-v3 (and the v4 options) exactly as Gymnasium 1.4.0 has it.
//!
//! Gymnasium 1.3 renamed Taxi-v3 to `Taxi-v4`; with both options off the
//! dynamics are unchanged. This crate follows `gymnasium/envs/toy_text/taxi.py`
//! of Gymnasium 1.4.0, state for state.
//!
//! ## Description
//!
//! A taxi drives on a 5 x 5 grid with four pads, Red, Green, Yellow and Blue.
//! A passenger waits at one pad and wants to go to another. The taxi must
//! drive to the passenger, pick them up, drive to the destination and drop
//! them off; the episode ends with the delivery. From T. G. Dietterich,
//! "Hierarchical Reinforcement Learning with the MAXQ Value Function
//! Decomposition", JAIR 13, 2000.
//!
//! ```text
//! +---------+
//! |R: | : :G|
//! | : | : : |
//! | : : : : |
//! | | : | : |
//! |Y| : |B: |
//! +---------+
//! ```
//!
//! `|` is a wall: the taxi cannot pass it going east or west. North and
//! south moves meet only the border.
//!
//! ## Action Space
//!
//! `Discrete(6)`: 0 south, 1 north, 2 east, 3 west, 4 pickup, 5 dropoff
//! ([`SOUTH`] ... [`DROPOFF`]). Any other action is an
//! [`rl_core::Error::InvalidAction`].
//!
//! ## Observation Space
//!
//! `Discrete(500)`: 25 taxi squares x 5 passenger locations (the four pads,
//! or 4 for "in the taxi") x 4 destinations, encoded as
//! `((taxi_row * 5 + taxi_col) * 5 + pass_loc) * 4 + dest` ([`encode`],
//! [`decode`]). Of the 500, 400 occur during an episode and 4 more right
//! after a delivery. [`action_mask`] gives Gymnasium's `info["action_mask"]`
//! ([`Taxi::info`] for the current state).
//!
//! ## Rewards
//!
//! -1 per step, +20 for delivering the passenger, -10 for a pickup or
//! dropoff where it is not allowed. A move into a wall or the border costs
//! the step and changes nothing. Dropping the passenger at a pad that is not
//! their destination is allowed (-1): they wait there.
//!
//! ## Starting State
//!
//! Uniform over the 300 states in which the passenger waits at a pad that is
//! not their destination ([`Taxi::initial_states`]). Draws come from the
//! env's own seeded [`rl_core::Rng`]; Gymnasium's numpy stream cannot be
//! reproduced, the distribution is the same.
//!
//! ## Episode End
//!
//! Terminated when the passenger is delivered. [`Taxi`] itself has no time
//! limit (the study uses the unwrapped env); [`make`] adds Gymnasium's
//! 200-step truncation as `gym.make` does.
//!
//! ## Arguments
//!
//! [`TaxiConfig`]: `is_rainy` (moves go the intended way with probability
//! 0.8, and to the left or right of the heading with 0.1 each; a move blocked
//! by a wall or the border stays put; a sideways slip into a wall stays put;
//! pickup and dropoff stay certain) and `fickle_passenger` (decided at reset
//! with probability 0.3: on the first step with the passenger aboard that
//! changes the taxi's square, the destination changes to one of the other
//! three, uniformly). Both are off by default. The rainy table is the
//! [`rl_core::DiscreteModel`]; the fickle passenger is not part of it, as in
//! Gymnasium's `P`. Gymnasium's `rainy_probability` and `fickle_probability`
//! are fixed at their defaults here ([`RAINY_PROBABILITY`], [`FICKLE_PROBABILITY`]).
//!
//! ## Version History
//!
//! * v4 (Gymnasium 1.3): the rainy and fickle implementations fixed; the name Taxi-v4.
//! * v3: map correction, cleaner description; action masks in `info` (0.25.0);
//!   `is_rainy` and `fickle_passenger` added (1.2.0).
//! * v2: the taxi never starts at the destination.
//! * v1: (3, 2) removed from the pads.
//! * v0: initial version.
//!
//! ```
//! use env_taxi::{Taxi, TaxiConfig};
//! use rl_core::Env;
//!
//! let mut env = Taxi::new(TaxiConfig::default());
//! let state = env.reset(Some(42));
//! assert!(env.initial_states().contains(&state));
//! let step = env.step(env_taxi::NORTH).unwrap();
//! assert_eq!(step.reward, -1.0);
//! ```

mod env;
mod error;
pub mod golden;
mod map;
mod render;
mod table;

pub use env::{MAX_EPISODE_STEPS, Taxi, TaxiConfig, TaxiInfo, make};
pub use error::{Error, Result};
pub use map::{
    ACTION_NAMES, DROPOFF, EAST, IN_TAXI, LOCS, MAP, NORTH, NUM_ACTIONS, NUM_COLS,
    NUM_DESTINATIONS, NUM_PASSENGER_LOCS, NUM_ROWS, NUM_STATES, PICKUP, SOUTH, WEST, action_mask,
    decode, encode,
};
pub use render::render_ansi;
pub use table::{
    DELIVERY_REWARD, FICKLE_PROBABILITY, ILLEGAL_ACTION_REWARD, RAINY_PROBABILITY, STEP_REWARD,
};
