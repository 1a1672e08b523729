//! `cargo xtask fuzz [TARGET] [--seconds N]`: runs the fuzz targets in `fuzz/` with
//! cargo-fuzz (libFuzzer, on the nightly toolchain), one after another.
//!
//! Each run grows a working corpus in `target/fuzz/corpus/<target>/` from the seeds in
//! `fuzz/seeds/<target>/` and the stored defects in `fuzz/regressions/<target>/`, and
//! writes what makes the target fail into `target/fuzz/artifacts/<target>/`. Such an
//! input belongs in `fuzz/regressions/<target>/`, where the stable test suite replays it.
//! A target that reads a format has a dictionary of its tokens in `fuzz/dicts/`.

use std::path::{Path, PathBuf};
use std::process::Command;

/// libFuzzer's default memory limit, kept deliberately: every size a config or a file
/// can ask for is refused well below it, so a report of running out of memory is a defect.
const RSS_LIMIT_MB: u32 = 2048;
/// How long each target runs unless told.
const DEFAULT_SECONDS: u64 = 60;

const HELP: &str = "usage: cargo xtask fuzz [TARGET] [--seconds N] [--list]

Runs a fuzz target (or every target, one after another) for N seconds each
(default 60) with cargo-fuzz on the nightly toolchain. Needs
`cargo install cargo-fuzz` and `rustup toolchain install nightly`.";

/// What the command line asks for.
#[derive(Debug, PartialEq)]
pub struct FuzzArgs {
    /// One target, or every target.
    pub target: Option<String>,
    /// How long each target runs.
    pub seconds: u64,
    /// Only list the targets.
    pub list: bool,
}

/// Reads `[TARGET] [--seconds N] [--list]`.
pub fn parse(args: &[String]) -> Result<FuzzArgs, String> {
    let mut out = FuzzArgs {
        target: None,
        seconds: DEFAULT_SECONDS,
        list: false,
    };
    let mut it = args.iter();
    while let Some(arg) = it.next() {
        match arg.as_str() {
            "--seconds" => {
                let value = it.next().ok_or("--seconds needs a number of seconds")?;
                out.seconds = value.parse().ok().filter(|&s| s > 0).ok_or(format!(
                    "--seconds must be a positive whole number, not `{value}`"
                ))?;
            }
            "--list" => out.list = true,
            flag if flag.starts_with('-') => {
                return Err(format!(
                    "unknown option `{flag}`; the options are --seconds N and --list"
                ));
            }
            name if out.target.is_none() => out.target = Some(name.to_string()),
            extra => return Err(format!("one target at most; `{extra}` is a second one")),
        }
    }
    Ok(out)
}

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// The targets: the files of `fuzz/fuzz_targets/`.
pub fn targets(root: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(root.join("fuzz/fuzz_targets"))
        .into_iter()
        .flatten()
        .filter_map(|e| e.ok())
        .filter_map(|e| {
            let name = e.file_name().to_string_lossy().into_owned();
            name.strip_suffix(".rs").map(str::to_string)
        })
        .collect();
    names.sort();
    names
}

fn check_tools() -> Result<(), String> {
    let ok = Command::new("cargo")
        .args(["+nightly", "fuzz", "--version"])
        .output()
        .is_ok_and(|o| o.status.success());
    if ok {
        Ok(())
    } else {
        Err(
            "`cargo +nightly fuzz` does not run here: fuzzing needs cargo-fuzz \
             (`cargo install cargo-fuzz`) and the nightly toolchain \
             (`rustup toolchain install nightly`)"
                .into(),
        )
    }
}

