//! Errors the replay buffers report.

/// What went wrong when filling or sampling a replay buffer.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Error {
    /// An observation slice does not have the buffer's observation dimension.
    #[error("{field} has length {got}, but the buffer stores observations of dimension {expected}")]
    ObsLength {
        /// Which argument (`obs` or `next_obs`).
        field: &'static str,
        /// The buffer's observation dimension.
        expected: usize,
        /// The length given.
        got: usize,
    },
    /// A construction parameter is outside its allowed range.
    #[error("invalid {name} = {value}: allowed values are {allowed}")]
    InvalidParameter {
        /// The parameter's name.
        name: &'static str,
        /// The value given, formatted.
        value: String,
        /// The allowed values, in words.
        allowed: &'static str,
    },
    /// Sampling from a buffer that holds no transition yet.
    #[error("cannot sample from an empty replay buffer")]
    Empty,
    /// A priority update names an index that holds no transition.
    #[error("priority index {index} is out of range: the buffer holds {len} transitions")]
    IndexOutOfRange {
        /// The index given.
        index: usize,
        /// The number of stored transitions.
        len: usize,
    },
    /// A priority update with a non-finite TD error.
    #[error("TD error {value} at index {index} is not finite")]
    NonFiniteTdError {
        /// The index given.
        index: usize,
        /// The TD error given.
        value: f32,
    },
    /// `update_priorities` got slices of different lengths.
    #[error("update_priorities got {indices} indices but {td_errors} TD errors")]
    LengthMismatch {
        /// Number of indices.
        indices: usize,
        /// Number of TD errors.
        td_errors: usize,
    },
    /// A buffer that would need more memory than [`crate::MAX_BYTES`] once full.
    #[error(
        "capacity: {capacity} transitions of 2 x {obs_dim} f32{extra} would need {needed}; the limit is {limit}"
    )]
    TooLarge {
        /// Transitions asked for.
        capacity: usize,
        /// Length of one observation.
        obs_dim: usize,
        /// What else the buffer holds per transition, in words (priority trees), or empty.
        extra: &'static str,
        /// The memory it would need when full.
        needed: crate::Bytes,
        /// The most allowed.
        limit: crate::Bytes,
    },
    /// A transition with a NaN or infinite observation entry or reward.
    #[error("{field}[{index}] = {value} is not finite: a replay buffer stores finite numbers")]
    NonFinite {
        /// Which argument (`obs`, `next_obs` or `reward`).
        field: &'static str,
        /// Position in it.
        index: usize,
        /// The value given.
        value: f32,
    },
    /// Raw parts handed to `from_parts` do not describe a consistent buffer.
    #[error("inconsistent replay buffer parts: {0}")]
    Parts(String),
}

/// Result type of this crate.
pub type Result<T> = std::result::Result<T, Error>;
