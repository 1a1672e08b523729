"""What a finished sweep writes in its folder: ``table.md``, ``curves.svg``, ``results.json``."""

from __future__ import annotations

import json
import math
import os
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from rl_driving import _native

if TYPE_CHECKING:
    from rl_driving.sweep.run import SweepResult


def write_atomic(path: Path, text: str) -> None:
    """Writes ``text`` to ``path`` whole or not at all, as ``rl-io`` writes the runner's files.

    ``path.tmp`` beside the target is written and synced, renamed over the target, and the
    folder synced: neither an interruption nor a power loss leaves a half-written file or
    loses the rename.
    """
    tmp = path.with_name(path.name + ".tmp")
    try:
        with tmp.open("w", encoding="utf-8") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    folder = os.open(path.parent, os.O_RDONLY)
    try:
        os.fsync(folder)
    finally:
        os.close(folder)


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
    write_atomic(out / "table.md", table_markdown(result))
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
    write_atomic(out / "results.json", text + "\n")


def _without_nan(value: Any) -> Any:
    """``value`` with every NaN (a standard error of one seed) as ``None``, for strict JSON."""
    if isinstance(value, float) and math.isnan(value):
        return None
    if isinstance(value, dict):
        return {k: _without_nan(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_without_nan(v) for v in value]
    return value
