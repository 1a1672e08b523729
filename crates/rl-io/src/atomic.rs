//! Atomic writes: a temporary file beside the target, `fsync`, rename, `fsync` of the folder.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use crate::error::{Error, Result};
use crate::fault::fault_point;

/// `path` with `suffix` appended to its file name (`a/b.json` -> `a/b.json.tmp`).
pub fn with_suffix(path: &Path, suffix: &str) -> PathBuf {
    let mut name = path.file_name().unwrap_or_default().to_os_string();
    name.push(suffix);
    path.with_file_name(name)
}

/// The folder `path` lives in (`.` for a bare file name).
fn parent(path: &Path) -> &Path {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    }
}

/// Flushes a folder's entries to disk, so that a rename inside it survives a power cut.
pub fn sync_dir(dir: &Path) -> Result<()> {
    // Opening a folder for reading and syncing it is how POSIX persists its entries;
    // other systems have no such handle, and their renames are as durable as they get.
    #[cfg(unix)]
    File::open(dir)
        .and_then(|d| d.sync_all())
        .map_err(|e| Error::new("syncing the folder", dir, e))?;
    #[cfg(not(unix))]
    let _ = dir;
    Ok(())
}

/// Writes `contents` to `path` atomically: readers see the old file or the new one, whole.
pub fn write_atomic(path: &Path, contents: &[u8]) -> Result<()> {
    let mut file = AtomicFile::create(path)?;
    file.write_all(contents)
        .map_err(|e| Error::new("writing", file.tmp.clone(), e))?;
    file.commit()
}

/// A file streamed under a temporary name and moved into place by [`AtomicFile::commit`].
///
/// Dropped without a commit (an error on the way), it removes its temporary file and
/// leaves the target as it was.
#[derive(Debug)]
pub struct AtomicFile {
    path: PathBuf,
    tmp: PathBuf,
    out: Option<BufWriter<File>>,
}

impl AtomicFile {
    /// Starts writing `path` (as `path.tmp` until the commit).
    pub fn create(path: &Path) -> Result<Self> {
        Self::create_via(path, &with_suffix(path, ".tmp"))
    }

    /// Starts writing `path` under the temporary name `tmp`, which must be in the same
    /// folder (for a file whose readers must not mistake the partial one for it).
    pub fn create_via(path: &Path, tmp: &Path) -> Result<Self> {
        let tmp = tmp.to_owned();
        let file = File::create(&tmp).map_err(|e| Error::new("creating", &tmp, e))?;
        Ok(AtomicFile {
            path: path.to_owned(),
            tmp,
            out: Some(BufWriter::new(file)),
        })
    }

    /// The final path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Flushes, syncs and renames the file into place, then syncs its folder.
    pub fn commit(mut self) -> Result<()> {
        let out = self.out.take().expect("present until commit");
        let file = out
            .into_inner()
            .map_err(|e| Error::new("writing", &self.tmp, e.into_error()))?;
        file.sync_all()
            .map_err(|e| Error::new("syncing", &self.tmp, e))?;
        drop(file);
        fault_point("file-rename", &self.path);
        std::fs::rename(&self.tmp, &self.path).map_err(|e| {
            Error::new(format!("renaming {} to", self.tmp.display()), &self.path, e)
        })?;
        sync_dir(parent(&self.path))
    }
}

