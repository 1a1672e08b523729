//! `train_highway` and `line_chart`: the runner's training of one seed of a highway run,
//! and its figures, called from Python (`rl_driving.train`, `rl_driving.sweep`); and what
//! Python reads of the runner instead of repeating it: the runs (`experiments()`) and the
//! paths of a run's metrics (`highway_metric_paths`).
//!
//! The training is `runner::highway::run_plan` of one seed's plan, exactly what
//! `cargo xtask reproduce <run> --seed S --seeds 1` runs: the same presets, files and
//! numbers. It runs on threads of its own with the GIL released; the watcher takes the
//! GIL only to call `on_report` at each checkpoint. The calling thread, the one Python
//! delivers signals to, waits and looks for a pending Ctrl-C every 50 ms; the training
//! stops at its next episode end after one.

use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::time::Duration;

use pyo3::exceptions::{PyOSError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use runner::highway::{self, HighwayOptions, metrics::HighwayMetrics};
use runner::narrate::Silent;
use runner::overrides;
use runner::plot::{Series, line_chart as draw_line_chart};
use runner::train::{EpisodeEnd, EpisodeRecord, TrainObserver};

/// What the watcher has heard since its last report.
#[derive(Debug, Default)]
struct Heard {
    /// Episodes finished in all.
    episodes: u64,
    /// The episodes since the last report: how many, the sum of their returns, and how
    /// many crashed.
    recent: u64,
    return_sum: f64,
    crashes: u64,
    /// The latest validation score since the last report (mean greedy return).
    validation: Option<f64>,
}

/// Calls `on_report` from the training thread and keeps the first Python error it raised
/// (or a pending KeyboardInterrupt), which stops the training and is raised again.
struct Reporter {
    on_report: Option<Py<PyAny>>,
    /// Report after each validation too (runs without checkpoints).
    on_validation: bool,
    heard: Mutex<Heard>,
    error: Mutex<Option<PyErr>>,
    /// Set once the calling thread saw a Ctrl-C (its KeyboardInterrupt is in `error`).
    interrupted: AtomicBool,
}

/// The error that stops the training after a Python exception; the exception itself is
/// kept in [`Reporter::error`].
#[derive(Debug)]
struct PythonRaised;

impl std::fmt::Display for PythonRaised {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("stopped by a Python exception")
    }
}

impl std::error::Error for PythonRaised {}

impl Reporter {
    fn heard(&self) -> std::sync::MutexGuard<'_, Heard> {
        self.heard.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Stops the training once the calling thread has seen a Ctrl-C.
    fn unless_interrupted(&self) -> anyhow::Result<()> {
        if self.interrupted.load(Ordering::Relaxed) {
            return Err(PythonRaised.into());
        }
        Ok(())
    }

    fn keep(&self, err: PyErr) -> anyhow::Error {
        let mut slot = self.error.lock().unwrap_or_else(|e| e.into_inner());
        slot.get_or_insert(err);
        PythonRaised.into()
    }

    /// Calls `on_report` with what was heard since the last report.
    fn report(&self, step: u64, checkpoint: Option<&Path>) -> anyhow::Result<()> {
        let Some(callback) = &self.on_report else {
            return Ok(());
        };
        let (episodes, n, return_sum, crashes, validation) = {
            let mut heard = self.heard();
            (
                heard.episodes,
                std::mem::take(&mut heard.recent),
                std::mem::take(&mut heard.return_sum),
                std::mem::take(&mut heard.crashes),
                heard.validation.take(),
            )
        };
        Python::attach(|py| {
            let report = PyDict::new(py);
            report.set_item("step", step)?;
            report.set_item("episodes", episodes)?;
            report.set_item(
                "episode_return_mean",
                (n > 0).then(|| return_sum / n as f64),
            )?;
            report.set_item(
                "episode_crash_rate",
                (n > 0).then(|| crashes as f64 / n as f64),
            )?;
            report.set_item("validation_return", validation)?;
            report.set_item("checkpoint", checkpoint.map(Path::to_path_buf))?;
            callback.call1(py, (report,)).map(drop)
        })
        .map_err(|e| self.keep(e))
    }
}

impl TrainObserver for &Reporter {
    fn resumed(&mut self, _seed: u64, _step: u64, episodes: &[EpisodeRecord]) {
        self.heard().episodes = episodes.len() as u64;
    }

    fn episode(&mut self, end: &EpisodeEnd<'_>) -> anyhow::Result<()> {
        {
            let mut heard = self.heard();
            heard.episodes += 1;
            heard.recent += 1;
            heard.return_sum += end.record.ret;
            heard.crashes += u64::from(end.record.crashed);
        }
        self.unless_interrupted()
    }

    fn validated(&mut self, _seed: u64, step: u64, score: f64) -> anyhow::Result<()> {
        self.heard().validation = Some(score);
        if self.on_validation {
            self.report(step, None)?;
        }
        // An imitation round plays no training episodes: look for a Ctrl-C here too.
        self.unless_interrupted()
    }

    fn checkpoint(&mut self, _seed: u64, step: u64, dir: &Path) -> anyhow::Result<()> {
        self.report(step, Some(dir))
    }
}

