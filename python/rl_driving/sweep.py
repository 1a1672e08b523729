r"""``python -m rl_driving.sweep``: settings x seeds of a highway experiment, on Ray Tune.

Each (setting, seed) is one Tune trial on one CPU, which runs :func:`rl_driving.train` (the
Rust trainer, the GIL released) and reports to Tune at every checkpoint the trainer writes,
with that checkpoint. A trial that is restarted (``max_failures``, or the sweep brought back
with ``restore``) copies its last Tune checkpoint back into its run folder and resumes,
which ends with exactly the result of an uninterrupted trial. At the end the sweep writes,
in its folder:

- ``table.md``: one row per setting over its seeds (mean return and its standard error,
  crash rate, speed), and each setting against the first (Welch's t-test and a bootstrap
  interval on the difference of mean returns and of crash rates);
- ``curves.svg``: the training curves, mean over seeds with a band of one standard deviation;
- ``results.json``: every trial's numbers, the per-setting rows, the comparisons, timings.

Ray runs locally unless ``address`` is given, on the loopback address only, without its
dashboard and with usage statistics off. On a cluster (``ray start --head``, then
``ray start --address=HEAD:6379`` on every other node, or a KubeRay ``RayCluster``),
``address`` names it and ``storage_path`` must be a folder (or ``s3://``/``gs://`` URI) that
every node reaches.

Example::

    python -m rl_driving.sweep highway-dqn --grid 'set.double_q=[false, true]' \\
        --seeds 20 --steps 20000 --out results/sweeps/dqn-vs-ddqn-20k
"""

from __future__ import annotations

import argparse
import itertools
import json
import math
import os
import shutil
import sys
import tempfile
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from rl_driving import _native
from rl_driving.training import EXPERIMENTS, check_options, train

# What a sweep folder records of the sweep, so that `restore` needs only the folder.
SPEC_FILE = "sweep.json"
# Tune's experiment folder under the storage path, when the sweep folder is the storage.
LOCAL_EXPERIMENT = "tune"
# The metrics of a finished trial that depend on nothing but the run (not on timing).
RESULT_KEYS = (
    "eval_return",
    "eval_return_std",
    "eval_crash_rate",
    "eval_speed",
    "default_reward_return",
    "shielded_crash_rate",
    "other_traffic_return",
    "train_episodes",
    "curve",
)
# Bootstrap resamples for the interval on a difference of means, and their generator's seed.
BOOTSTRAP_RESAMPLES = 10_000
BOOTSTRAP_SEED = 0


@dataclass(frozen=True)
class Setting:
    """One setting of a sweep: changes to the experiment's agent preset and env config."""

    set: Mapping[str, Any] = field(default_factory=dict)
    env_set: Mapping[str, Any] = field(default_factory=dict)

    @property
    def label(self) -> str:
        """``key=value`` of every change (env keys as ``env.key``), or ``preset``."""
        parts = [f"{k}={json.dumps(v)}" for k, v in self.set.items()]
        parts += [f"env.{k}={json.dumps(v)}" for k, v in self.env_set.items()]
        return ", ".join(parts) or "preset"

    def to_json(self) -> dict[str, Any]:
        """The setting as a JSON object (``{"set": ..., "env_set": ...}``)."""
        return {"set": dict(self.set), "env_set": dict(self.env_set)}

    @staticmethod
    def from_json(value: Any) -> Setting:
        """A setting from ``{"set": {...}, "env_set": {...}}`` (either key optional)."""
        if not isinstance(value, Mapping) or not set(value) <= {"set", "env_set"}:
            raise ValueError(f'a setting is {{"set": {{...}}, "env_set": {{...}}}}, got {value!r}')
        for key in ("set", "env_set"):
            if not isinstance(value.get(key, {}), Mapping):
                raise ValueError(f"a setting's {key!r} must be a dict, got {value[key]!r}")
        return Setting(dict(value.get("set", {})), dict(value.get("env_set", {})))


