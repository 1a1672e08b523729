//! Errors of the safety shield: a bad configuration, or a step the env refused.

/// What went wrong when configuring the shield.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Error {
    /// A [`crate::ShieldConfig`] field has a bad value.
    #[error("shield config field `{field}`: {message}")]
    Config {
        /// The field name.
        field: &'static str,
        /// What was wrong and what is allowed.
        message: String,
    },
    /// The environment refused a step (for example an action outside its space).
    #[error(transparent)]
    Env(#[from] rl_core::Error),
}

/// Result type of this crate.
pub type Result<T> = std::result::Result<T, Error>;

impl Error {
    pub(crate) fn config(field: &'static str, message: impl Into<String>) -> Self {
        Error::Config {
            field,
            message: message.into(),
        }
    }
}
