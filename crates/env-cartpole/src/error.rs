//! Errors of the CartPole crate: bad configuration, reset bounds or vector-step input, malformed golden files.

/// What went wrong in the CartPole environment or its golden replay.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Error {
    /// A `kinematics_integrator` name that is neither `euler` nor `semi-implicit euler`.
    #[error("unknown kinematics_integrator {0:?}: expected \"euler\" or \"semi-implicit euler\"")]
    UnknownIntegrator(String),
    /// Reset bounds that are not finite or not ordered.
    #[error("invalid reset bounds: low {low} must be finite and not above high {high}")]
    InvalidBounds {
        /// The lower bound as given.
        low: f64,
        /// The upper bound as given.
        high: f64,
    },
    /// A vector env of no envs.
    #[error("a vector env needs at least one env, got 0")]
    NoEnvs,
    /// A vector env whose envs would pass the memory budget of `vec_env` (the message
    /// names the count and the limit).
    #[error("{0}")]
    TooLarge(String),
    /// A vector step given a number of actions other than its number of envs.
    #[error("expected one action per env ({expected}), got {got} actions")]
    ActionCount {
        /// The number of envs.
        expected: usize,
        /// The number of actions given.
        got: usize,
    },
    /// Step buffers sized for another number of envs than the vector env's.
    #[error("the step buffers hold {got} envs, the vector env has {expected}")]
    BufferSize {
        /// The number of envs.
        expected: usize,
        /// The number of envs the buffers hold.
        got: usize,
    },
    /// A vector step given an action outside one env's action space.
    #[error("invalid action {action} for env {index}: the action space is {space}")]
    InvalidVecAction {
        /// The env (the action's position in the slice).
        index: usize,
        /// The action as given.
        action: usize,
        /// One env's action space, formatted (`Discrete(2)`).
        space: String,
    },
    /// A golden file does not have the expected shape.
    #[error("malformed CartPole golden file: {0}")]
    Golden(String),
    /// The environment contract reported an error.
    #[error(transparent)]
    Env(#[from] rl_core::Error),
}

/// Result type of this crate.
pub type Result<T> = std::result::Result<T, Error>;