def grid(axes: Mapping[str, Sequence[Any]]) -> list[Setting]:
    """Every combination of the values of ``axes``.

    Each key is ``set.<key>`` (the agent's preset) or ``env.<key>`` (the env config), e.g.
    ``grid({"set.double_q": [False, True], "env.lanes_count": [3, 4]})``: four settings.
    """
    names = list(axes)
    for name in names:
        kind, _, key = name.partition(".")
        if kind not in ("set", "env") or not key:
            raise ValueError(f"grid key {name!r}: expected set.<key> or env.<key>")
        values = axes[name]
        if isinstance(values, str | bytes) or not isinstance(values, Sequence) or not values:
            raise ValueError(f"grid key {name!r}: expected a non-empty list of values")
    settings = []
    for combo in itertools.product(*(axes[n] for n in names)):
        agent = {n[4:]: v for n, v in zip(names, combo, strict=True) if n.startswith("set.")}
        env = {n[4:]: v for n, v in zip(names, combo, strict=True) if n.startswith("env.")}
        settings.append(Setting(agent, env))
    return settings


@dataclass(frozen=True)
class SweepSpec:
    """What a sweep runs: the experiment, its settings, seeds and run options."""

    experiment: str
    settings: tuple[Setting, ...]
    seeds: tuple[int, ...]
    steps: int | None = None
    eval_episodes: int | None = None
    checkpoint_every: int = 10_000

    def __post_init__(self) -> None:
        if self.experiment not in EXPERIMENTS:
            raise ValueError(
                f"unknown experiment {self.experiment!r}; the known ones are: "
                f"{', '.join(EXPERIMENTS)}"
            )
        if not self.settings:
            raise ValueError("a sweep needs at least one setting")
        if not self.seeds or len(set(self.seeds)) != len(self.seeds):
            raise ValueError(f"a sweep needs distinct seeds, got {list(self.seeds)}")
        if self.steps is not None and self.steps < 1:
            raise ValueError(f"steps must be at least 1, got {self.steps}")
        labels = [s.label for s in self.settings]
        if len(set(labels)) != len(labels):
            raise ValueError(f"the settings repeat one another: {labels}")

    def check(self) -> None:
        """Raises what a trial would raise for a bad option, before any trial starts.

        An unknown ``set`` or ``env_set`` key, a value out of range or of the wrong type.
        """
        for setting in self.settings:
            try:
                check_options(
                    self.experiment,
                    seed=self.seeds[0],
                    steps=self.steps,
                    set=setting.set,
                    env_set=setting.env_set,
                    checkpoint_every=self.checkpoint_every,
                    eval_episodes=self.eval_episodes,
                )
            except (TypeError, ValueError) as e:
                raise ValueError(f"setting {setting.label}: {e}") from None

    def to_json(self) -> dict[str, Any]:
        """The spec as written in ``sweep.json``."""
        return {
            "experiment": self.experiment,
            "settings": [s.to_json() for s in self.settings],
            "seeds": list(self.seeds),
            "steps": self.steps,
            "eval_episodes": self.eval_episodes,
            "checkpoint_every": self.checkpoint_every,
        }

    @staticmethod
    def from_json(value: Mapping[str, Any]) -> SweepSpec:
        """The spec ``sweep.json`` holds."""
        return SweepSpec(
            experiment=value["experiment"],
            settings=tuple(Setting.from_json(s) for s in value["settings"]),
            seeds=tuple(value["seeds"]),
            steps=value["steps"],
            eval_episodes=value["eval_episodes"],
            checkpoint_every=value["checkpoint_every"],
        )

    def trials(self) -> list[dict[str, Any]]:
        """One trial config per (setting, seed), settings outermost."""
        return [
            {"setting": i, "seed": seed, **s.to_json()}
            for i, s in enumerate(self.settings)
            for seed in self.seeds
        ]


class SimulatedInterruption(RuntimeError):
    """Raised in a trial's first attempt after a given number of reports (for tests)."""


def final_metrics(summary: Mapping[str, Any]) -> dict[str, Any]:
    """The numbers a trial reports when it ends, from its run's ``summary.json``."""
    m = summary["metrics"]
    return {
        "step": m["train_steps"],
        "eval_return": m["eval"]["mean_return"],
        "eval_return_std": m["eval"]["std_return"],
        "eval_crash_rate": m["eval"]["crash_rate"],
        "eval_speed": m["eval"]["mean_speed"],
        "default_reward_return": m["eval_default_reward"]["mean_return"],
        "shielded_crash_rate": m["eval_shielded"]["crash_rate"],
        "other_traffic_return": m["eval_configs"]["study_appendix_iii_2"]["mean_return"],
        "train_episodes": m["train_episodes"],
        "train_seconds": m["train_seconds"],
        "run_seconds": summary["wall_seconds"],
        "curve": [[p[0], p[1]] for p in m["mean_curve"]],
    }