impl Write for AtomicFile {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.out.as_mut().expect("present until commit").write(buf)
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.out.as_mut().expect("present until commit").flush()
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        if self.out.take().is_some() {
            // Not committed: the target keeps its old contents and the partial file goes.
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}

/// Swaps the finished folder `new` in for `dir`: `dir` is renamed to `dir.old`, `new` to
/// `dir`, then `dir.old` is removed. An interruption between the two renames leaves
/// `dir.old` whole, which a reader takes when `dir` is missing (see [`existing_dir`]).
///
/// The files inside `new` must already be on disk (written with [`write_atomic`] or
/// [`AtomicFile`]); `new` itself and the parent folder are synced here. When the swap
/// fails, `new` is removed (it is not needed: `dir` or `dir.old` is still the last whole
/// folder), so that a full disk does not stay fuller for the failed attempt.
pub fn replace_dir(new: &Path, dir: &Path) -> Result<()> {
    let swapped = swap_dir(new, dir);
    if swapped.is_err() && new.exists() {
        let _ = std::fs::remove_dir_all(new);
    }
    swapped
}

fn swap_dir(new: &Path, dir: &Path) -> Result<()> {
    let old = with_suffix(dir, ".old");
    sync_dir(new)?;
    if dir.exists() {
        if old.exists() {
            std::fs::remove_dir_all(&old).map_err(|e| Error::new("removing", &old, e))?;
        }
        std::fs::rename(dir, &old)
            .map_err(|e| Error::new(format!("renaming {} to", dir.display()), &old, e))?;
        fault_point("dir-swap", dir);
    }
    std::fs::rename(new, dir)
        .map_err(|e| Error::new(format!("renaming {} to", new.display()), dir, e))?;
    sync_dir(parent(dir))?;
    if old.exists() {
        fault_point("dir-cleanup", dir);
        std::fs::remove_dir_all(&old).map_err(|e| Error::new("removing", &old, e))?;
    }
    Ok(())
}

/// The folder [`replace_dir`] last completed: `dir`, or `dir.old` when an interruption fell
/// between its two renames; `None` when there is neither.
pub fn existing_dir(dir: &Path) -> Option<PathBuf> {
    if dir.exists() {
        Some(dir.to_path_buf())
    } else {
        let old = with_suffix(dir, ".old");
        old.exists().then_some(old)
    }
}

/// Finishes what an interrupted [`replace_dir`] left, so that the last completed folder is
/// `dir` and nothing else is beside it, and returns `dir` if there is one. When both `dir`
/// and `dir.old` exist, the new folder was renamed in and the old one not yet (or not
/// wholly) removed: `dir.old` is removed. When only `dir.old` exists, the interruption fell
/// between the two renames: it is renamed back to `dir`.
///
/// A run resuming from its last checkpoint calls this before reading it: a run whose
/// training was already done writes no further checkpoint, whose swap would have cleaned up.
pub fn recover_dir(dir: &Path) -> Result<Option<PathBuf>> {
    let old = with_suffix(dir, ".old");
    match (dir.exists(), old.exists()) {
        (true, true) => {
            std::fs::remove_dir_all(&old).map_err(|e| Error::new("removing", &old, e))?;
        }
        (false, true) => {
            std::fs::rename(&old, dir)
                .map_err(|e| Error::new(format!("renaming {} to", old.display()), dir, e))?;
            sync_dir(parent(dir))?;
        }
        _ => {}
    }
    Ok(dir.exists().then(|| dir.to_path_buf()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recovery_leaves_the_last_completed_folder_alone_under_its_name() {
        let scratch = Scratch::new("recover");
        let dir = scratch.0.join("ckpt");
        let old = with_suffix(&dir, ".old");
        let file = |d: &Path, text: &str| {
            std::fs::create_dir_all(d).unwrap();
            std::fs::write(d.join("state"), text).unwrap();
        };
        assert_eq!(recover_dir(&dir).unwrap(), None);
        // Killed while removing the old folder: the new one stays, the old one goes.
        file(&dir, "new");
        file(&old, "old");
        assert_eq!(recover_dir(&dir).unwrap(), Some(dir.clone()));
        assert!(!old.exists());
        assert_eq!(std::fs::read_to_string(dir.join("state")).unwrap(), "new");
        // Killed between the renames: the old folder is the last whole one.
        std::fs::rename(&dir, &old).unwrap();
        assert_eq!(recover_dir(&dir).unwrap(), Some(dir.clone()));
        assert!(!old.exists());
        assert_eq!(std::fs::read_to_string(dir.join("state")).unwrap(), "new");
        // Nothing to finish.
        assert_eq!(recover_dir(&dir).unwrap(), Some(dir.clone()));
    }

    /// A scratch folder removed on drop.
    struct Scratch(PathBuf);

    impl Scratch {
        fn new(name: &str) -> Self {
            let dir = std::env::temp_dir().join(format!("rl-io-{name}-{}", std::process::id()));
            let _ = std::fs::remove_dir_all(&dir);
            std::fs::create_dir_all(&dir).unwrap();
            Scratch(dir)
        }
    }

    impl Drop for Scratch {
        fn drop(&mut self) {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }

    #[test]
    fn a_write_replaces_the_file_and_leaves_no_temporary() {
        let dir = Scratch::new("write");
        let path = dir.0.join("a.json");
        write_atomic(&path, b"one").unwrap();
        write_atomic(&path, b"two").unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"two");
        assert!(!with_suffix(&path, ".tmp").exists());
    }

    #[test]
    fn an_uncommitted_file_leaves_the_old_one_untouched() {
        let dir = Scratch::new("uncommitted");
        let path = dir.0.join("m.jsonl");
        write_atomic(&path, b"old\n").unwrap();
        let mut file = AtomicFile::create(&path).unwrap();
        file.write_all(b"half a li").unwrap();
        drop(file);
        assert_eq!(std::fs::read(&path).unwrap(), b"old\n");
        assert!(!with_suffix(&path, ".tmp").exists());
        let mut file = AtomicFile::create(&path).unwrap();
        file.write_all(b"new\n").unwrap();
        assert_eq!(file.path(), path);
        file.commit().unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"new\n");
    }

    #[test]
    fn a_write_into_a_missing_folder_names_the_path() {
        let dir = Scratch::new("missing");
        let path = dir.0.join("no/such/folder/a.json");
        let err = write_atomic(&path, b"x").unwrap_err().to_string();
        assert!(
            err.contains("creating") && err.contains("a.json.tmp"),
            "{err}"
        );
    }

    #[test]
    fn a_folder_swap_replaces_the_old_folder_and_falls_back_to_it_when_interrupted() {
        let dir = Scratch::new("swap");
        let target = dir.0.join("seed0");
        assert_eq!(existing_dir(&target), None);
        for round in ["first", "second"] {
            let new = with_suffix(&target, ".tmp");
            std::fs::create_dir_all(&new).unwrap();
            write_atomic(&new.join("state"), round.as_bytes()).unwrap();
            replace_dir(&new, &target).unwrap();
            assert_eq!(
                std::fs::read(target.join("state")).unwrap(),
                round.as_bytes()
            );
            assert!(!new.exists() && !with_suffix(&target, ".old").exists());
        }
        // An interruption after the first rename: only `.old` is there, and it is found.
        let old = with_suffix(&target, ".old");
        std::fs::rename(&target, &old).unwrap();
        assert_eq!(existing_dir(&target), Some(old));
    }

    #[test]
    fn a_failed_folder_swap_removes_the_new_folder_and_keeps_the_old_one() {
        let dir = Scratch::new("failed-swap");
        let target = dir.0.join("seed0");
        std::fs::create_dir_all(&target).unwrap();
        write_atomic(&target.join("state"), b"old").unwrap();
        // A file where the swap wants to move the old folder: removing it as a folder fails.
        write_atomic(&with_suffix(&target, ".old"), b"in the way").unwrap();
        let new = with_suffix(&target, ".tmp");
        std::fs::create_dir_all(&new).unwrap();
        write_atomic(&new.join("state"), b"new").unwrap();
        let err = replace_dir(&new, &target).unwrap_err().to_string();
        assert!(err.contains("seed0.old"), "{err}");
        assert!(!new.exists());
        assert_eq!(std::fs::read(target.join("state")).unwrap(), b"old");
    }
}
