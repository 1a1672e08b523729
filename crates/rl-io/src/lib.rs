//! Files written whole or not at all, shared by every crate that writes files.
//!
//! A file is written under a temporary name beside its final one, flushed to disk
//! (`fsync`), renamed over the final name, and the folder is flushed too, so that
//! an interruption at any moment (a kill, a full disk, a power cut) leaves either
//! the old file or the new one, never a part of one. [`AtomicFile`] streams a file
//! the same way; [`replace_dir`] swaps in a whole folder (a checkpoint) written
//! beside the old one. [`crc32c`] is the checksum of TensorBoard's records and of
//! the files written for reloading: [`seal_json`] and [`open_json`] seal a JSON
//! document with it and verify it, [`IntegrityError`] is the refusal of a file that
//! fails its check, and [`warn_no_checksum`] the warning for one written before
//! checksums were recorded (through the `log` facade: this crate prints nothing).
//! [`lock_dir`] keeps a second process from writing into a folder another one is
//! writing in.
//!
//! For tests only, the environment variable [`FAULT_ENV`] makes the process abort itself at
//! a chosen step of a write (see [`FAULT_POINTS`]), to check what such an interruption leaves.
//!
//! ```
//! let dir = std::env::temp_dir().join(format!("rl-io-doc-{}", std::process::id()));
//! std::fs::create_dir_all(&dir).unwrap();
//! let path = dir.join("summary.json");
//! rl_io::write_atomic(&path, b"{}\n").unwrap();
//! assert_eq!(std::fs::read(&path).unwrap(), b"{}\n");
//! # std::fs::remove_dir_all(&dir).unwrap();
//! ```

mod atomic;
mod crc;
mod error;
mod fault;
mod integrity;
mod lock;
#[cfg(any(test, feature = "testing"))]
pub mod testing;

pub use atomic::{
    AtomicFile, existing_dir, recover_dir, replace_dir, sync_dir, with_suffix, write_atomic,
};
pub use crc::crc32c;
pub use error::{Error, LockError, Result};
pub use fault::{FAULT_ENV, FAULT_POINTS};
pub use integrity::{
    CHECKSUM_KEY, Crc32c, IntegrityError, OpenedJson, open_json, seal_json, verify,
    warn_no_checksum,
};
pub use lock::{DirLock, LOCK_FILE, lock_dir};
