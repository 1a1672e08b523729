//! What every experiment writes: the run folder, atomic files, JSON lines, checks and the summary.

use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use rl_io::AtomicFile;
use serde::{Deserialize, Serialize};
use serde_json::Value;

use crate::narrate::{Narrator, say};

pub use rl_io::with_suffix;

/// Writes `contents` to `path` atomically (see [`rl_io::write_atomic`]): an interrupted run
/// never leaves a half-written file.
pub fn write_atomic(path: &Path, contents: &[u8]) -> Result<()> {
    Ok(rl_io::write_atomic(path, contents)?)
}

/// `value` as pretty JSON with a last newline.
fn pretty_json(value: &impl Serialize) -> Result<String> {
    let mut text = serde_json::to_string_pretty(value).context("serialising JSON")?;
    text.push('\n');
    Ok(text)
}

/// The end of a run that tables its metrics: `table` into `<out>/table.md` and told,
/// the summary of `metrics` against `expected` (wall time since `started`) into
/// `<out>/summary.json`, its checks told.
pub fn conclude<M: Serialize>(
    out: &Path,
    experiment: &str,
    expected: &Expected,
    metrics: M,
    table: &str,
    started: std::time::Instant,
    narrator: &dyn Narrator,
) -> Result<Summary<M>> {
    write_atomic(&out.join("table.md"), table.as_bytes())?;
    say!(narrator, "\n{table}");
    let summary = Summary::new(
        experiment,
        expected,
        metrics,
        started.elapsed().as_secs_f64(),
    )?;
    write_json(&out.join("summary.json"), &summary)?;
    summary.say_checks(narrator);
    say!(narrator, "results in {}", out.display());
    Ok(summary)
}

/// Writes `value` as pretty JSON, atomically.
pub fn write_json(path: &Path, value: &impl Serialize) -> Result<()> {
    write_atomic(path, pretty_json(value)?.as_bytes())
}

/// Writes `value` as pretty JSON sealed with its checksum ([`rl_io::seal_json`], over the
/// whole text, its last newline too): for a file that is read back (a trainer
/// checkpoint's state, the env config beside a saved agent).
pub fn write_sealed_json(path: &Path, value: &impl Serialize) -> Result<()> {
    write_atomic(path, rl_io::seal_json(&pretty_json(value)?).as_bytes())
}

/// The text of a file written by [`write_sealed_json`], its checksum verified and taken
/// out ([`rl_io::open_json`]; a file written before checksums loads with a warning).
pub fn read_sealed_json(path: &Path) -> Result<String> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    Ok(rl_io::open_json(path, text)?.text)
}

/// A JSON-lines file written through a temporary name and moved into place on `finish`.
#[derive(Debug)]
pub struct JsonLines {
    path: PathBuf,
    out: AtomicFile,
}

impl JsonLines {
    /// Starts writing `path`.
    pub fn create(path: &Path) -> Result<Self> {
        Ok(JsonLines {
            path: path.to_owned(),
            out: AtomicFile::create(path)?,
        })
    }

    /// Appends one record.
    pub fn write(&mut self, record: &impl Serialize) -> Result<()> {
        serde_json::to_writer(&mut self.out, record).context("serialising a metrics record")?;
        self.out
            .write_all(b"\n")
            .with_context(|| format!("writing {}", self.path.display()))
    }

    /// Syncs the file and moves it into place.
    pub fn finish(self) -> Result<()> {
        Ok(self.out.commit()?)
    }
}

/// One threshold of `data/expected/<experiment>.json`.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Threshold {
    /// A dotted path into the summary's `metrics` (array elements by index).
    pub metric: String,
    /// The value must be at least this.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min: Option<f64>,
    /// The value must be at most this.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max: Option<f64>,
    /// Why the bound is what it is.
    pub reason: String,
}

/// The thresholds an experiment is checked against.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Expected {
    /// The experiment the file is for.
    pub experiment: String,
    /// Where the figures compared against come from.
    #[serde(default)]
    pub source: String,
    /// The checks.
    pub checks: Vec<Threshold>,
}

impl Expected {
    /// Parses an expected-thresholds document and checks it is for `experiment`.
    pub fn parse(text: &str, experiment: &str) -> Result<Self> {
        let expected: Expected =
            serde_json::from_str(text).context("parsing the expected thresholds")?;
        if expected.experiment != experiment {
            bail!(
                "the expected thresholds are for `{}`, not `{experiment}`",
                expected.experiment
            );
        }
        for t in &expected.checks {
            if t.min.is_none() && t.max.is_none() {
                bail!("threshold `{}` has neither `min` nor `max`", t.metric);
            }
        }
        Ok(expected)
    }

