"""Running a sweep on Ray Tune.

Ray started here (or a cluster joined), one trial per setting and seed, the results
gathered, the outputs written.
"""

from __future__ import annotations

import json
import math
import os
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from rl_driving.sweep.report import write_atomic, write_outputs
from rl_driving.sweep.spec import SPEC_FILE, SweepSpec, load_spec
from rl_driving.sweep.statistics import compare_settings, setting_rows
from rl_driving.sweep.trial import RESULT_KEYS, run_trial, trial_dirname

# Tune's experiment folder under the storage path, when the sweep folder is the storage.
LOCAL_EXPERIMENT = "tune"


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
    write_atomic(spec_path, json.dumps(spec.to_json(), indent=2) + "\n")

    started = time.perf_counter()
    started_ray = _start_ray(address, cpus, verbose)
    ray_seconds = time.perf_counter() - started
    import ray

    slots = int(ray.cluster_resources().get("CPU", 1))
    try:
        trainable = tune.with_resources(run_trial, {"cpu": 1})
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
                tune_config=tune.TuneConfig(trial_dirname_creator=trial_dirname),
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
