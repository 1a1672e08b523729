//! The fault points abort where they say, and what each leaves behind is what readers expect:
//! the old file or folder whole, found again, and replaced by the next write.
//!
//! Each test runs itself again as a child process with `RL_FAULT_ABORT_AT` set; the child
//! does the write and dies at the fault point, the parent looks at what is on disk.

use std::path::{Path, PathBuf};
use std::process::Command;

use rl_io::{FAULT_ENV, existing_dir, replace_dir, with_suffix, write_atomic};

/// Set in the child: the folder to write in.
const CHILD_ENV: &str = "RL_IO_FAULT_TEST_DIR";

/// A fresh scratch folder for one test.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("rl-io-fault-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Runs the test `name` again in a child armed at `fault`, and checks it aborted there.
fn abort_child(name: &str, dir: &Path, fault: &str) {
    let out = Command::new(std::env::current_exe().unwrap())
        .args(["--exact", name, "--test-threads=1", "--nocapture"])
        .env(CHILD_ENV, dir)
        .env(FAULT_ENV, fault)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    #[cfg(unix)]
    {
        use std::os::unix::process::ExitStatusExt;
        assert_eq!(out.status.signal(), Some(6), "not aborted: {out:?}");
    }
    assert!(!out.status.success(), "{out:?}");
    let point = fault.split(':').next().unwrap();
    assert!(stderr.contains(&format!("aborting at {point}")), "{stderr}");
}

/// The child's folder, when this process is the child.
fn child_dir() -> Option<PathBuf> {
    std::env::var_os(CHILD_ENV).map(PathBuf::from)
}

/// Writes `round` into a fresh `<target>.tmp` folder and swaps it in.
fn swap_in(target: &Path, round: &str) {
    let new = with_suffix(target, ".tmp");
    std::fs::create_dir_all(&new).unwrap();
    write_atomic(&new.join("state"), round.as_bytes()).unwrap();
    replace_dir(&new, target).unwrap();
}

#[test]
fn an_abort_before_the_rename_leaves_the_old_file() {
    if let Some(dir) = child_dir() {
        write_atomic(&dir.join("a.json"), b"new").unwrap();
        return;
    }
    let dir = scratch("rename");
    let path = dir.join("a.json");
    write_atomic(&path, b"old").unwrap();
    abort_child(
        "an_abort_before_the_rename_leaves_the_old_file",
        &dir,
        "file-rename:1",
    );
    assert_eq!(std::fs::read(&path).unwrap(), b"old");
    // The temporary was written whole and synced; the next write replaces it.
    assert_eq!(std::fs::read(with_suffix(&path, ".tmp")).unwrap(), b"new");
    write_atomic(&path, b"next").unwrap();
    assert_eq!(std::fs::read(&path).unwrap(), b"next");
    assert!(!with_suffix(&path, ".tmp").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn an_abort_between_the_renames_of_a_folder_swap_leaves_the_old_folder_found() {
    if let Some(dir) = child_dir() {
        swap_in(&dir.join("seed0"), "second");
        return;
    }
    let dir = scratch("swap");
    let target = dir.join("seed0");
    swap_in(&target, "first");
    abort_child(
        "an_abort_between_the_renames_of_a_folder_swap_leaves_the_old_folder_found",
        &dir,
        "dir-swap:1",
    );
    assert!(!target.exists());
    let found = existing_dir(&target).unwrap();
    assert_eq!(found, with_suffix(&target, ".old"));
    assert_eq!(std::fs::read(found.join("state")).unwrap(), b"first");
    swap_in(&target, "third");
    assert_eq!(std::fs::read(target.join("state")).unwrap(), b"third");
    assert!(!with_suffix(&target, ".old").exists() && !with_suffix(&target, ".tmp").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn an_abort_before_the_old_folder_is_removed_leaves_the_new_one_in_place() {
    if let Some(dir) = child_dir() {
        swap_in(&dir.join("seed0"), "second");
        return;
    }
    let dir = scratch("cleanup");
    let target = dir.join("seed0");
    swap_in(&target, "first");
    abort_child(
        "an_abort_before_the_old_folder_is_removed_leaves_the_new_one_in_place",
        &dir,
        "dir-cleanup:1",
    );
    assert_eq!(existing_dir(&target), Some(target.clone()));
    assert_eq!(std::fs::read(target.join("state")).unwrap(), b"second");
    assert!(with_suffix(&target, ".old").exists());
    swap_in(&target, "third");
    assert_eq!(std::fs::read(target.join("state")).unwrap(), b"third");
    assert!(!with_suffix(&target, ".old").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_fault_point_fires_at_its_count_only() {
    if let Some(dir) = child_dir() {
        for i in 0..5u8 {
            write_atomic(&dir.join(format!("f{i}")), &[i]).unwrap();
        }
        return;
    }
    let dir = scratch("count");
    abort_child(
        "the_fault_point_fires_at_its_count_only",
        &dir,
        "file-rename:3",
    );
    // The first two writes completed, the third stopped before its rename.
    assert!(dir.join("f0").exists() && dir.join("f1").exists());
    assert!(!dir.join("f2").exists() && with_suffix(&dir.join("f2"), ".tmp").exists());
    assert!(!dir.join("f3").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}
