//! Errors of the Taxi crate: bad states, bad state components, malformed golden files.

/// What went wrong in the Taxi environment or its golden replay.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Error {
    /// A state index outside `0..500`.
    #[error("invalid state {state}: Taxi states are 0..500")]
    InvalidState {
        /// The state as given.
        state: usize,
    },
    /// One component of `encode` outside its range.
    #[error("invalid {name} {value}: it must be in 0..{bound}")]
    InvalidComponent {
        /// Which component (`taxi_row`, `taxi_col`, `pass_loc`, `dest`).
        name: &'static str,
        /// The value as given.
        value: usize,
        /// The exclusive upper bound.
        bound: usize,
    },
    /// An action outside `0..6` where a last action was given (rendering).
    #[error("invalid action {action}: the action space is Discrete(6)")]
    InvalidAction {
        /// The action as given.
        action: usize,
    },
    /// A golden file does not have the expected shape.
    #[error("malformed Taxi golden file: {0}")]
    Golden(String),
    /// The environment contract reported an error.
    #[error(transparent)]
    Env(#[from] rl_core::Error),
}

/// Result type of this crate.
pub type Result<T> = std::result::Result<T, Error>;
