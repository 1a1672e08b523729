//! One writer per folder: an exclusive lock on a file inside it, which the kernel releases
//! when the holder exits, however it exits.

use std::fs::{File, OpenOptions, TryLockError};
use std::io::{Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

use crate::error::{Error, LockError};

/// The lock file's name inside a locked folder. It holds the holder's process id and stays
/// after the holder is gone (removing it would let two processes lock two different files).
pub const LOCK_FILE: &str = ".lock";

/// An exclusive, advisory lock on a folder, held until dropped (or until the process ends).
#[derive(Debug)]
pub struct DirLock {
    dir: PathBuf,
    // Holding the open file holds the lock.
    _file: File,
}

impl DirLock {
    /// The locked folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }
}

/// Locks the existing folder `dir` for this process, without waiting: another holder
/// (another process, or another [`DirLock`] of this one) makes it [`LockError::Busy`], with
/// the holder's process id when it has written it.
pub fn lock_dir(dir: &Path) -> Result<DirLock, LockError> {
    let path = dir.join(LOCK_FILE);
    let mut file = OpenOptions::new()
        .read(true)
        .write(true)
        .create(true)
        .truncate(false)
        .open(&path)
        .map_err(|e| Error::new("opening the lock file", &path, e))?;
    match file.try_lock() {
        Ok(()) => {}
        Err(TryLockError::WouldBlock) => {
            let mut text = String::new();
            let pid = file
                .read_to_string(&mut text)
                .ok()
                .and_then(|_| text.trim().parse().ok());
            return Err(LockError::Busy {
                dir: dir.to_owned(),
                pid,
            });
        }
        Err(TryLockError::Error(e)) => return Err(Error::new("locking", &path, e).into()),
    }
    // The pid is only for the message another process shows; the lock is the flock.
    file.set_len(0)
        .and_then(|()| file.seek(SeekFrom::Start(0)))
        .and_then(|_| writeln!(file, "{}", std::process::id()))
        .map_err(|e| Error::new("writing", &path, e))?;
    Ok(DirLock {
        dir: dir.to_owned(),
        _file: file,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_second_lock_is_refused_with_the_holder_and_granted_once_the_first_is_dropped() {
        let dir = std::env::temp_dir().join(format!("rl-io-lock-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let first = lock_dir(&dir).unwrap();
        assert_eq!(first.dir(), dir);
        match lock_dir(&dir) {
            Err(LockError::Busy { dir: busy, pid }) => {
                assert_eq!(busy, dir);
                assert_eq!(pid, Some(std::process::id()));
            }
            other => panic!("expected the folder to be busy, got {other:?}"),
        }
        let message = lock_dir(&dir).unwrap_err().to_string();
        assert!(
            message.contains(&format!("pid {}", std::process::id()))
                && message.contains(&dir.display().to_string()),
            "{message}"
        );
        drop(first);
        let again = lock_dir(&dir).unwrap();
        drop(again);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn locking_a_missing_folder_names_the_lock_file() {
        let dir = std::env::temp_dir().join(format!("rl-io-nolock-{}/a/b", std::process::id()));
        let message = lock_dir(&dir).unwrap_err().to_string();
        assert!(message.contains(LOCK_FILE), "{message}");
    }
}
