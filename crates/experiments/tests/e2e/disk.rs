//! Files that cannot be written: a full disk (a small tmpfs) or a read-only folder stops the
//! run with one line naming the path, keeps the previous checkpoint whole and leaves no
//! temporary behind; once writing works again, the run resumes to the uninterrupted result.

use crate::resume::{highway_short_command, uninterrupted};
use crate::support::*;
use std::path::Path;
use std::process::Output;

/// The run's standard error is one `error:` line that names `path` and says `cause` once.
fn assert_one_line_error(run: &Output, path: &str, cause: &str) {
    assert_eq!(run.status.code(), Some(2), "{run:?}");
    let stderr = stderr(run);
    let lines: Vec<&str> = stderr.trim().lines().collect();
    assert_eq!(lines.len(), 1, "{stderr}");
    assert!(
        lines[0].starts_with("error: ")
            && lines[0].contains(path)
            && lines[0].matches(cause).count() == 1,
        "{stderr}"
    );
    assert!(!stderr.contains("panicked"), "{stderr}");
}

/// Each seed's checkpoint step, read from its trainer file.
fn checkpoint_steps(out: &Path) -> Vec<u64> {
    (0..2)
        .map(|seed| {
            let path = out.join(format!("checkpoints/seed{seed}/trainer.json"));
            read_json(&path)["t"].as_u64().unwrap()
        })
        .collect()
}

/// The temporary files and folders in a run folder.
fn temporaries(out: &Path) -> Vec<String> {
    run_files(out)
        .into_keys()
        .filter(|f| f.contains(".tmp") || f.contains(".old"))
        .collect()
}

/// Bytes in use on the file system holding `dir`.
fn used_bytes(dir: &Path) -> u64 {
    let out = std::process::Command::new("df")
        .args(["-B1", "--output=used"])
        .arg(dir)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    text.lines().nth(1).unwrap().trim().parse().unwrap()
}

#[test]
fn a_full_disk_stops_the_run_with_the_path_and_the_run_resumes_once_there_is_room() {
    let (whole, code) = uninterrupted();
    let disk = Scratch::new("full-disk").created();
    // 1 MiB holds the first checkpoints (about 390 kB a seed) but not a second one beside
    // them: the replay memory in a checkpoint grows with the steps.
    let mount = match Mount::tmpfs(&disk, 1 << 20) {
        Ok(mount) => mount,
        Err(why) => {
            println!("skipped: cannot mount a tmpfs here ({why})");
            return;
        }
    };
    let out = disk.join("run");

    // A checkpoint that does not fit.
    let full = highway_short_command(&out, &["--resume"]).output().unwrap();
    assert_one_line_error(&full, "checkpoints/seed", "No space left on device");
    println!("the checkpoints' full disk: {}", stderr(&full).trim());
    let steps = checkpoint_steps(&out);
    assert!(steps.iter().all(|t| (600..1200).contains(t)), "{steps:?}");
    assert_eq!(temporaries(&out), Vec::<String>::new());
    assert!(!out.join("summary.json").exists());

    // Room again: the previous checkpoints are whole, and the run ends as if never stopped.
    mount.remount("size=16m");
    let resumed = highway_short_command(&out, &["--resume"]).output().unwrap();
    assert_eq!(resumed.status.code(), code, "{resumed:?}");
    assert_same_run(whole, &out);

    // A result that does not fit: with the training done, the run only writes its results
    // again, and stops at the first one past the little room left. Every result is then
    // either rewritten whole or untouched, so the folder is still the uninterrupted one.
    mount.remount(&format!("size={}", used_bytes(&disk) + (16 << 10)));
    let full = highway_short_command(&out, &["--resume"]).output().unwrap();
    assert_one_line_error(&full, "/run/", "No space left on device");
    println!("the results' full disk: {}", stderr(&full).trim());
    assert_same_run(whole, &out);
    mount.remount("size=16m");
    let resumed = highway_short_command(&out, &["--resume"]).output().unwrap();
    assert_eq!(resumed.status.code(), code, "{resumed:?}");
    assert_same_run(whole, &out);
}

#[test]
fn a_read_only_checkpoint_folder_stops_the_run_with_the_path_and_the_run_resumes_once_writable() {
    let (whole, code) = uninterrupted();
    let out = Scratch::new("read-only");
    let stopped = highway_short_command(&out, &["--stop-after", "1000"])
        .output()
        .unwrap();
    assert_eq!(stopped.status.code(), Some(2), "{stopped:?}");
    let before = checkpoint_steps(&out);

    // As root, permissions do not stop a write; a read-only mount does.
    let read_only = match Mount::read_only(&out.join("checkpoints")) {
        Ok(mount) => mount,
        Err(why) => {
            println!("skipped: cannot mount a read-only folder here ({why})");
            return;
        }
    };
    let refused = highway_short_command(&out, &["--resume"]).output().unwrap();
    assert_one_line_error(&refused, "checkpoints/seed", "Read-only file system");
    println!("the read-only folder: {}", stderr(&refused).trim());
    assert_eq!(checkpoint_steps(&out), before);
    drop(read_only);
    assert_eq!(temporaries(&out), Vec::<String>::new());

    let resumed = highway_short_command(&out, &["--resume"]).output().unwrap();
    assert_eq!(resumed.status.code(), code, "{resumed:?}");
    assert_same_run(whole, &out);
}
