//! The error of a file operation: what was being done, to which path, and why it failed.

use std::path::PathBuf;

/// A failed file operation.
#[derive(Debug, thiserror::Error)]
#[error("{action} {}: {source}", path.display())]
pub struct Error {
    /// What was being done (`writing`, `renaming ... to`, ...).
    pub action: String,
    /// The path it was done to.
    pub path: PathBuf,
    /// The operating system's reason.
    #[source]
    pub source: std::io::Error,
}

impl Error {
    /// An error of `action` on `path`.
    pub fn new(
        action: impl Into<String>,
        path: impl Into<PathBuf>,
        source: std::io::Error,
    ) -> Self {
        Error {
            action: action.into(),
            path: path.into(),
            source,
        }
    }
}

/// The result of a file operation.
pub type Result<T> = std::result::Result<T, Error>;

/// Why [`crate::lock_dir`] did not lock a folder.
#[derive(Debug, thiserror::Error)]
pub enum LockError {
    /// Another holder has the folder locked.
    #[error("another process{} holds the lock on {}", pid.map(|p| format!(" (pid {p})")).unwrap_or_default(), dir.display())]
    Busy {
        /// The folder.
        dir: PathBuf,
        /// The holder's process id, as it wrote it into the lock file (if it had yet).
        pid: Option<u32>,
    },
    /// The lock file could not be opened, locked or written.
    #[error(transparent)]
    File(#[from] Error),
}