/// An error of the runner as a Python exception: `OSError` for a file that could not be
/// read or written, `RuntimeError` for the rest (another run writing in the folder, a
/// checkpoint of another run).
fn run_error(e: anyhow::Error) -> PyErr {
    let message = format!("{e:#}");
    if e.chain().any(|c| c.is::<std::io::Error>()) {
        PyOSError::new_err(message)
    } else {
        PyRuntimeError::new_err(message)
    }
}

/// The names of the highway runs `train_highway` trains, in the run table's order: the
/// runner's one list of them.
#[pyfunction]
#[pyo3(name = "experiments")]
pub fn run_names() -> Vec<&'static str> {
    highway::runs::all_runs().iter().map(|r| r.name).collect()
}

/// The paths of a highway run's `metrics` in `summary.json`, dotted as `data/expected/`
/// addresses them (`eval.mean_return`); arrays end a path.
#[pyfunction]
pub fn highway_metric_paths() -> Vec<String> {
    HighwayMetrics::paths()
}

/// One seed of the highway run `experiment` into `out`; returns `summary.json`'s text.
/// `set_json` and `env_set_json` are each the JSON text of an object, the changes to the
/// agent's preset (`--set`) and to the env config (`--env-set`). With `dry_run`, only
/// checks the options as the run would and returns an empty string.
#[pyfunction]
#[pyo3(signature = (experiment, out, seed, steps=None, set_json="{}", env_set_json="{}",
                    resume=false, checkpoint_every=highway::DEFAULT_CHECKPOINT_EVERY, eval_episodes=None,
                    threads=1, on_report=None, dry_run=false))]
#[allow(clippy::too_many_arguments)]
pub fn train_highway(
    py: Python<'_>,
    experiment: &str,
    out: PathBuf,
    seed: i128,
    steps: Option<u64>,
    set_json: &str,
    env_set_json: &str,
    resume: bool,
    checkpoint_every: u64,
    eval_episodes: Option<usize>,
    threads: usize,
    on_report: Option<Py<PyAny>>,
    dry_run: bool,
) -> PyResult<String> {
    let Some(run) = highway::runs::by_name(experiment) else {
        return Err(PyValueError::new_err(format!(
            "unknown experiment `{experiment}`; the known ones are: {}",
            run_names().join(", ")
        )));
    };
    let seed = crate::seed(Some(seed))?.unwrap_or_default();
    let value_error = |e: anyhow::Error| PyValueError::new_err(format!("{e:#}"));
    let overrides = overrides::items_from_json("set", set_json).map_err(value_error)?;
    let env_overrides = overrides::items_from_json("env_set", env_set_json).map_err(value_error)?;
    let args = HighwayOptions {
        seed,
        seeds: 1,
        steps,
        eval_episodes,
        overrides,
        env_overrides,
        checkpoint_every,
        resume,
        threads: Some(threads),
        ..HighwayOptions::new(out)
    };
    // Resolved and checked once: the run executes this plan.
    let plan = highway::HighwayPlan::new(&run, &args).map_err(value_error)?;
    if dry_run {
        return Ok(String::new());
    }
    let reporter = Reporter {
        on_report,
        on_validation: checkpoint_every == 0,
        heard: Mutex::default(),
        error: Mutex::default(),
        interrupted: AtomicBool::new(false),
    };
    let result = std::thread::scope(|scope| {
        let (done, finished) = mpsc::channel();
        let (plan, reporter) = (&plan, &reporter);
        scope.spawn(move || {
            let _ = done.send(highway::run_plan(plan, reporter, &Silent));
        });
        let mut finished = finished;
        loop {
            // The receiver goes into the GIL-free wait and comes back (it is Send, not Sync).
            let (waited, receiver) = py.detach(move || {
                let waited = finished.recv_timeout(Duration::from_millis(50));
                (waited, finished)
            });
            finished = receiver;
            match waited {
                Ok(result) => return result,
                Err(mpsc::RecvTimeoutError::Timeout) => {
                    if let Err(e) = py.check_signals() {
                        reporter.keep(e);
                        reporter.interrupted.store(true, Ordering::Relaxed);
                    }
                }
                // The training thread panicked; the scope raises its panic.
                Err(mpsc::RecvTimeoutError::Disconnected) => {
                    return Err(anyhow::anyhow!("the training thread panicked"));
                }
            }
        }
    });
    if let Some(err) = reporter
        .error
        .into_inner()
        .unwrap_or_else(|e| e.into_inner())
    {
        return Err(err);
    }
    let summary = result.map_err(run_error)?;
    serde_json::to_string(&summary).map_err(|e| PyRuntimeError::new_err(e.to_string()))
}

/// One line of a chart from Python: its name, its points, and its band (empty, or one
/// `(x, low, high)` per point).
type Line = (String, Vec<(f64, f64)>, Vec<(f64, f64, f64)>);

/// Draws lines (each `(name, points, band)`, `band` empty or one `(x, low, high)` per
/// point) into an SVG file, as the runner draws its figures.
#[pyfunction]
pub fn line_chart(
    path: PathBuf,
    title: &str,
    x_label: &str,
    y_label: &str,
    lines: Vec<Line>,
) -> PyResult<()> {
    let series: Vec<Series> = lines
        .into_iter()
        .enumerate()
        .map(|(colour, (name, points, band))| {
            let mut line = Series::line(name, points, colour);
            line.band = band;
            line
        })
        .collect();
    draw_line_chart(&path, title, x_label, y_label, &series).map_err(run_error)
}
