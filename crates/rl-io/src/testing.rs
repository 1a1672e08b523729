//! For the tests of crates that load files (feature `testing`): the warnings a test
//! binary logs through the `log` facade, captured so that a test can look for them.

use std::path::Path;
use std::sync::{Mutex, Once};

/// Every warning logged in this test binary.
static WARNINGS: Mutex<Vec<String>> = Mutex::new(Vec::new());

struct Capture;

impl log::Log for Capture {
    fn enabled(&self, metadata: &log::Metadata<'_>) -> bool {
        metadata.level() <= log::Level::Warn
    }
    fn log(&self, record: &log::Record<'_>) {
        if self.enabled(record.metadata()) {
            WARNINGS
                .lock()
                .unwrap_or_else(|e| e.into_inner())
                .push(record.args().to_string());
        }
    }
    fn flush(&self) {}
}

/// Routes this test binary's warnings to the capture (once; later calls do nothing).
///
/// # Panics
/// If another logger was installed first.
pub fn capture_warnings() {
    static INSTALL: Once = Once::new();
    INSTALL.call_once(|| {
        log::set_logger(&Capture).expect("no logger installed before the capture");
        log::set_max_level(log::LevelFilter::Warn);
    });
}

/// The warnings captured so far that name `path`.
pub fn warnings_about(path: &Path) -> Vec<String> {
    let name = path.display().to_string();
    WARNINGS
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .iter()
        .filter(|w| w.contains(&name))
        .cloned()
        .collect()
}
