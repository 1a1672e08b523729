//! Errors the DQN agent reports.

use std::path::PathBuf;

/// What went wrong when configuring, running, saving or loading a DQN agent.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A configuration value is outside its allowed range.
    #[error("invalid config field `{field}` = {value}: allowed values are {allowed}")]
    Config {
        /// The field's name in [`crate::DqnConfig`].
        field: &'static str,
        /// The value given, formatted.
        value: String,
        /// The allowed values, in words.
        allowed: String,
    },
    /// `RL_DRIVING_KERNEL` names no kernel, or one this CPU cannot run.
    #[error("{0}")]
    Kernel(String),
    /// An observation of the wrong length.
    #[error("observation has length {got}, but the network expects {expected}")]
    ObsLength {
        /// The network's observation dimension.
        expected: usize,
        /// The length given.
        got: usize,
    },
    /// An action outside `0..n_actions`.
    #[error("action {action} is out of range: the agent has {n_actions} actions")]
    InvalidAction {
        /// The action given.
        action: usize,
        /// Number of actions.
        n_actions: usize,
    },
    /// A saved tensor has another shape than the network being loaded.
    #[error(
        "tensor `{name}` has shape {found:?} in the file, but the network expects {expected:?}"
    )]
    ShapeMismatch {
        /// Tensor name.
        name: String,
        /// Shape the network expects.
        expected: Vec<usize>,
        /// Shape found in the file.
        found: Vec<usize>,
    },
    /// A tensor the network needs is missing from the file.
    #[error("tensor `{name}` is missing from {path}")]
    MissingTensor {
        /// Tensor name.
        name: String,
        /// File read.
        path: PathBuf,
    },
    /// The saved network shape differs from the one asked for.
    #[error("saved network shape {found} differs from the expected {expected}")]
    NetworkShape {
        /// Shape asked for.
        expected: String,
        /// Shape in the saved files.
        found: String,
    },
    /// A file could not be read or parsed as what it should be.
    #[error("{path}: {message}")]
    Format {
        /// File read.
        path: PathBuf,
        /// What was wrong.
        message: String,
    },
    /// An IO operation failed.
    #[error("{path}: {source}")]
    Io {
        /// File or directory concerned.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// A file, or a tensor in it, does not match its recorded checksum.
    #[error(transparent)]
    Integrity(#[from] rl_io::IntegrityError),
    /// A loaded weight, moment or stored value is NaN or infinite.
    #[error(
        "{path}: tensor `{name}` holds {value} at index {index}, but its values are finite numbers"
    )]
    NonFinite {
        /// File read.
        path: PathBuf,
        /// Tensor name.
        name: String,
        /// Position of the value in the tensor, flat.
        index: usize,
        /// The value found.
        value: f64,
    },
    /// A configuration value would need more memory or time than an agent may take.
    #[error("{field}: {need}; the limit is {limit}")]
    Limit {
        /// The field's name in [`crate::DqnConfig`] (or `network shape`).
        field: &'static str,
        /// What the value asks for and would need, in words.
        need: String,
        /// The most allowed.
        limit: String,
    },
    /// Writing a file failed (nothing half-written is left).
    #[error(transparent)]
    File(#[from] rl_io::Error),
    /// The replay buffer refused an operation.
    #[error("replay buffer: {0}")]
    Replay(#[from] replay_buffer::Error),
}

/// Result type of this crate.
pub type Result<T> = std::result::Result<T, Error>;
