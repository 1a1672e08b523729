//! Errors of the highway environment: bad configuration, malformed scenes and golden files.

/// What went wrong when configuring, loading or replaying the highway environment.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Error {
    /// A configuration key has a bad value or is unknown.
    #[error("config key `{key}`: {message}")]
    Config {
        /// The key, with its path for nested keys (for example `observation.vehicles_count`).
        key: String,
        /// What was wrong and what is allowed.
        message: String,
    },
    /// A scene description (a list of vehicles) is malformed.
    #[error("scene: {0}")]
    Scene(String),
    /// A golden file is malformed.
    #[error("golden file: {0}")]
    Golden(String),
    /// A road network or a lane is malformed, or a lane asked of it is not there.
    #[error("road network: {0}")]
    Network(String),
    /// Writing a picture or a file failed.
    #[error("io: {0}")]
    Io(String),
    /// An error from the shared environment contract.
    #[error(transparent)]
    Core(#[from] rl_core::Error),
}

/// Result type of this crate.
pub type Result<T> = std::result::Result<T, Error>;

impl Error {
    pub(crate) fn config(key: impl Into<String>, message: impl Into<String>) -> Self {
        Error::Config {
            key: key.into(),
            message: message.into(),
        }
    }
}