    /// Evaluates every threshold against `metrics`. A metric that is missing or not a number fails its check.
    pub fn evaluate(&self, metrics: &Value) -> Vec<Check> {
        self.checks.iter().map(|t| t.evaluate(metrics)).collect()
    }
}

impl Threshold {
    fn evaluate(&self, metrics: &Value) -> Check {
        let value = lookup(metrics, &self.metric).and_then(Value::as_f64);
        let ok = value
            .is_some_and(|v| self.min.is_none_or(|m| v >= m) && self.max.is_none_or(|m| v <= m));
        let threshold = match (self.min, self.max) {
            (Some(lo), Some(hi)) => format!("in [{lo}, {hi}]"),
            (Some(lo), None) => format!(">= {lo}"),
            (None, Some(hi)) => format!("<= {hi}"),
            (None, None) => unreachable!("checked when parsed"),
        };
        Check {
            name: self.metric.clone(),
            value,
            threshold,
            ok,
            reason: self.reason.clone(),
        }
    }
}

/// Follows a dotted path (`a.b.3.c`) into a JSON value.
pub fn lookup<'a>(value: &'a Value, path: &str) -> Option<&'a Value> {
    path.split('.').try_fold(value, |v, key| match v {
        Value::Object(map) => map.get(key),
        Value::Array(items) => key.parse::<usize>().ok().and_then(|i| items.get(i)),
        _ => None,
    })
}

/// Whether a summary's key holds a time or a rate measured on the clock (`wall_seconds`,
/// `train_seconds`, `train_steps_per_second`, `ms_per_decision`, ...): the figures that
/// differ between two runs of the same seed.
pub fn is_timing(key: &str) -> bool {
    key == "seconds"
        || key.ends_with("_seconds")
        || key.ends_with("_per_second")
        || key.starts_with("ms_per_")
}

/// `value` without its timings ([`is_timing`]), at every depth: what two runs of the same
/// seed give alike, on any machine.
pub fn without_timings(value: &Value) -> Value {
    match value {
        Value::Object(map) => Value::Object(
            map.iter()
                .filter(|(key, _)| !is_timing(key))
                .map(|(key, member)| (key.clone(), without_timings(member)))
                .collect(),
        ),
        Value::Array(items) => Value::Array(items.iter().map(without_timings).collect()),
        other => other.clone(),
    }
}

/// The dotted paths where `a` and `b` differ (a member missing on one side, another
/// value, another length of array), in order.
pub fn differences(a: &Value, b: &Value) -> Vec<String> {
    fn walk(a: &Value, b: &Value, path: &str, out: &mut Vec<String>) {
        let join = |key: &str| {
            if path.is_empty() {
                key.to_string()
            } else {
                format!("{path}.{key}")
            }
        };
        match (a, b) {
            (Value::Object(x), Value::Object(y)) => {
                for (key, member) in x {
                    match y.get(key) {
                        Some(other) => walk(member, other, &join(key), out),
                        None => out.push(join(key)),
                    }
                }
                out.extend(
                    y.keys()
                        .filter(|key| !x.contains_key(*key))
                        .map(|key| join(key)),
                );
            }
            (Value::Array(x), Value::Array(y)) if x.len() == y.len() => {
                for (i, (p, q)) in x.iter().zip(y).enumerate() {
                    walk(p, q, &join(&i.to_string()), out);
                }
            }
            _ if a == b => {}
            _ => out.push(path.to_string()),
        }
    }
    let mut out = Vec::new();
    walk(a, b, "", &mut out);
    out
}

/// Every dotted path [`lookup`] follows into `value` to a member of an object, outermost
/// first: objects are entered, arrays and scalars end a path (their elements' indices
/// depend on the run, not on the metrics' type).
pub fn paths(value: &Value) -> Vec<String> {
    fn walk(value: &Value, prefix: &str, out: &mut Vec<String>) {
        if let Value::Object(map) = value {
            for (key, member) in map {
                let path = if prefix.is_empty() {
                    key.clone()
                } else {
                    format!("{prefix}.{key}")
                };
                out.push(path.clone());
                walk(member, &path, out);
            }
        }
    }
    let mut out = Vec::new();
    walk(value, "", &mut out);
    out
}

/// The outcome of one threshold.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Check {
    /// The metric checked.
    pub name: String,
    /// Its value (`null` when missing).
    pub value: Option<f64>,
    /// The bound, readable: `<= 0`, `>= 0.6`, `in [12, 14]`.
    pub threshold: String,
    /// Whether it held.
    pub ok: bool,
    /// Why the bound is what it is.
    pub reason: String,
}

