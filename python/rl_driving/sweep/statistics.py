"""The statistics of a sweep, on numpy alone.

Per setting over its seeds (means, standard errors), and each setting against the first
(Welch's t-test, a percentile bootstrap interval).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from rl_driving.sweep.spec import SweepSpec

# Bootstrap resamples for the interval on a difference of means, and their generator's seed.
BOOTSTRAP_RESAMPLES = 10_000
BOOTSTRAP_SEED = 0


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
