//! Two runs into one folder at once: the second is refused, naming the first, instead of
//! interleaving their files; the kernel frees the folder when the first dies.

use crate::resume::highway_short_command;
use crate::support::*;
use std::process::Stdio;
use std::time::{Duration, Instant};

#[test]
fn a_second_run_into_a_folder_being_written_is_refused_and_a_killed_run_frees_it() {
    let out = Scratch::new("two-runs");
    let mut first = highway_short_command(&out, &[])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let pid = first.id();
    // The first run holds the folder once its pid is in the lock file.
    let lock = out.join(rl_io::LOCK_FILE);
    let started = Instant::now();
    while std::fs::read_to_string(&lock).map_or(true, |t| t.trim() != pid.to_string()) {
        assert!(first.try_wait().unwrap().is_none(), "the first run ended");
        // Not a bound on speed: a guard against waiting forever should the lock never come.
        assert!(started.elapsed() < Duration::from_secs(600), "no lock");
        std::thread::sleep(Duration::from_millis(2));
    }

    let second = highway_short_command(&out, &["--resume"]).output().unwrap();
    assert_eq!(second.status.code(), Some(2), "{second:?}");
    let refusal = stderr(&second);
    assert!(
        refusal.contains(&format!(
            "another run (pid {pid}) is writing in {}; wait for it to finish or choose another --out",
            out.display()
        )),
        "{refusal}"
    );
    // Refused before it wrote or trained anything.
    assert!(!String::from_utf8_lossy(&second.stdout).contains("trained"));
    assert!(first.try_wait().unwrap().is_none(), "the first run ended");

    first.kill().unwrap();
    first.wait().unwrap();
    let free = rl_io::lock_dir(&out).expect("the killed run's lock is released");
    assert_eq!(free.dir(), out.path());
}

#[test]
fn every_command_that_writes_a_folder_refuses_one_that_is_locked() {
    let out = Scratch::new("locked").created();
    let held = rl_io::lock_dir(&out).unwrap();
    let golden = workspace().join("data/golden/taxi_v3_table.json");
    let runs = [
        (
            runner()
                .args(["reproduce", "taxi", "--out"])
                .arg(&out)
                .output()
                .unwrap(),
            "--out",
        ),
        (
            runner()
                .args(["reproduce", "cartpole", "--out"])
                .arg(&out)
                .output()
                .unwrap(),
            "--out",
        ),
        (
            runner()
                .args(["reproduce", "highway", "--out"])
                .arg(&out)
                .output()
                .unwrap(),
            "--out",
        ),
        (
            runner()
                .args(["reproduce", "all", "--out"])
                .arg(&out)
                .output()
                .unwrap(),
            "--out",
        ),
        (
            runner()
                .arg("golden")
                .arg(&golden)
                .arg("--emit")
                .arg(&out)
                .output()
                .unwrap(),
            "--emit",
        ),
    ];
    for (run, option) in runs {
        assert_eq!(run.status.code(), Some(2), "{run:?}");
        let refusal = stderr(&run);
        assert!(
            refusal.contains(&format!(
                "another run (pid {}) is writing in {}; wait for it to finish or choose another {option}",
                std::process::id(),
                out.display()
            )),
            "{refusal}"
        );
    }
    // Nothing but the lock file was written.
    let names: Vec<_> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names, vec![std::ffi::OsString::from(rl_io::LOCK_FILE)]);
    drop(held);
}
