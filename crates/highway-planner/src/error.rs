//! Errors of the planner: a bad configuration.

/// What went wrong when configuring the planner.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Error {
    /// A [`crate::PlannerConfig`] field has a bad value.
    #[error("planner config field `{field}`: {message}")]
    Config {
        /// The field name.
        field: &'static str,
        /// What was wrong and what is allowed.
        message: String,
    },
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