def _trial(config: dict[str, Any]) -> None:
    """One Tune trial: one seed of one setting, reported to Tune as it trains."""
    from ray import tune

    spec = config["trial"]
    seed = spec["seed"]
    restored = tune.get_checkpoint()
    # The run trains in a folder of its own outside the trial's working directory, which
    # Tune copies to the storage as it goes: the checkpoints, which Tune stores already,
    # stay out of it. At the end the rest of the run folder moves in, as `run/`.
    with tempfile.TemporaryDirectory(prefix="rl-driving-trial-") as scratch:
        run_dir = Path(scratch) / "run"
        if restored is not None:
            with restored.as_directory() as saved:
                shutil.copytree(saved, run_dir / "checkpoints" / f"seed{seed}")
        summary, report_seconds = _train_reporting(config, run_dir, restored is not None)
        kept = Path.cwd() / "run"
        shutil.rmtree(kept, ignore_errors=True)
        shutil.copytree(run_dir, kept, ignore=shutil.ignore_patterns("checkpoints", ".lock"))
    # The time the run spent in Tune's reports (checkpoint copies) is inside its own.
    tune.report({**final_metrics(summary), "report_seconds": report_seconds, "done": True})


def _train_reporting(
    config: dict[str, Any], run_dir: Path, resume: bool
) -> tuple[dict[str, Any], float]:
    """Trains the trial's run in ``run_dir``, reporting each checkpoint to Tune."""
    from ray import tune

    spec = config["trial"]
    fail_after = config.get("fail_after_reports")
    reports = 0
    report_seconds = 0.0

    def on_report(report: dict[str, Any]) -> None:
        nonlocal reports, report_seconds
        started = time.perf_counter()
        metrics = {k: v for k, v in report.items() if k != "checkpoint" and v is not None}
        metrics["done"] = False
        if report["checkpoint"] is not None:
            checkpoint = tune.Checkpoint.from_directory(report["checkpoint"])
            tune.report(metrics, checkpoint=checkpoint)
        else:
            tune.report(metrics)
        report_seconds += time.perf_counter() - started
        reports += 1
        if fail_after is not None and not resume and reports >= fail_after:
            raise SimulatedInterruption(f"interrupted after {reports} reports, as asked")

    summary = train(
        config["experiment"],
        run_dir,
        seed=spec["seed"],
        steps=config["steps"],
        set=spec["set"],
        env_set=spec["env_set"],
        resume=resume,
        on_report=on_report,
        checkpoint_every=config["checkpoint_every"],
        eval_episodes=config["eval_episodes"],
        threads=1,
    )
    return summary, report_seconds


def _trial_dirname(trial: Any) -> str:
    spec = trial.config["trial"]
    return f"setting{spec['setting']}_seed{spec['seed']}_{trial.trial_id}"


def _ray_environment(verbose: bool) -> None:
    """Ray's settings that are read when it is imported."""
    # A sweep reports nothing to Ray's usage statistics.
    os.environ["RAY_USAGE_STATS_ENABLED"] = "0"
    # Ray's warning that it will stop overriding device variables (no GPU is used here).
    os.environ.setdefault("RAY_ACCEL_ENV_VAR_OVERRIDE_ON_ZERO", "0")
    if not verbose:
        # Tune warns when trials checkpoint often, which short trials do by design.
        os.environ.setdefault("TUNE_WARN_EXCESSIVE_EXPERIMENT_CHECKPOINT_SYNC_THRESHOLD_S", "0")


def _start_ray(address: str | None, cpus: int | None, verbose: bool) -> bool:
    """Connects to the cluster at ``address``, or starts Ray on this machine's loopback.

    Returns whether this call started Ray (and so should shut it down).
    """
    _ray_environment(verbose)
    import ray

    if ray.is_initialized():
        return False
    if address is not None:
        ray.init(address=address, log_to_driver=verbose)
    else:
        ray.init(
            num_cpus=cpus,
            _node_ip_address="127.0.0.1",
            include_dashboard=False,
            log_to_driver=verbose,
        )
    return True


@dataclass
class SweepResult:
    """What a finished sweep found."""

    out: Path
    spec: SweepSpec
    # Per trial: setting, seed, the final metrics (None if it failed), its error if any.
    trials: list[dict[str, Any]]
    rows: list[dict[str, Any]]
    comparisons: list[dict[str, Any]]
    timings: dict[str, float]

    @property
    def failed(self) -> list[dict[str, Any]]:
        """The trials that did not finish."""
        return [t for t in self.trials if t["error"] is not None]


