//! What the end-to-end tests share: running the runner, scratch folders removed on drop,
//! reading JSON, and one trained highway run for the tests that need a trained agent.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;

use serde_json::Value;

/// The runner binary, as `cargo xtask` runs it.
pub fn runner() -> Command {
    Command::new(env!("CARGO_BIN_EXE_experiments"))
}

/// The workspace's root folder.
pub fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// A scratch folder for one test, under cargo's folder for test files, removed on drop.
#[derive(Debug)]
pub struct Scratch(PathBuf);

impl Scratch {
    /// A fresh, not yet created folder named after `name`.
    pub fn new(name: &str) -> Self {
        let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
            .join(format!("e2e-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        Scratch(dir)
    }

    /// The folder.
    pub fn path(&self) -> &Path {
        &self.0
    }

    /// Creates the folder (runs create their own) and returns it.
    pub fn created(self) -> Self {
        std::fs::create_dir_all(&self.0).unwrap();
        self
    }
}

impl std::ops::Deref for Scratch {
    type Target = Path;
    fn deref(&self) -> &Path {
        &self.0
    }
}

impl AsRef<Path> for Scratch {
    fn as_ref(&self) -> &Path {
        &self.0
    }
}

impl AsRef<std::ffi::OsStr> for Scratch {
    fn as_ref(&self) -> &std::ffi::OsStr {
        self.0.as_os_str()
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// Reads a JSON file, panicking with the path if it cannot.
pub fn read_json(path: &Path) -> Value {
    let text =
        std::fs::read_to_string(path).unwrap_or_else(|e| panic!("reading {}: {e}", path.display()));
    serde_json::from_str(&text).unwrap()
}

/// Asserts the run exited with one of `codes`, showing its output when not.
pub fn expect_code(output: &Output, codes: &[i32]) {
    assert!(
        output.status.code().is_some_and(|c| codes.contains(&c)),
        "exit {:?}\nstdout:\n{}\nstderr:\n{}",
        output.status.code(),
        String::from_utf8_lossy(&output.stdout),
        String::from_utf8_lossy(&output.stderr)
    );
}

/// The standard error of a run, as text.
pub fn stderr(output: &Output) -> String {
    String::from_utf8_lossy(&output.stderr).into_owned()
}

/// The standard error of a run the runner refused: it must have exited with code 2.
pub fn refusal(output: &Output) -> String {
    expect_code(output, &[2]);
    stderr(output)
}

/// One short highway-ddqn run (2 seeds, 1,200 steps), trained once for every test that
/// needs a trained run: its folder, kept until the test process ends.
pub fn trained_highway() -> &'static Path {
    // Statics are never dropped, so this folder outlives the tests; it lives under
    // cargo's folder for test files, which `cargo clean` removes.
    static RUN: OnceLock<Scratch> = OnceLock::new();
    RUN.get_or_init(|| {
        let scratch = Scratch::new("trained-highway");
        let result = runner()
            .args([
                "reproduce",
                "highway-ddqn",
                "--steps",
                "1200",
                "--seeds",
                "2",
                "--eval-episodes",
                "2",
            ])
            .args(["--set", "learning_starts=200", "--out"])
            .arg(scratch.path())
            .output()
            .unwrap();
        // Too short to learn: the checks may fail (exit 1), but the run must not error (exit 2).
        expect_code(&result, &[0, 1]);
        scratch
    })
    .path()
}

/// Every file under `dir` by its path relative to `dir`, with a TensorBoard event file's
/// creation time (in its name) replaced by `*`; the run's lock file is left out.
pub fn run_files(dir: &Path) -> std::collections::BTreeMap<String, PathBuf> {
    fn walk(root: &Path, dir: &Path, out: &mut std::collections::BTreeMap<String, PathBuf>) {
        for entry in std::fs::read_dir(dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display())) {
            let path = entry.unwrap().path();
            if path.is_dir() {
                walk(root, &path, out);
                continue;
            }
            let relative = path
                .strip_prefix(root)
                .unwrap()
                .to_string_lossy()
                .into_owned();
            if relative == rl_io::LOCK_FILE {
                continue;
            }
            let key = match relative.split_once("events.out.tfevents.") {
                Some((head, tail)) => {
                    let name = tail.split_once('.').map_or(tail, |(_, name)| name);
                    format!("{head}events.out.tfevents.*.{name}")
                }
                None => relative,
            };
            out.insert(key, path);
        }
    }
    let mut files = std::collections::BTreeMap::new();
    walk(dir, dir, &mut files);
    files
}

/// Asserts that the run folder `actual` holds the same files as `expected`, each equal byte
/// for byte, except what measures wall-clock time: the seconds and rates of JSON files and
/// TensorBoard's `wall_time` (event files are compared by their scalars).
pub fn assert_same_run(expected: &Path, actual: &Path) {
    let (want, got) = (run_files(expected), run_files(actual));
    assert_eq!(
        want.keys().collect::<Vec<_>>(),
        got.keys().collect::<Vec<_>>(),
        "the two run folders hold different files"
    );
    for (name, a) in &want {
        let b = &got[name];
        // A JSON file holding a timing (`runner::report::is_timing`) is compared without it.
        let timed = |p: &Path| {
            let text = std::fs::read_to_string(p).unwrap_or_default();
            serde_json::from_str::<Value>(&text)
                .is_ok_and(|value| runner::report::without_timings(&value) != value)
        };
        if name.ends_with(".json") && (timed(a) || timed(b)) {
            assert_eq!(
                runner::report::without_timings(&read_json(a)),
                runner::report::without_timings(&read_json(b)),
                "{name} differs"
            );
        } else if name.contains("tfevents") {
            let scalars = |p: &Path| runner::tensorboard::read_scalars(p).unwrap();
            assert!(scalars(a) == scalars(b), "{name} differs");
        } else {
            assert!(
                std::fs::read(a).unwrap() == std::fs::read(b).unwrap(),
                "{name} differs"
            );
        }
    }
}

/// A file system mounted for one test, unmounted on drop (the tests run as root; where
/// mounting is not allowed, the constructors say why and the test skips).
#[derive(Debug)]
pub struct Mount(PathBuf);

/// Runs `mount` with `args`; its complaint when it fails.
fn mount(args: &[&std::ffi::OsStr]) -> Result<(), String> {
    let out = Command::new("mount")
        .args(args)
        .output()
        .map_err(|e| format!("running mount: {e}"))?;
    if out.status.success() {
        Ok(())
    } else {
        Err(format!(
            "mount {args:?}: {}",
            String::from_utf8_lossy(&out.stderr).trim()
        ))
    }
}

impl Mount {
    /// A tmpfs of `size` bytes on the existing folder `dir`.
    pub fn tmpfs(dir: &Path, size: u64) -> Result<Self, String> {
        let options = format!("size={size}");
        mount(&[
            "-t".as_ref(),
            "tmpfs".as_ref(),
            "-o".as_ref(),
            options.as_ref(),
            "tmpfs".as_ref(),
            dir.as_os_str(),
        ])?;
        Ok(Mount(dir.to_owned()))
    }

    /// The existing folder `dir` mounted over itself, read-only.
    pub fn read_only(dir: &Path) -> Result<Self, String> {
        mount(&["--bind".as_ref(), dir.as_os_str(), dir.as_os_str()])?;
        let bound = Mount(dir.to_owned());
        mount(&["-o".as_ref(), "remount,bind,ro".as_ref(), dir.as_os_str()])?;
        Ok(bound)
    }

    /// Changes the mount's options (`size=...` of a tmpfs).
    pub fn remount(&self, options: &str) {
        let options = format!("remount,{options}");
        mount(&["-o".as_ref(), options.as_ref(), self.0.as_os_str()]).unwrap();
    }
}

impl Drop for Mount {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg(&self.0).output();
    }
}

#[test]
fn the_run_comparison_ignores_wall_clock_time_only() {
    let (a, b) = (
        Scratch::new("compare-a").created(),
        Scratch::new("compare-b").created(),
    );
    for (dir, seconds, created) in [(&a, 1.5, 100), (&b, 2.5, 200)] {
        let summary = serde_json::json!({"wall_seconds": seconds, "metrics": {"train_seconds": seconds, "return": 3.0}});
        rl_io::write_atomic(&dir.join("summary.json"), summary.to_string().as_bytes()).unwrap();
        let mut board = runner::tensorboard::EventWriter::create(&dir.join("tb"), "run").unwrap();
        board.scalar("return", 1, 3.0).unwrap();
        let path = board.finish().unwrap();
        let renamed = path.with_file_name(format!("events.out.tfevents.{created}.run"));
        std::fs::rename(&path, renamed).unwrap();
        rl_io::write_atomic(&dir.join("metrics.jsonl"), b"{\"return\":3.0}\n").unwrap();
    }
    rl_io::lock_dir(&b).unwrap();
    assert_same_run(&a, &b);
    rl_io::write_atomic(&b.join("metrics.jsonl"), b"{\"return\":3.5}\n").unwrap();
    let differs = std::panic::catch_unwind(|| assert_same_run(&a, &b)).unwrap_err();
    let message = differs.downcast_ref::<String>().unwrap();
    assert!(message.contains("metrics.jsonl differs"), "{message}");
    rl_io::write_atomic(&b.join("left.tmp"), b"").unwrap();
    assert!(std::panic::catch_unwind(|| assert_same_run(&a, &b)).is_err());
}
