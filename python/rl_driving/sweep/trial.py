"""One Tune trial: one seed of one setting, trained by :func:`rl_driving.train`.

It reports to Tune at each checkpoint the trainer writes, and on a restart resumes from
Tune's last checkpoint.
"""

from __future__ import annotations

import shutil
import tempfile
import time
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from rl_driving.training import train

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


class SimulatedInterruption(RuntimeError):
    """Raised in a trial's first attempt after a given number of reports (for tests)."""


def final_metrics(summary: Mapping[str, Any]) -> dict[str, Any]:
    """The numbers a trial reports when it ends, from its run's ``summary.json``.

    Each is read at a path of the runner's metrics (``_native.highway_metric_paths()``; the
    tests fail on any other).
    """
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


def run_trial(config: dict[str, Any]) -> None:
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


def trial_dirname(trial: Any) -> str:
    """The folder name of a trial: its setting, seed and Tune's id."""
    spec = trial.config["trial"]
    return f"setting{spec['setting']}_seed{spec['seed']}_{trial.trial_id}"
