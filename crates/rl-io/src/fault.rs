//! Test-only fault points: a process that aborts itself at a chosen step of a write, so that
//! tests can check what an interruption at exactly that moment leaves behind.
//!
//! Set [`FAULT_ENV`] to `<point>:<n>` (`RL_FAULT_ABORT_AT=dir-swap:3`) and the process calls
//! [`std::process::abort`] the `n`-th time (counting from 1, over all threads) it reaches
//! `point`, after printing which point and path to standard error. The points are
//! [`FAULT_POINTS`]. Nothing a user runs should set the variable; unset, each point costs one
//! read of an already initialised [`OnceLock`].

use std::path::Path;
use std::sync::OnceLock;
use std::sync::atomic::{AtomicU64, Ordering};

/// The environment variable naming the fault point, read once per process.
pub const FAULT_ENV: &str = "RL_FAULT_ABORT_AT";

/// The fault points, in the order a write reaches them:
/// - `file-rename`: a file's temporary is written and synced, not yet renamed into place
///   ([`crate::write_atomic`], [`crate::AtomicFile::commit`]);
/// - `dir-swap`: between the two renames of [`crate::replace_dir`] (the old folder is
///   `<dir>.old`, the new one still `<new>`);
/// - `dir-cleanup`: the new folder is in place, `<dir>.old` not yet removed.
pub const FAULT_POINTS: &[&str] = &["file-rename", "dir-swap", "dir-cleanup"];

/// The armed point and the count at which it fires.
#[derive(Debug)]
struct Armed {
    point: String,
    at: u64,
    reached: AtomicU64,
}

fn armed() -> Option<&'static Armed> {
    static ARMED: OnceLock<Option<Armed>> = OnceLock::new();
    ARMED
        .get_or_init(|| {
            let value = std::env::var(FAULT_ENV).ok()?;
            let parsed = value.split_once(':').and_then(|(point, n)| {
                let at = n.parse::<u64>().ok().filter(|&n| n > 0)?;
                FAULT_POINTS.contains(&point).then(|| Armed {
                    point: point.to_string(),
                    at,
                    reached: AtomicU64::new(0),
                })
            });
            if parsed.is_none() {
                eprintln!(
                    "warning: ignoring {FAULT_ENV}={value}: expected <point>:<n> with n >= 1 and \
                     point one of {}",
                    FAULT_POINTS.join(", ")
                );
            }
            parsed
        })
        .as_ref()
}

/// Aborts the process if `point` is the armed one and this is its `n`-th arrival.
pub(crate) fn fault_point(point: &'static str, path: &Path) {
    let Some(armed) = armed() else { return };
    if armed.point == point && armed.reached.fetch_add(1, Ordering::SeqCst) + 1 == armed.at {
        eprintln!(
            "{FAULT_ENV}: aborting at {point} #{} ({})",
            armed.at,
            path.display()
        );
        std::process::abort();
    }
}