/// `summary.json` of a run: its checks and its typed metrics.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Summary<M = Value> {
    /// The experiment's name.
    pub experiment: String,
    /// Whether every check held.
    pub passed: bool,
    /// Every check.
    pub checks: Vec<Check>,
    /// Wall time of the whole run.
    pub wall_seconds: f64,
    /// The measured figures.
    pub metrics: M,
}

impl<M: Serialize> Summary<M> {
    /// Builds the summary of a run from its metrics and thresholds; the thresholds address
    /// the metrics by their serialised paths.
    pub fn new(
        experiment: &str,
        expected: &Expected,
        metrics: M,
        wall_seconds: f64,
    ) -> Result<Self> {
        let value = serde_json::to_value(&metrics).context("serialising the metrics")?;
        let checks = expected.evaluate(&value);
        Ok(Summary {
            experiment: experiment.into(),
            passed: checks.iter().all(|c| c.ok),
            checks,
            wall_seconds,
            metrics,
        })
    }

    /// The same summary with its metrics as JSON, for reports over experiments of every kind.
    pub fn to_value(&self) -> Result<Summary<Value>> {
        Ok(Summary {
            experiment: self.experiment.clone(),
            passed: self.passed,
            checks: self.checks.clone(),
            wall_seconds: self.wall_seconds,
            metrics: serde_json::to_value(&self.metrics).context("serialising the metrics")?,
        })
    }
}

impl<M: Clone> Summary<M> {
    /// One summary of several runs: passed when all passed, every check named
    /// `<run>.<check>`, and the metrics keyed by run.
    pub fn combine(
        experiment: &str,
        parts: &[(&str, Summary<M>)],
        wall_seconds: f64,
    ) -> Summary<BTreeMap<String, M>> {
        Summary {
            experiment: experiment.into(),
            passed: parts.iter().all(|(_, s)| s.passed),
            checks: parts
                .iter()
                .flat_map(|(name, s)| {
                    s.checks.iter().map(move |c| Check {
                        name: format!("{name}.{}", c.name),
                        ..c.clone()
                    })
                })
                .collect(),
            wall_seconds,
            metrics: parts
                .iter()
                .map(|(name, s)| (name.to_string(), s.metrics.clone()))
                .collect(),
        }
    }
}

impl<M> Summary<M> {
    /// Tells the checks as a table.
    pub fn say_checks(&self, narrator: &dyn Narrator) {
        say!(
            narrator,
            "\nchecks against data/expected/{}.json:",
            self.experiment
        );
        for c in &self.checks {
            let value = c.value.map_or("missing".to_string(), |v| format!("{v:.4}"));
            say!(
                narrator,
                "  [{}] {:<44} {:>12}  {}",
                if c.ok { " ok " } else { "FAIL" },
                c.name,
                value,
                c.threshold
            );
        }
        say!(
            narrator,
            "{}: {} of {} checks held",
            if self.passed { "PASSED" } else { "FAILED" },
            self.checks.iter().filter(|c| c.ok).count(),
            self.checks.len()
        );
    }
}

/// Creates the run folder (and its parents) and locks it for this run: the lock lasts while
/// the returned guard lives, or until the process ends however it ends. A folder another
/// run is writing in is refused, naming that run, instead of interleaving both runs' files.
pub fn create_run_dir(dir: &Path) -> Result<rl_io::DirLock> {
    std::fs::create_dir_all(dir)
        .with_context(|| format!("creating the run folder {}", dir.display()))?;
    lock_out_dir(dir, "--out")
}

