"""Shared timing helpers for the bench scripts: fixed wall-time windows, wall and CPU rates.

CPU time is this process's ``time.process_time()`` (all its threads); with ``children=True`` the
user+system time of its live child processes (``psutil``) is added, for subprocess peers.
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable
from dataclasses import dataclass

import psutil


def _children_cpu() -> float:
    total = 0.0
    for child in psutil.Process().children(recursive=True):
        try:
            t = child.cpu_times()
        except psutil.NoSuchProcess:
            continue
        total += t.user + t.system
    return total


@dataclass
class Rate:
    """The median and range of the steps per wall-second and per CPU-second of some windows."""

    wall: list[float]
    cpu: list[float]

    @property
    def median(self) -> float:
        return statistics.median(self.wall)

    @property
    def cpu_median(self) -> float:
        return statistics.median(self.cpu)

    @staticmethod
    def _fmt(values: list[float]) -> str:
        return f"{fmt(statistics.median(values))} ({fmt(min(values))}-{fmt(max(values))})"

    def cells(self) -> list[str]:
        return [self._fmt(self.wall), self._fmt(self.cpu)]


def fmt(x: float) -> str:
    """A rate with three significant digits and thousands separators."""
    if x >= 100:
        return f"{round(x, -len(str(int(x))) + 3):,.0f}"
    return f"{x:.3g}"


def window(
    step: Callable[[], int], seconds: float, children: bool = False
) -> tuple[int, float, float]:
    """Call ``step`` (which returns the env steps it made) for about ``seconds`` of wall time.

    Returns (env steps, wall seconds, CPU seconds). The clock is read every 16 calls at most.
    """
    cpu0 = time.process_time() + (_children_cpu() if children else 0.0)
    t0 = time.perf_counter()
    end = t0 + seconds
    steps = 0
    now = t0
    while now < end:
        for _ in range(16):
            steps += step()
        now = time.perf_counter()
    cpu = time.process_time() + (_children_cpu() if children else 0.0) - cpu0
    return steps, now - t0, cpu


def measure(
    step: Callable[[], int],
    seconds: float,
    repeats: int = 3,
    warmup: float = 0.3,
    children: bool = False,
) -> Rate:
    """``repeats`` windows of ``seconds`` after a warm-up window; steps per wall- and CPU-second."""
    if warmup > 0:
        window(step, warmup, children)
    wall, cpu = [], []
    for _ in range(repeats):
        steps, w, c = window(step, seconds, children)
        wall.append(steps / w)
        cpu.append(steps / c if c > 0 else float("nan"))
    return Rate(wall, cpu)


def table(header: list[str], rows: list[list[str]]) -> str:
    """A markdown table."""
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    return "\n".join(lines)


def load() -> str:
    """The 1-, 5- and 15-minute load averages."""
    return "load average: " + ", ".join(f"{x:.2f}" for x in psutil.getloadavg())
