//! Checkpoints: a highway run interrupted from inside (`--stop-after`), killed from outside
//! at random moments, or aborted at each of rl-io's fault points resumes to exactly the
//! uninterrupted result.

use crate::support::*;
use rand::RngExt;
use serde_json::Value;
use std::os::unix::process::ExitStatusExt;
use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

/// The short run's training steps per seed.
const STEPS: u64 = 2400;

/// The short highway run (2 seeds, 2,400 steps, a checkpoint every 600 steps) into `out`.
pub fn highway_short_command(out: &Path, extra: &[&str]) -> Command {
    highway_short_checkpointed(out, 600, extra)
}

/// The short run with a checkpoint every `every` steps: the checkpoints' spacing is not part
/// of a run's result, so any spacing ends with the same files.
fn highway_short_checkpointed(out: &Path, every: u64, extra: &[&str]) -> Command {
    let mut command = runner();
    command
        .args([
            "reproduce",
            "highway-ddqn",
            "--steps",
            &STEPS.to_string(),
            "--seeds",
            "2",
            "--eval-episodes",
            "2",
            "--checkpoint-every",
            &every.to_string(),
            "--validate-every",
            "500",
        ])
        .args(["--set", "learning_starts=200", "--out"])
        .arg(out)
        .args(extra);
    command
}

fn highway_short(out: &Path, extra: &[&str]) -> Output {
    highway_short_command(out, extra).output().unwrap()
}

/// The short run, uninterrupted, once for every test that compares against it: its folder
/// and exit code.
pub fn uninterrupted() -> (&'static Path, Option<i32>) {
    // Like `trained_highway`'s, this folder outlives the tests (statics are never dropped),
    // under cargo's folder for test files.
    static RUN: OnceLock<(Scratch, Option<i32>)> = OnceLock::new();
    let (dir, code) = RUN.get_or_init(|| {
        let whole = Scratch::new("resume-whole");
        let done = highway_short(&whole, &[]);
        // Too short to learn: the checks may fail (exit 1), but the run must not error.
        expect_code(&done, &[0, 1]);
        (whole, done.status.code())
    });
    (dir.path(), *code)
}

/// The step of the checkpoint the run would resume `seed` from (0 without one).
fn checkpoint_step(out: &Path, seed: u64) -> u64 {
    let dir = out.join("checkpoints").join(format!("seed{seed}"));
    rl_io::existing_dir(&dir)
        .and_then(|d| std::fs::read_to_string(d.join("trainer.json")).ok())
        .and_then(|text| serde_json::from_str::<Value>(&text).ok())
        .and_then(|v| v["t"].as_u64())
        .unwrap_or(0)
}

/// How far both seeds have come: the lower of their checkpoints' steps.
fn progress(out: &Path) -> u64 {
    checkpoint_step(out, 0).min(checkpoint_step(out, 1))
}

/// What an interruption left in a run folder: each seed's checkpoint step, and the
/// temporary files and folders still there.
fn landing(out: &Path) -> String {
    let leftovers: Vec<String> = run_files(out)
        .into_keys()
        .filter(|f| f.contains(".tmp") || f.contains(".old"))
        // A checkpoint folder counts once, not once per file in it.
        .map(|f| match f.find(".tmp/").or_else(|| f.find(".old/")) {
            Some(i) => f[..i + 5].to_string(),
            None => f,
        })
        .collect::<std::collections::BTreeSet<_>>()
        .into_iter()
        .collect();
    format!(
        "checkpoints at steps {} and {}, summary {}, leftovers {leftovers:?}",
        checkpoint_step(out, 0),
        checkpoint_step(out, 1),
        if out.join("summary.json").exists() {
            "written"
        } else {
            "not yet"
        }
    )
}