/// Locks a folder this process writes into (see [`create_run_dir`]); `option` is the
/// command-line option that chose the folder, for the refusal's advice.
pub fn lock_out_dir(dir: &Path, option: &str) -> Result<rl_io::DirLock> {
    match rl_io::lock_dir(dir) {
        Ok(lock) => Ok(lock),
        Err(rl_io::LockError::Busy { dir, pid }) => bail!(
            "another run{} is writing in {}; wait for it to finish or choose another {option}",
            pid.map(|p| format!(" (pid {p})")).unwrap_or_default(),
            dir.display()
        ),
        Err(rl_io::LockError::File(e)) => Err(e.into()),
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn timings_are_dropped_at_every_depth_and_differences_are_named() {
        let run = serde_json::json!({
            "wall_seconds": 3.5,
            "metrics": {"train_seconds": 1.0, "train_steps_per_second": 9.0,
                        "rounds": [{"seconds": 2.0, "loss": 0.5}], "ms_per_decision": 4.0,
                        "eval": {"mean_return": 25.0}, "seeds": [0, 1]}
        });
        let kept = without_timings(&run);
        assert_eq!(
            kept,
            serde_json::json!({"metrics": {"rounds": [{"loss": 0.5}],
                               "eval": {"mean_return": 25.0}, "seeds": [0, 1]}})
        );
        let mut other = kept.clone();
        other["metrics"]["eval"]["mean_return"] = serde_json::json!(25.000000000000004);
        other["metrics"]["seeds"] = serde_json::json!([0]);
        other["metrics"]["extra"] = serde_json::json!(1);
        assert_eq!(
            differences(&kept, &other),
            ["metrics.eval.mean_return", "metrics.seeds", "metrics.extra"]
        );
        assert!(differences(&kept, &kept).is_empty());
    }
    use super::*;
    use serde_json::json;

    #[test]
    fn thresholds_check_bounds_and_missing_metrics() {
        let expected = Expected::parse(
            r#"{"experiment":"toy","checks":[
                {"metric":"a.b","max":0,"reason":"r"},
                {"metric":"c.1","min":2,"max":3,"reason":"r"},
                {"metric":"missing","min":1,"reason":"r"}]}"#,
            "toy",
        )
        .unwrap();
        let checks = expected.evaluate(&json!({"a": {"b": 0.0}, "c": [0, 3.5]}));
        assert!(checks[0].ok);
        assert!(!checks[1].ok && checks[1].threshold == "in [2, 3]");
        assert!(!checks[2].ok && checks[2].value.is_none());
    }

    #[test]
    fn paths_are_every_member_lookup_reaches_and_stop_at_arrays() {
        let value = json!({"a": {"b": 0.0, "c": [{"d": 1}]}, "e": 2});
        let paths = paths(&value);
        assert_eq!(paths, ["a", "a.b", "a.c", "e"]);
        for path in &paths {
            assert!(lookup(&value, path).is_some(), "{path}");
        }
    }

    #[test]
    fn expected_files_must_match_their_experiment_and_have_a_bound() {
        let err = Expected::parse(r#"{"experiment":"a","checks":[]}"#, "b").unwrap_err();
        assert!(err.to_string().contains("not `b`"));
        let err = Expected::parse(
            r#"{"experiment":"a","checks":[{"metric":"x","reason":"r"}]}"#,
            "a",
        )
        .unwrap_err();
        assert!(err.to_string().contains("neither"));
        let err = Expected::parse(r#"{"experiment":"a","checks":[],"extra":1}"#, "a").unwrap_err();
        assert!(format!("{err:#}").contains("unknown field"));
    }

    #[test]
    fn atomic_writes_leave_no_temporary_file() {
        let dir = std::env::temp_dir().join(format!("experiments-report-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let _lock = create_run_dir(&dir).unwrap();
        let path = dir.join("x.json");
        write_json(&path, &json!({"k": 1})).unwrap();
        assert_eq!(
            std::fs::read_to_string(&path).unwrap(),
            "{\n  \"k\": 1\n}\n"
        );
        assert!(!dir.join("x.json.tmp").exists());
        let mut lines = JsonLines::create(&dir.join("m.jsonl")).unwrap();
        lines.write(&json!({"e": 1})).unwrap();
        lines.write(&json!({"e": 2})).unwrap();
        lines.finish().unwrap();
        assert_eq!(
            std::fs::read_to_string(dir.join("m.jsonl")).unwrap(),
            "{\"e\":1}\n{\"e\":2}\n"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_summary_checks_its_typed_metrics_by_their_serialised_paths() {
        #[derive(Debug, Clone, Serialize)]
        struct Toy {
            eval: Inner,
        }
        #[derive(Debug, Clone, Serialize)]
        struct Inner {
            crash_rate: f64,
        }
        let expected = Expected::parse(
            r#"{"experiment":"toy","checks":[{"metric":"eval.crash_rate","max":0.1,"reason":"r"}]}"#,
            "toy",
        )
        .unwrap();
        let ok = Summary::new(
            "toy",
            &expected,
            Toy {
                eval: Inner { crash_rate: 0.05 },
            },
            1.0,
        )
        .unwrap();
        let bad = Summary::new(
            "toy",
            &expected,
            Toy {
                eval: Inner { crash_rate: 0.5 },
            },
            1.0,
        )
        .unwrap();
        assert!(ok.passed && !bad.passed);
        let both = Summary::combine("toys", &[("a", ok), ("b", bad)], 2.0);
        assert!(!both.passed);
        assert_eq!(both.checks[1].name, "b.eval.crash_rate");
        assert_eq!(
            both.to_value().unwrap().metrics["a"]["eval"]["crash_rate"],
            0.05
        );
    }
}