def _storage(out: Path, address: str | None, storage_path: str | None) -> tuple[str, str]:
    """Tune's storage path and experiment name."""
    if storage_path is None:
        if address is not None:
            raise ValueError(
                "a sweep on a cluster (--address) needs --storage-path, a folder or URI "
                "that every node of the cluster reaches"
            )
        return str(out.resolve()), LOCAL_EXPERIMENT
    if "://" not in storage_path:
        storage_path = str(Path(storage_path).resolve())
    return storage_path, out.name


def load_spec(out: str | os.PathLike[str]) -> SweepSpec:
    """The spec of the sweep in the folder ``out`` (to restore it)."""
    path = Path(out) / SPEC_FILE
    if not path.exists():
        raise FileNotFoundError(f"{path} does not exist: there is no sweep to restore")
    return SweepSpec.from_json(json.loads(path.read_text()))


def run_sweep(
    spec: SweepSpec,
    out: str | os.PathLike[str],
    *,
    address: str | None = None,
    storage_path: str | None = None,
    cpus: int | None = None,
    max_failures: int = 2,
    num_to_keep: int = 2,
    restore: bool = False,
    verbose: bool = False,
    fail_after_reports: int | None = None,
) -> SweepResult:
    """Runs ``spec`` on Ray Tune into the sweep folder ``out``, or restores it (``restore``).

    Args:
        spec: the experiment, settings, seeds and run options.
        out: the sweep folder; Tune's own state goes to ``out/tune`` unless ``storage_path``.
        address: a Ray cluster's address; by default Ray starts here, on loopback.
        storage_path: where Tune keeps results and checkpoints (shared by every node).
        cpus: CPUs of the local Ray (default: all); one trial runs per CPU.
        max_failures: restarts of a failing trial, each from its last checkpoint.
        num_to_keep: checkpoints Tune keeps per trial, the latest ones.
        restore: continue the interrupted sweep in ``out`` (``Tuner.restore``): unfinished
            and failed trials resume from their last checkpoints.
        verbose: show Tune's progress and every trial's output.
        fail_after_reports: for tests, each trial's first attempt raises after this many
            reports (a deterministic interruption).

    """
    _ray_environment(verbose)
    from ray import tune

    out = Path(out)
    spec.check()
    if cpus is not None and cpus < 1:
        raise ValueError(f"cpus must be at least 1 (one trial runs per CPU), got {cpus}")
    if max_failures < 0:
        raise ValueError(f"max_failures must be at least 0, got {max_failures}")
    if num_to_keep < 1:
        raise ValueError(f"num_to_keep must be at least 1, got {num_to_keep}")
    storage, name = _storage(out, address, storage_path)
    experiment_path = f"{storage.rstrip('/')}/{name}"
    spec_path = out / SPEC_FILE
    if restore:
        saved = load_spec(out)
        if saved != spec:
            raise ValueError(f"the sweep in {out} is another sweep: {saved} != {spec}")
    elif spec_path.exists():
        raise FileExistsError(
            f"{out} already holds a sweep: restore it (--restore) or choose another --out"
        )
    out.mkdir(parents=True, exist_ok=True)
    _write_atomic(spec_path, json.dumps(spec.to_json(), indent=2) + "\n")

    started = time.perf_counter()
    started_ray = _start_ray(address, cpus, verbose)
    ray_seconds = time.perf_counter() - started
    import ray

    slots = int(ray.cluster_resources().get("CPU", 1))
    try:
        trainable = tune.with_resources(_trial, {"cpu": 1})
        if restore:
            if not tune.Tuner.can_restore(experiment_path):
                raise FileNotFoundError(f"no Tune experiment to restore at {experiment_path}")
            tuner = tune.Tuner.restore(experiment_path, trainable=trainable, resume_errored=True)
        else:
            tuner = tune.Tuner(
                trainable,
                param_space={
                    "trial": tune.grid_search(spec.trials()),
                    "experiment": spec.experiment,
                    "steps": spec.steps,
                    "eval_episodes": spec.eval_episodes,
                    "checkpoint_every": spec.checkpoint_every,
                    "fail_after_reports": fail_after_reports,
                },
                tune_config=tune.TuneConfig(trial_dirname_creator=_trial_dirname),
                run_config=tune.RunConfig(
                    name=name,
                    storage_path=storage,
                    failure_config=tune.FailureConfig(max_failures=max_failures),
                    checkpoint_config=tune.CheckpointConfig(num_to_keep=num_to_keep),
                    # Each trial's `run/` (models, metrics, figures) reaches the storage.
                    sync_config=tune.SyncConfig(sync_artifacts=True),
                    verbose=1 if verbose else 0,
                ),
            )
        fit_started = time.perf_counter()
        grid_results = tuner.fit()
        fit_seconds = time.perf_counter() - fit_started
    finally:
        if started_ray:
            import ray

            ray.shutdown()

    trials = []
    for result in grid_results:
        trial_spec = result.config["trial"]
        metrics = result.metrics or {}
        done = result.error is None and metrics.get("done") is True
        trials.append(
            {
                "setting": trial_spec["setting"],
                "seed": trial_spec["seed"],
                "metrics": {k: metrics[k] for k in metrics if _kept(k)} if done else None,
                "error": None if done else str(result.error or "did not finish"),
            }
        )
    trials.sort(key=lambda t: (t["setting"], t["seed"]))
    finished = [t for t in trials if t["metrics"] is not None]
    run_seconds = float(sum(t["metrics"]["run_seconds"] for t in finished))
    # The CPU time the sweep held (its concurrent trials times its length) that was not
    # spent inside the trials' runs, per trial: a trial's start and end, and scheduling.
    # (Reports are inside the runs: `trial_report_seconds_mean`.)
    concurrent = min(slots, len(trials))
    timings = {
        "ray_start_seconds": ray_seconds,
        "fit_seconds": fit_seconds,
        "cpus": float(slots),
        "trial_run_seconds_total": run_seconds,
        "trial_overhead_seconds_mean": (
            (fit_seconds * concurrent - run_seconds) / len(finished) if finished else math.nan
        ),
        "trial_steps_total": float(sum(t["metrics"]["step"] for t in finished)),
        "trial_report_seconds_mean": (
            float(np.mean([t["metrics"]["report_seconds"] for t in finished]))
            if finished
            else math.nan
        ),
    }
    rows = setting_rows(spec, trials)
    comparisons = compare_settings(spec, trials)
    result = SweepResult(out, spec, trials, rows, comparisons, timings)
    write_outputs(result)
    return result


