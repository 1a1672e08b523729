//! Errors of a vector env: sizes over budget, input of the wrong length or out of range, calls out of order.

/// What went wrong building, resetting or stepping a vector env.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// An autoreset mode name other than Gymnasium's three.
    #[error("unknown autoreset_mode `{0}`; allowed: next_step, same_step, disabled")]
    UnknownMode(String),
    /// A vector env of no envs.
    #[error("num_envs must be at least 1, got 0")]
    NoEnvs,
    /// A time limit of zero steps.
    #[error("max_episode_steps must be at least 1 (or None), got 0")]
    ZeroTimeLimit,
    /// A thread pool of no threads.
    #[error("num_threads must be at least 1, got 0")]
    NoThreads,
    /// A thread pool of more threads than [`crate::MAX_THREADS`].
    #[error("num_threads {got} is more than the limit of {limit} threads")]
    TooManyThreads {
        /// The threads asked for.
        got: usize,
        /// [`crate::MAX_THREADS`].
        limit: usize,
    },
    /// The pool's threads could not be started.
    #[error("thread pool: {0}")]
    ThreadPool(String),
    /// Envs whose memory together would pass the budget.
    #[error(
        "{what} {num_envs} would need {needed} ({per_env} bytes per env); the limit is {limit} in all"
    )]
    TooLarge {
        /// What is counted (`num_envs`).
        what: &'static str,
        /// The number of envs asked for.
        num_envs: usize,
        /// Bytes one env takes, its buffers included.
        per_env: u64,
        /// Their total, formatted.
        needed: String,
        /// The budget, formatted.
        limit: String,
    },
    /// An observation of no values (a layout whose fields are all empty).
    #[error("the env's observation has no values: a vector env needs at least one per env")]
    EmptyObservation,
    /// Seeds, one per env, of another count.
    #[error("expected one seed per env ({expected}), got {got}")]
    SeedCount {
        /// The number of envs.
        expected: usize,
        /// The seeds given.
        got: usize,
    },
    /// A reset mask of another length than the number of envs.
    #[error("reset_mask must have one entry per env ({expected}), got {got}")]
    MaskLength {
        /// The number of envs.
        expected: usize,
        /// The entries given.
        got: usize,
    },
    /// A reset mask that resets no env (Gymnasium refuses it too).
    #[error("reset_mask must reset at least one env, got none")]
    EmptyMask,
    /// A first reset that leaves some envs out.
    #[error("the first reset must reset every env (no reset_mask)")]
    FirstResetMasked,
    /// A step before the first reset (or before the reset that follows a new config).
    #[error("step called before reset: call reset() first")]
    NotReset,
    /// Actions, one per env, of another count.
    #[error("expected one action per env ({expected}), got {got} actions")]
    ActionCount {
        /// The number of envs.
        expected: usize,
        /// The actions given.
        got: usize,
    },
    /// An action outside one env's action space.
    #[error("invalid action {action} for env {index}: the action space is {space}")]
    InvalidAction {
        /// The env (the action's position).
        index: usize,
        /// The action, formatted.
        action: String,
        /// One env's action space, formatted (`Discrete(5)`).
        space: String,
    },
    /// With autoreset disabled, a step of an env whose episode ended and that was not reset
    /// since (Gymnasium's `SyncVectorEnv` asserts the same).
    #[error(
        "env {index}'s episode has ended: with autoreset_mode disabled, reset it (reset_mask) before stepping it"
    )]
    EpisodeEnded {
        /// The env.
        index: usize,
    },
    /// An env refused a step.
    #[error(transparent)]
    Core(#[from] rl_core::Error),
    /// An env refused a new configuration (the env's own error, as it says it).
    #[error(transparent)]
    Configure(Box<dyn std::error::Error + Send + Sync>),
}

/// Result type of this crate.
pub type Result<T> = std::result::Result<T, Error>;