#[test]
fn an_interrupted_highway_run_resumes_to_exactly_the_uninterrupted_result() {
    let (whole, code) = uninterrupted();
    let parts = Scratch::new("resume-parts");

    let stopped = highway_short(&parts, &["--stop-after", "1000"]);
    assert_eq!(stopped.status.code(), Some(2), "{stopped:?}");
    let stderr = String::from_utf8_lossy(&stopped.stderr);
    assert!(stderr.contains("--resume"), "{stderr}");
    assert!(!parts.join("summary.json").exists());
    let t = checkpoint_step(&parts, 0);
    assert!((1000..STEPS).contains(&t), "stopped at step {t}");

    // Resuming against another budget is refused, with the reason.
    let other = runner()
        .args([
            "reproduce",
            "highway-ddqn",
            "--steps",
            "3000",
            "--seeds",
            "2",
        ])
        .args(["--checkpoint-every", "600", "--resume", "--out"])
        .arg(&parts)
        .output()
        .unwrap();
    assert_eq!(other.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&other.stderr);
    assert!(
        stderr.contains("of another run") && stderr.contains("step budget"),
        "{stderr}"
    );

    let resumed = highway_short(&parts, &["--resume"]);
    assert_eq!(resumed.status.code(), code, "{resumed:?}");
    assert!(String::from_utf8_lossy(&resumed.stdout).contains("resumed from checkpoints"));
    assert_same_run(whole, &parts);

    // Validated every 500 steps, at episode ends: about five times per seed, and each
    // seed is evaluated with the network of its best validation.
    let a = read_json(&whole.join("summary.json"));
    let validations = a["metrics"]["validations"].as_array().unwrap();
    assert_eq!(validations.len(), 2);
    for (seed, v) in validations.iter().enumerate() {
        let v = v.as_array().unwrap();
        assert!((4..=5).contains(&v.len()), "{v:?}");
        let best = v
            .iter()
            .max_by(|x, y| x[1].as_f64().unwrap().total_cmp(&y[1].as_f64().unwrap()))
            .unwrap();
        assert_eq!(a["metrics"]["selected_steps"][seed], best[0]);
    }
}

/// Kills that land while the run trains, then kills aimed at its evaluation and output
/// (which miss when the run finishes first).
const TRAINING_KILLS: u64 = 4;
const OUTPUT_KILLS: u64 = 2;
/// The killed runs' checkpoint spacing: the uninterrupted run's is 600, and a finer one
/// gives the kills more places to land.
const KILLED_EVERY: u64 = 200;

#[test]
fn a_highway_run_killed_at_random_moments_resumes_to_exactly_the_uninterrupted_result() {
    let (whole, code) = uninterrupted();
    let parts = Scratch::new("killed");
    let mut rng = rl_core::rng_from_seed(2026);
    let mut landed = Vec::new();
    // Each kill in training waits for both seeds to checkpoint at or past a step drawn from
    // those ahead (leaving room for the kills still to come), so that the run gets on
    // between kills however loaded the machine is, then for a random share of the time one
    // checkpoint interval took, and kills the run wherever it then is.
    for kill in 0..TRAINING_KILLS + OUTPUT_KILLS {
        let before = progress(&parts);
        let room = KILLED_EVERY * TRAINING_KILLS.saturating_sub(kill);
        let target = if kill < TRAINING_KILLS && before < STEPS {
            // A kill that landed late leaves less room than planned, never an empty range.
            rng.random_range(before + 1..=(STEPS - room).max(before + 1))
        } else {
            STEPS
        };
        let mut child = highway_short_checkpointed(&parts, KILLED_EVERY, &["--resume"])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        let started = Instant::now();
        let status = kill_past(&mut child, || progress(&parts), target, &mut rng);
        if status.signal() == Some(9) {
            let where_ = landing(&parts);
            println!(
                "kill {kill}: resumed from step {before}, waited for {target}, killed after {:?}: {where_}",
                started.elapsed()
            );
            landed.push(where_);
        } else {
            // The run finished before the kill: only possible once training was done.
            assert!(kill >= TRAINING_KILLS, "kill {kill} missed: {status:?}");
            assert_eq!(status.code(), code, "kill {kill}: {status:?}");
            println!("kill {kill}: the run finished first");
            break;
        }
    }
    assert!(landed.len() as u64 >= TRAINING_KILLS, "{landed:?}");

    let resumed = highway_short(&parts, &["--resume"]);
    assert_eq!(resumed.status.code(), code, "{resumed:?}");
    assert_same_run(whole, &parts);
}

