//! Errors an environment can report through the shared contract.

/// What went wrong when driving an environment.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Error {
    /// The action is not in the environment's action space.
    #[error("invalid action {action}: the action space is {space}")]
    InvalidAction {
        /// The action as given, formatted.
        action: String,
        /// The action space, formatted (for example `Discrete(6)`).
        space: String,
    },
    /// `step` was called before the first `reset`.
    #[error("step called before reset")]
    NotReset,
    /// The env checker found a violation of the contract.
    #[error("env check failed: {0}")]
    Check(String),
}

/// Result type of this crate.
pub type Result<T> = std::result::Result<T, Error>;
