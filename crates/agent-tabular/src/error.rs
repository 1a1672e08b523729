//! Errors of the tabular agents: bad configurations, bad tables, failed IO.

use std::path::PathBuf;

/// What can go wrong in this crate.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A configuration value is outside what is allowed.
    #[error("invalid config: `{key}` = {value}: {allowed}")]
    Config {
        /// The field name.
        key: &'static str,
        /// The value given.
        value: String,
        /// What is allowed.
        allowed: &'static str,
    },
    /// A saved table cannot be used here.
    #[error("cannot load Q-table from {path}: {reason}")]
    Load {
        /// The file.
        path: PathBuf,
        /// Why it was refused.
        reason: String,
    },
    /// A saved table fails its checksum.
    #[error(transparent)]
    Integrity(#[from] rl_io::IntegrityError),
    /// A table to save or loaded holds an entry that is NaN or infinite.
    #[error("{}: {entry} is not finite, but Q-values are finite numbers", path.display())]
    NonFinite {
        /// The file.
        path: PathBuf,
        /// The entry, as `Q[state, action] = value`.
        entry: String,
    },
    /// An env cannot be stepped on its transition table.
    #[error("cannot step the env on its table: {reason}")]
    NotTabular {
        /// Why not.
        reason: String,
    },
    /// Reading or writing a file failed.
    #[error("{action} {path}: {source}")]
    Io {
        /// What was being done (`reading`, `writing`).
        action: &'static str,
        /// The file.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// Writing a file failed (nothing half-written is left).
    #[error(transparent)]
    File(#[from] rl_io::Error),
    /// The environment refused a step.
    #[error(transparent)]
    Env(#[from] rl_core::Error),
}

/// Result type of this crate.
pub type Result<T> = std::result::Result<T, Error>;