def _kept(key: str) -> bool:
    return key in RESULT_KEYS or key in ("step", "train_seconds", "run_seconds", "report_seconds")


def _write_atomic(path: Path, text: str) -> None:
    """Writes ``text`` to ``path`` whole or not at all, as ``rl-io`` writes its files.

    A temporary file beside the target is synced to disk before it is renamed over the
    target, and the folder after, so that a crash leaves the old file or the new one, never
    an empty or partial one; a failed write removes the temporary file.
    """
    tmp = path.with_name(path.name + ".tmp")
    try:
        with open(tmp, "w") as file:
            file.write(text)
            file.flush()
            os.fsync(file.fileno())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    # POSIX persists a rename through the folder's own sync; other systems have no handle.
    if os.name == "posix":
        folder = os.open(path.parent, os.O_RDONLY)
        try:
            os.fsync(folder)
        finally:
            os.close(folder)


def _mean_se(values: Sequence[float]) -> tuple[float, float]:
    x = np.asarray(values, dtype=float)
    if x.size == 0:
        return math.nan, math.nan
    se = float(x.std(ddof=1) / math.sqrt(x.size)) if x.size > 1 else math.nan
    return float(x.mean()), se


def setting_rows(spec: SweepSpec, trials: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """One row per setting over its finished seeds: means and standard errors."""
    rows = []
    for i, setting in enumerate(spec.settings):
        done = [t["metrics"] for t in trials if t["setting"] == i and t["metrics"] is not None]
        row: dict[str, Any] = {"setting": i, "label": setting.label, "seeds": len(done)}
        for key in (
            "eval_return",
            "eval_crash_rate",
            "eval_speed",
            "default_reward_return",
            "shielded_crash_rate",
            "train_seconds",
        ):
            row[key], row[f"{key}_se"] = _mean_se([m[key] for m in done])
        rows.append(row)
    return rows


def _log_beta(a: float, b: float) -> float:
    return math.lgamma(a) + math.lgamma(b) - math.lgamma(a + b)


def _beta_fraction(a: float, b: float, x: float) -> float:
    """The continued fraction of the incomplete beta function (modified Lentz's method)."""
    tiny = 1e-300
    c, d = 1.0, 1.0 - (a + b) * x / (a + 1.0)
    d = 1.0 / (d if abs(d) > tiny else tiny)
    h = d
    for m in range(1, 500):
        for num in (
            m * (b - m) * x / ((a + 2 * m - 1) * (a + 2 * m)),
            -(a + m) * (a + b + m) * x / ((a + 2 * m) * (a + 2 * m + 1)),
        ):
            d = 1.0 + num * d
            d = 1.0 / (d if abs(d) > tiny else tiny)
            c = 1.0 + num / c
            c = c if abs(c) > tiny else tiny
            h *= d * c
        if abs(d * c - 1.0) < 1e-15:
            break
    return h


def regularized_beta(a: float, b: float, x: float) -> float:
    """The regularized incomplete beta function I_x(a, b), for a, b > 0 and x in [0, 1]."""
    if x <= 0.0:
        return 0.0
    if x >= 1.0:
        return 1.0
    front = math.exp(a * math.log(x) + b * math.log1p(-x) - _log_beta(a, b))
    if x < (a + 1.0) / (a + b + 2.0):
        return front * _beta_fraction(a, b, x) / a
    return 1.0 - front * _beta_fraction(b, a, 1.0 - x) / b


def student_t_two_sided(t: float, df: float) -> float:
    """P(|T| >= |t|) for Student's t with ``df`` degrees of freedom."""
    return regularized_beta(df / 2.0, 0.5, df / (df + t * t))


def welch(a: Sequence[float], b: Sequence[float]) -> dict[str, float]:
    """Welch's t-test of mean(b) - mean(a): the difference, t, degrees of freedom, p."""
    x, y = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    diff = float(y.mean() - x.mean())
    vx, vy = x.var(ddof=1) / x.size, y.var(ddof=1) / y.size
    if vx + vy == 0.0:
        return {"difference": diff, "t": math.nan, "df": math.nan, "p": math.nan}
    t = diff / math.sqrt(vx + vy)
    df = (vx + vy) ** 2 / (vx**2 / (x.size - 1) + vy**2 / (y.size - 1))
    return {"difference": diff, "t": float(t), "df": float(df), "p": student_t_two_sided(t, df)}


def bootstrap_interval(
    a: Sequence[float], b: Sequence[float], level: float = 0.95
) -> tuple[float, float]:
    """A percentile bootstrap interval of mean(b) - mean(a), each sample resampled apart."""
    rng = np.random.default_rng(BOOTSTRAP_SEED)
    x, y = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    mx = x[rng.integers(0, x.size, (BOOTSTRAP_RESAMPLES, x.size))].mean(axis=1)
    my = y[rng.integers(0, y.size, (BOOTSTRAP_RESAMPLES, y.size))].mean(axis=1)
    low, high = np.quantile(my - mx, [(1 - level) / 2, (1 + level) / 2])
    return float(low), float(high)


def compare_settings(spec: SweepSpec, trials: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """Each setting after the first against the first, on return and crash rate."""

    def values(i: int, key: str) -> list[float]:
        return [t["metrics"][key] for t in trials if t["setting"] == i and t["metrics"]]

    comparisons = []
    for i in range(1, len(spec.settings)):
        for key in ("eval_return", "eval_crash_rate"):
            a, b = values(0, key), values(i, key)
            if len(a) < 2 or len(b) < 2:
                continue
            test = welch(a, b)
            low, high = bootstrap_interval(a, b)
            comparisons.append(
                {"setting": i, "against": 0, "metric": key, **test, "ci95": [low, high]}
            )
    return comparisons


def _number(value: float, digits: int = 2) -> str:
    return "n/a" if value is None or math.isnan(value) else f"{value:.{digits}f}"


# The columns of ``table.md`` that hold wall-clock times: they differ between two runs of
# one sweep, and comparisons of tables leave them out.
WALL_CLOCK_COLUMNS = ("train s",)


def table_markdown(result: SweepResult) -> str:
    """The per-setting table and the comparisons, as Markdown."""
    spec = result.spec
    steps = "the experiment's own" if spec.steps is None else f"{spec.steps:,}"
    lines = [
        f"{spec.experiment}, {steps} steps, seeds {spec.seeds[0]}-{spec.seeds[-1]} "
        f"({len(spec.seeds)}); mean over seeds ± standard error",
        "",
        "| setting | seeds | return | crash rate | speed [m/s] | return, highway-v0 reward "
        "| crash rate, shielded | train s |",
        "| --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for r in result.rows:
        lines.append(
            f"| {r['label']} | {r['seeds']} "
            f"| {_number(r['eval_return'])} ± {_number(r['eval_return_se'])} "
            f"| {_number(r['eval_crash_rate'], 3)} ± {_number(r['eval_crash_rate_se'], 3)} "
            f"| {_number(r['eval_speed'])} "
            f"| {_number(r['default_reward_return'])} "
            f"| {_number(r['shielded_crash_rate'], 3)} "
            f"| {_number(r['train_seconds'], 1)} |"
        )
    if result.comparisons:
        lines += [
            "",
            "| setting vs first | measure | difference | 95% bootstrap interval "
            "| Welch t | df | p |",
            "| --- | --- | --- | --- | --- | --- | --- |",
        ]
        for c in result.comparisons:
            digits = 3 if c["metric"] == "eval_crash_rate" else 2
            lo, hi = c["ci95"]
            lines.append(
                f"| {spec.settings[c['setting']].label} vs {spec.settings[0].label} "
                f"| {c['metric']} | {_number(c['difference'], digits)} "
                f"| [{_number(lo, digits)}, {_number(hi, digits)}] "
                f"| {_number(c['t'])} | {_number(c['df'], 1)} | {_number(c['p'], 4)} |"
            )
    if result.failed:
        lines += ["", f"{len(result.failed)} trials did not finish:"]
        lines += [
            f"- setting {t['setting']}, seed {t['seed']}: {t['error']}" for t in result.failed
        ]
    return "\n".join(lines) + "\n"


def mean_curves(result: SweepResult) -> list[tuple[str, list, list]]:
    """Per setting: the mean training curve over seeds and a band of one standard deviation."""
    lines = []
    for i, setting in enumerate(result.spec.settings):
        by_step: dict[float, list[float]] = {}
        for t in result.trials:
            if t["setting"] == i and t["metrics"] is not None:
                for x, y in t["metrics"]["curve"]:
                    by_step.setdefault(x, []).append(y)
        points, band = [], []
        for x in sorted(by_step):
            ys = np.asarray(by_step[x])
            m, s = float(ys.mean()), float(ys.std())
            points.append((x, m))
            band.append((x, m - s, m + s))
        lines.append((setting.label, points, band))
    return lines


def write_outputs(result: SweepResult) -> None:
    """``table.md``, ``curves.svg`` and ``results.json`` in the sweep folder."""
    out = result.out
    _write_atomic(out / "table.md", table_markdown(result))
    curves = [c for c in mean_curves(result) if c[1]]
    if curves:
        _native.line_chart(
            str(out / "curves.svg"),
            f"{result.spec.experiment}: training return per episode (mean over seeds, band ± 1 sd)",
            "training step",
            "episode return",
            curves,
        )
    document = {
        "spec": result.spec.to_json(),
        "trials": result.trials,
        "settings": result.rows,
        "comparisons": result.comparisons,
        "timings": result.timings,
    }
    text = json.dumps(_without_nan(document), indent=2, allow_nan=False)
    _write_atomic(out / "results.json", text + "\n")


def _without_nan(value: Any) -> Any:
    """``value`` with every NaN (a standard error of one seed) as ``None``, for strict JSON."""
    if isinstance(value, float) and math.isnan(value):
        return None
    if isinstance(value, dict):
        return {k: _without_nan(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_without_nan(v) for v in value]
    return value


def _parse_grid(items: Sequence[str]) -> dict[str, list[Any]]:
    axes: dict[str, list[Any]] = {}
    for item in items:
        key, sep, raw = item.partition("=")
        try:
            values = json.loads(raw) if sep else None
        except json.JSONDecodeError:
            values = None
        if not isinstance(values, list):
            raise ValueError(f"--grid {item}: expected KEY=[v1, v2, ...], a JSON list")
        axes[key.strip()] = values
    return axes


def _parse_changes(option: str, items: Sequence[str]) -> dict[str, Any]:
    changes = {}
    for item in items:
        key, sep, raw = item.partition("=")
        if not sep or not key.strip():
            raise ValueError(f"{option} {item}: expected key=value")
        try:
            changes[key.strip()] = json.loads(raw)
        except json.JSONDecodeError:
            changes[key.strip()] = raw.strip()
    return changes


def spec_from_args(args: argparse.Namespace) -> SweepSpec:
    """The sweep the command line asks for."""
    if args.grid and args.setting:
        raise ValueError("give either --grid or --setting, not both")
    settings = (
        grid(_parse_grid(args.grid))
        if args.grid
        else [Setting.from_json(json.loads(s)) for s in args.setting] or [Setting()]
    )
    fixed_agent = _parse_changes("--set", args.set)
    fixed_env = _parse_changes("--env-set", args.env_set)
    settings = [Setting({**fixed_agent, **s.set}, {**fixed_env, **s.env_set}) for s in settings]
    return SweepSpec(
        experiment=args.experiment,
        settings=tuple(settings),
        seeds=tuple(range(args.first_seed, args.first_seed + args.seeds)),
        steps=args.steps,
        eval_episodes=args.eval_episodes,
        checkpoint_every=args.checkpoint_every,
    )


def main(argv: Sequence[str] | None = None) -> int:
    """The command line: runs (or restores) a sweep and prints its table."""
    parser = argparse.ArgumentParser(
        prog="python -m rl_driving.sweep",
        description="Settings x seeds of a highway experiment on Ray Tune, one trial per CPU.",
    )
    parser.add_argument("experiment", nargs="?", help=f"one of: {', '.join(EXPERIMENTS)}")
    parser.add_argument("--out", required=True, help="the sweep folder")
    parser.add_argument(
        "--grid",
        action="append",
        default=[],
        metavar="KEY=[V1,...]",
        help="an axis of a grid: set.<key> or env.<key> and a JSON list; repeatable",
    )
    parser.add_argument(
        "--setting",
        action="append",
        default=[],
        metavar="JSON",
        help='one setting, {"set": {...}, "env_set": {...}}; repeatable (instead of --grid)',
    )
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    parser.add_argument("--env-set", action="append", default=[], metavar="KEY=VALUE")
    parser.add_argument("--seeds", type=int, default=3, help="seeds per setting (default 3)")
    parser.add_argument("--first-seed", type=int, default=0)
    parser.add_argument("--steps", type=int, help="training steps instead of the experiment's")
    parser.add_argument("--eval-episodes", type=int)
    parser.add_argument("--checkpoint-every", type=int, default=10_000)
    parser.add_argument("--cpus", type=int, help="CPUs of the local Ray (default: all)")
    parser.add_argument("--address", help="an existing Ray cluster's address")
    parser.add_argument(
        "--storage-path", help="where Tune keeps its state; shared by the cluster's nodes"
    )
    parser.add_argument("--max-failures", type=int, default=2)
    parser.add_argument("--keep", type=int, default=2, help="checkpoints kept per trial")
    parser.add_argument(
        "--restore", action="store_true", help="continue the interrupted sweep in --out"
    )
    parser.add_argument("--verbose", action="store_true")
    args = parser.parse_args(argv)
    try:
        if args.restore:
            spec = load_spec(args.out)
        elif args.experiment is None:
            parser.error("the experiment is required (unless --restore)")
        else:
            spec = spec_from_args(args)
        result = run_sweep(
            spec,
            args.out,
            address=args.address,
            storage_path=args.storage_path,
            cpus=args.cpus,
            max_failures=args.max_failures,
            num_to_keep=args.keep,
            restore=args.restore,
            verbose=args.verbose,
        )
    except (ValueError, TypeError, FileExistsError, FileNotFoundError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    print(table_markdown(result))
    t = result.timings
    print(
        f"Ray started in {t['ray_start_seconds']:.1f} s; the sweep ran {t['fit_seconds']:.1f} s "
        f"on {t['cpus']:.0f} CPUs for {t['trial_run_seconds_total']:.1f} s of trial runs "
        f"({t['trial_steps_total'] / t['fit_seconds']:.0f} training steps/s); per trial, "
        f"{t['trial_overhead_seconds_mean']:.2f} s outside its run and "
        f"{t['trial_report_seconds_mean']:.2f} s of reports inside it. Results in {result.out}"
    )
    return 1 if result.failed else 0


if __name__ == "__main__":
    sys.exit(main())