fn run_one(root: &Path, target: &str, seconds: u64) -> Result<(), String> {
    let work = root.join("target/fuzz");
    let corpus = work.join("corpus").join(target);
    let artifacts = work.join("artifacts").join(target);
    for dir in [&corpus, &artifacts] {
        std::fs::create_dir_all(dir).map_err(|e| format!("creating {}: {e}", dir.display()))?;
    }
    let mut read_only = vec![root.join("fuzz/seeds").join(target)];
    let regressions = root.join("fuzz/regressions").join(target);
    if regressions.is_dir() {
        read_only.push(regressions);
    }
    // The tokens of the target's formats, where it reads one.
    let dict = root.join("fuzz/dicts").join(format!("{target}.dict"));
    let dict = dict.is_file().then(|| format!("-dict={}", dict.display()));
    eprintln!(
        "fuzzing `{target}` for {seconds} s (corpus {})",
        corpus.display()
    );
    let status = Command::new("cargo")
        .arg("+nightly")
        .arg("fuzz")
        .arg("run")
        .arg("--fuzz-dir")
        .arg(root.join("fuzz"))
        .arg("--target-dir")
        .arg(work.join("build"))
        // Overflow checks and debug assertions on, as in the stable test suite.
        .arg("--debug-assertions")
        .arg(target)
        .arg(&corpus)
        .args(&read_only)
        .arg("--")
        .arg(format!("-max_total_time={seconds}"))
        .arg(format!("-rss_limit_mb={RSS_LIMIT_MB}"))
        .arg(format!("-artifact_prefix={}/", artifacts.display()))
        .arg("-print_final_stats=1")
        .args(dict)
        .env_remove("RUSTUP_TOOLCHAIN")
        .status()
        .map_err(|e| format!("could not run cargo: {e}"))?;
    if status.success() {
        Ok(())
    } else {
        Err(format!(
            "`{target}` failed; the input is in {}: copy it into fuzz/regressions/{target}/ \
             (the stable tests replay it), then fix the defect",
            artifacts.display()
        ))
    }
}

/// Runs `cargo xtask fuzz ...`; the error is the exit code (2 for a command line or a
/// setup it cannot use, 1 for a target that failed) and the message to print.
pub fn main(args: &[String]) -> Result<(), (u8, String)> {
    let usage = |m: String| (2, m);
    if args.iter().any(|a| a == "-h" || a == "--help") {
        println!("{HELP}");
        return Ok(());
    }
    let args = parse(args).map_err(usage)?;
    let root = root();
    let known = targets(&root);
    if args.list {
        println!("{}", known.join("\n"));
        return Ok(());
    }
    let chosen = match &args.target {
        Some(t) if known.contains(t) => vec![t.clone()],
        Some(t) => {
            return Err(usage(format!(
                "unknown fuzz target `{t}`; the targets are: {}",
                known.join(", ")
            )));
        }
        None => known,
    };
    check_tools().map_err(usage)?;
    for target in &chosen {
        run_one(&root, target, args.seconds).map_err(|m| (1, m))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn args(list: &[&str]) -> Vec<String> {
        list.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn reads_a_target_and_seconds() {
        let parsed = parse(&args(&["golden", "--seconds", "600"])).unwrap();
        assert_eq!(parsed.target.as_deref(), Some("golden"));
        assert_eq!(parsed.seconds, 600);
        assert_eq!(parse(&args(&[])).unwrap().seconds, DEFAULT_SECONDS);
    }

    #[test]
    fn refuses_what_it_cannot_read() {
        assert!(
            parse(&args(&["--seconds", "0"]))
                .unwrap_err()
                .contains("positive")
        );
        assert!(parse(&args(&["--seconds"])).unwrap_err().contains("needs"));
        assert!(
            parse(&args(&["--jobs", "2"]))
                .unwrap_err()
                .contains("--jobs")
        );
        assert!(parse(&args(&["a", "b"])).unwrap_err().contains("`b`"));
    }

    #[test]
    fn finds_every_target_in_the_fuzz_folder() {
        let found = targets(&root());
        for name in ["highway_config", "golden", "checkpoint", "taxi_step"] {
            assert!(found.iter().any(|t| t == name), "{name} not in {found:?}");
        }
    }
}
