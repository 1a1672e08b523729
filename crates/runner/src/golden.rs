//! `golden FILE...`: one replay for every golden file, whatever environment it records.
//!
//! Each file is recognised by its content and handed to its environment's own
//! replay; the result is one line per file and a closing `N passed, M failed`.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use serde_json::Value;

use crate::narrate::{Narrator, say};
use crate::report::write_json;

/// The environments whose golden files can be replayed.
const KINDS: &[&str] = &[
    "taxi table",
    "cartpole traces",
    "highway scene",
    "road network",
    "scenario scene",
    "regulation",
    "idm",
    "intersection episode",
];

/// The replay of one file.
#[derive(Debug)]
pub struct FileOutcome {
    /// The file replayed.
    pub path: PathBuf,
    /// Which environment it records.
    pub kind: &'static str,
    /// Values compared.
    pub checked: usize,
    /// The first divergence, formatted; `None` when everything matched.
    pub divergence: Option<String>,
    /// What the Rust environment produced, in the input's shape.
    pub emitted: Value,
}

/// Replays one golden document: (kind, values compared, first divergence, emitted document).
pub fn replay_document(doc: &Value) -> Result<(&'static str, usize, Option<String>, Value)> {
    // Each env crate has its own `golden` module with the same two functions.
    macro_rules! replay_with {
        ($module:path, $kind:expr) => {{
            use $module as golden;
            if golden::recognises(doc) {
                let r = golden::replay(doc)?;
                return Ok((
                    $kind,
                    r.checked,
                    r.divergence.map(|d| d.to_string()),
                    r.emitted,
                ));
            }
        }};
    }
    replay_with!(env_taxi::golden, "taxi table");
    replay_with!(env_cartpole::golden, "cartpole traces");
    replay_with!(env_highway::golden, "highway scene");
    replay_with!(env_highway::network_golden, "road network");
    replay_with!(env_highway::scenarios::golden, "scenario scene");
    replay_with!(env_highway::scenarios::regulation_golden, "regulation");
    replay_with!(
        env_highway::scenarios::intersection_golden,
        "intersection episode"
    );
    if env_highway::scenarios::intersection::recognises_idm(doc) {
        let r = env_highway::scenarios::intersection::replay_idm(doc)?;
        return Ok((
            "idm",
            r.checked,
            r.divergence.map(|d| d.to_string()),
            r.emitted,
        ));
    }
    bail!(
        "not a golden file of a known kind (known: {})",
        KINDS.join(", ")
    )
}

/// Reads and replays one file.
pub fn replay_file(path: &Path) -> Result<FileOutcome> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let doc: Value =
        serde_json::from_str(&text).with_context(|| format!("{} is not JSON", path.display()))?;
    let (kind, checked, divergence, emitted) =
        replay_document(&doc).with_context(|| format!("replaying {}", path.display()))?;
    Ok(FileOutcome {
        path: path.to_owned(),
        kind,
        checked,
        divergence,
        emitted,
    })
}

/// Replays every file, tells one line each and the tally; writes the emitted
/// documents into `emit` when given. Returns the number of failures (a file that
/// cannot be read or recognised counts as failed).
pub fn run(files: &[PathBuf], emit: Option<&Path>, narrator: &dyn Narrator) -> Result<usize> {
    if files.is_empty() {
        bail!("no golden files given: pass one or more paths, e.g. data/golden/*.json");
    }
    let _lock = match emit {
        Some(dir) => {
            std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
            Some(crate::report::lock_out_dir(dir, "--emit")?)
        }
        None => None,
    };
    let (mut passed, mut failed) = (0, 0);
    for path in files {
        match replay_file(path) {
            Ok(outcome) => {
                match &outcome.divergence {
                    None => {
                        passed += 1;
                        say!(
                            narrator,
                            "ok     {} ({}, {} values)",
                            path.display(),
                            outcome.kind,
                            outcome.checked
                        );
                    }
                    Some(d) => {
                        failed += 1;
                        say!(
                            narrator,
                            "FAILED {} ({}): {d}",
                            path.display(),
                            outcome.kind
                        );
                    }
                }
                if let Some(dir) = emit {
                    let name = path
                        .file_name()
                        .context("a golden path without a file name")?;
                    write_json(&dir.join(name), &outcome.emitted)?;
                }
            }
            Err(err) => {
                failed += 1;
                say!(narrator, "FAILED {}: {err:#}", path.display());
            }
        }
    }
    say!(narrator, "{passed} passed, {failed} failed");
    Ok(failed)
}