/// Waits until `progress()` (checkpoints the running `child` wrote) reaches `target`, then
/// for a random share of the shortest time between two of its checkpoints, and kills it
/// wherever it then is; returns how it ended (by the kill, or on its own first). The
/// shortest interval, without the child's start-up, keeps the wait under the time its next
/// checkpoint takes however the load changes.
fn kill_past(
    child: &mut std::process::Child,
    progress: impl Fn() -> u64,
    target: u64,
    rng: &mut rl_core::Rng,
) -> std::process::ExitStatus {
    let (mut seen, mut changed, mut interval) = (progress(), None::<Instant>, None::<Duration>);
    loop {
        let now = progress();
        if now != seen {
            if let Some(at) = changed {
                interval = Some(interval.map_or(at.elapsed(), |i| i.min(at.elapsed())));
            }
            (seen, changed) = (now, Some(Instant::now()));
        }
        if now >= target {
            break;
        }
        if let Some(status) = child.try_wait().unwrap() {
            return status;
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    let interval = interval.unwrap_or(Duration::ZERO);
    std::thread::sleep(interval.mul_f64(rng.random_range(0.0..1.0)));
    let _ = child.kill();
    child.wait().unwrap()
}

/// Runs the short run with `--resume`, aborted at `fault`; returns its standard error.
fn aborted_at(out: &Path, fault: &str) -> String {
    let run = highway_short_command(out, &["--resume"])
        .env(rl_io::FAULT_ENV, fault)
        .output()
        .unwrap();
    let stderr = stderr(&run);
    assert_eq!(
        run.status.signal(),
        Some(6),
        "{fault}: not aborted: {run:?}"
    );
    let point = fault.split(':').next().unwrap();
    assert!(stderr.contains(&format!("aborting at {point}")), "{stderr}");
    println!("{fault}: {}", landing(out));
    stderr
}

/// The seed whose checkpoint folder is in the state `state` says, if any.
fn seed_where(out: &Path, state: impl Fn(&Path, &Path) -> bool) -> Option<u64> {
    (0..2).find(|seed| {
        let dir = out.join("checkpoints").join(format!("seed{seed}"));
        state(&dir, &rl_io::with_suffix(&dir, ".old"))
    })
}

#[test]
fn a_highway_run_aborted_at_each_fault_point_resumes_to_exactly_the_uninterrupted_result() {
    let (whole, code) = uninterrupted();
    let parts = Scratch::new("faults");

    // In the first checkpoints: config.json is the first file renamed into place, then
    // each seed writes four files into its checkpoint folder.
    let stderr = aborted_at(&parts, "file-rename:6");
    assert!(stderr.contains("checkpoints/seed"), "{stderr}");
    assert!(!parts.join("summary.json").exists());

    // Between the renames of a checkpoint swap: the seed's previous checkpoint is only
    // `<seed>.old`, and that is what the resumed run must take.
    aborted_at(&parts, "dir-swap:2");
    let swapped = seed_where(&parts, |dir, old| !dir.exists() && old.exists());
    assert!(swapped.is_some(), "{}", landing(&parts));

    // After the swap, before the old folder is removed: both are there.
    aborted_at(&parts, "dir-cleanup:2");
    let both = seed_where(&parts, |dir, old| dir.exists() && old.exists());
    assert!(both.is_some(), "{}", landing(&parts));

    let resumed = highway_short(&parts, &["--resume"]);
    assert_eq!(resumed.status.code(), code, "{resumed:?}");
    assert_same_run(whole, &parts);

    // Resumed once more, a finished run only writes its results again, one file after the
    // other, the summary last: abort before that last rename, then finish.
    let results = run_files(whole)
        .keys()
        .filter(|f| !f.starts_with("checkpoints/"))
        .count();
    let stderr = aborted_at(&parts, &format!("file-rename:{results}"));
    assert!(stderr.contains("summary.json"), "{stderr}");
    assert!(parts.join("summary.json.tmp").exists());
    let resumed = highway_short(&parts, &["--resume"]);
    assert_eq!(resumed.status.code(), code, "{resumed:?}");
    assert_same_run(whole, &parts);

    // A kill in the swap of a seed's last checkpoint leaves `<seed>.old` beside `<seed>`
    // (while removing it) or instead of it (between the renames). The resumed run, whose
    // training is done, writes no checkpoint whose swap would clean that up: it finishes
    // the swap itself, and ends with the uninterrupted run's files.
    let last = parts.join("checkpoints").join("seed1");
    let old = rl_io::with_suffix(&last, ".old");
    copy_dir(&last, &old);
    std::fs::remove_file(old.join("trainer.json")).unwrap();
    let resumed = highway_short(&parts, &["--resume"]);
    assert_eq!(resumed.status.code(), code, "{resumed:?}");
    assert_same_run(whole, &parts);
    std::fs::rename(&last, &old).unwrap();
    let resumed = highway_short(&parts, &["--resume"]);
    assert_eq!(resumed.status.code(), code, "{resumed:?}");
    assert_same_run(whole, &parts);
}

/// Copies the files of the folder `from` into a new folder `to`.
fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir(to).unwrap();
    for entry in std::fs::read_dir(from).unwrap() {
        let path = entry.unwrap().path();
        std::fs::copy(&path, to.join(path.file_name().unwrap())).unwrap();
    }
}

#[test]
fn one_seed_run_alone_on_one_thread_gives_that_seed_s_numbers_in_a_run_of_several() {
    // What `rl_driving.train` and a sweep's trial run: `--seed S --seeds 1 --threads 1`.
    let (whole, _) = uninterrupted();
    let alone = Scratch::new("resume-one-seed");
    let mut command = runner();
    command
        .args(["reproduce", "highway-ddqn", "--steps", &STEPS.to_string()])
        .args(["--seed", "1", "--seeds", "1", "--threads", "1"])
        .args(["--eval-episodes", "2", "--checkpoint-every", "600"])
        .args([
            "--validate-every",
            "500",
            "--set",
            "learning_starts=200",
            "--out",
        ])
        .arg(&alone);
    expect_code(&command.output().unwrap(), &[0, 1]);
    let of_two = read_json(&whole.join("summary.json"))["metrics"].clone();
    let of_one = read_json(&alone.join("summary.json"))["metrics"].clone();
    assert_eq!(of_one["seeds"], serde_json::json!([1]));
    assert_eq!(of_one["eval_per_seed"][0], of_two["eval_per_seed"][1]);
    assert_eq!(of_one["validations"][0], of_two["validations"][1]);
    assert_eq!(of_one["selected_steps"][0], of_two["selected_steps"][1]);
    let model = |dir: &Path| std::fs::read(dir.join("model_seed1/model.safetensors")).unwrap();
    assert!(model(&alone) == model(whole), "seed 1's network differs");
    let seed1_episodes = |dir: &Path| -> Vec<String> {
        std::fs::read_to_string(dir.join("metrics.jsonl"))
            .unwrap()
            .lines()
            .filter(|l| read_line(l)["seed"] == 1)
            .map(str::to_string)
            .collect()
    };
    let episodes = seed1_episodes(&alone);
    assert!(!episodes.is_empty());
    assert_eq!(episodes, seed1_episodes(whole));
}

fn read_line(line: &str) -> Value {
    serde_json::from_str(line).unwrap()
}

/// The short highway-best run: 2 seeds, 3 imitation rounds of 80 labels each with a cheap
/// teacher, 1 evaluation episode; it checkpoints each seed after every round.
fn best_short_command(out: &Path, extra: &[&str]) -> Command {
    let mut command = runner();
    command
        .args([
            "reproduce",
            "highway-best",
            "--seeds",
            "2",
            "--steps",
            "240",
            "--eval-episodes",
            "1",
            "--threads",
            "2",
        ])
        .args(["--set", "rounds=3", "--set", "teacher_budget=10"])
        .args(["--set", "updates_per_round=20", "--out"])
        .arg(out)
        .args(extra);
    command
}

/// Imitation rounds checkpointed so far, over both seeds (seeds train one after the other).
fn rounds_done(out: &Path) -> u64 {
    (0..2)
        .map(|seed| {
            let dir = out.join("checkpoints").join(format!("seed{seed}"));
            rl_io::existing_dir(&dir)
                .and_then(|d| std::fs::read_to_string(d.join("imitation.json")).ok())
                .and_then(|text| serde_json::from_str::<Value>(&text).ok())
                .and_then(|v| v["rounds_done"].as_u64())
                .unwrap_or(0)
        })
        .sum()
}

#[test]
fn an_imitation_run_killed_at_random_moments_resumes_to_exactly_the_uninterrupted_result() {
    const ROUNDS: u64 = 6;
    const KILLS: u64 = 3;
    let whole = Scratch::new("best-whole");
    let done = best_short_command(&whole, &[]).output().unwrap();
    // Too short to learn: the checks fail (exit 1), but the run must not error.
    expect_code(&done, &[0, 1]);
    let code = done.status.code();
    assert_eq!(rounds_done(&whole), ROUNDS);

    let parts = Scratch::new("best-killed");
    let mut rng = rl_core::rng_from_seed(2027);
    // The last round is left to the final resume, so that every kill lands before the run
    // ends however fast the rounds after the target go (a seed's first rounds, whose
    // untrained network crashes at once, are much shorter than its later ones).
    let last = ROUNDS - 1;
    let mut landed = 0;
    for kill in 0..KILLS {
        let before = rounds_done(&parts);
        if before >= last {
            break;
        }
        // A round after those done, leaving one for each kill still to come where there
        // is room, then a random share of the shortest time a round took in this child.
        let room = last.saturating_sub(KILLS - 1 - kill).max(before + 1);
        let target = rng.random_range(before + 1..=room);
        let mut child = best_short_command(&parts, &["--resume"])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        let status = kill_past(&mut child, || rounds_done(&parts), target, &mut rng);
        assert_eq!(status.signal(), Some(9), "kill {kill} missed: {status:?}");
        landed += 1;
        println!(
            "kill {kill}: waited for round {target}, killed with {} rounds checkpointed",
            rounds_done(&parts)
        );
    }
    assert!(landed >= 1, "no kill landed");
    let resumed = best_short_command(&parts, &["--resume"]).output().unwrap();
    assert_eq!(resumed.status.code(), code, "{resumed:?}");
    assert!(String::from_utf8_lossy(&resumed.stdout).contains("resumed from checkpoints"));
    assert_same_run(&whole, &parts);
}
