"""Steps per second of the native highway-fast-v0 vector env against highway-env in AsyncVectorEnv.

``rl_driving/highway-fast-v0`` through ``gymnasium.make_vec(..., vectorization_mode=
"vector_entry_point")`` for each ``N`` of ``--num-envs``, on rayon's global pool (as many
threads as cores, or ``RAYON_NUM_THREADS``) and, with ``--threads 1``-style extra columns,
on a dedicated pool of ``num_threads`` threads. A rate is ``N * vector steps / s``; resets are
automatic (next-step autoreset) and counted. Actions: uniform random int64 arrays drawn up
front from ``numpy.random.default_rng(0)``.

The peer is highway-env 1.12.1's ``highway-fast-v0`` in Gymnasium's ``AsyncVectorEnv`` with 2
worker processes (fork); its CPU time includes the workers' (psutil).

Run: ``python python/bench/vector_env.py [--seconds 3] [--slow-seconds 20] [--threads 1]``
"""

from __future__ import annotations

import argparse
import os

import gymnasium as gym
import highway_env  # noqa: F401  (registers highway-fast-v0, inherited by forked workers)
import numpy as np
from _timing import Rate, fmt, load, measure, table

import rl_driving

ID = "rl_driving/highway-fast-v0"


def stepper(env, n: int, chunk: int = 256):
    acts = np.random.default_rng(0).integers(0, 5, size=(chunk, n), dtype=np.int64)
    i = 0

    def one() -> int:
        nonlocal i
        env.step(acts[i % chunk])
        i += 1
        return n

    return one


def ours(n: int, seconds: float, repeats: int, threads: int | None) -> Rate:
    kw = {} if threads is None else {"num_threads": threads}
    env = gym.make_vec(ID, num_envs=n, vectorization_mode="vector_entry_point", **kw)
    env.reset(seed=0)
    rate = measure(stepper(env, n), seconds, repeats)
    env.close()
    return rate


def highway_env_async(workers: int, seconds: float, repeats: int) -> Rate:
    env = gym.vector.AsyncVectorEnv([lambda: gym.make("highway-fast-v0")] * workers)
    env.reset(seed=0)
    rate = measure(stepper(env, workers), seconds, repeats, warmup=1.0, children=True)
    env.close()
    return rate


def python_share(sizes: list[int], seconds: float, repeats: int) -> list[list[str]]:
    """Per vector step: ``env.step`` (Python: checks, info dict) against the native core's step."""
    rows = []
    for n in sizes:
        env = gym.make_vec(ID, num_envs=n, vectorization_mode="vector_entry_point")
        env.reset(seed=0)
        full = measure(stepper(env, n), seconds, repeats)
        env.reset(seed=0)
        core = measure(stepper(env.unwrapped._core, n), seconds, repeats)
        us_full, us_core = 1e6 * n / full.median, 1e6 * n / core.median
        rows.append([str(n), f"{us_full:.1f}", f"{us_core:.1f}", f"{us_full - us_core:.1f}"])
        rows[-1] += [*core.cells()]
        env.close()
    return rows


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seconds", type=float, default=3.0)
    p.add_argument("--slow-seconds", type=float, default=20.0, help="window for highway-env")
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--num-envs", default="1,2,4,8,16,32,64,128,256")
    p.add_argument("--threads", default="", help="comma list of dedicated pool sizes, e.g. 1")
    p.add_argument("--goal", type=float, default=120_000)
    a = p.parse_args()
    sizes = [int(x) for x in a.num_envs.split(",")]
    pools = [None] + [int(x) for x in a.threads.split(",") if x]
    print(load())
    print(
        f"cores {os.cpu_count()}, RAYON_NUM_THREADS={os.environ.get('RAYON_NUM_THREADS')}, "
        f"numpy {np.__version__}, gymnasium {gym.__version__}, rl_driving {rl_driving.__version__}"
    )
    peer = highway_env_async(2, a.slow_seconds, a.repeats)
    header = ["N"]
    for t in pools:
        label = "default pool" if t is None else f"num_threads={t}"
        header += [f"{label}: steps/s wall", "steps/CPU-s"]
    header += ["x highway-env async (wall)", f">= {fmt(a.goal)}/s?"]
    rows = []
    for n in sizes:
        row = [str(n)]
        best = None
        for t in pools:
            r = ours(n, a.seconds, a.repeats, t)
            best = r if best is None else best
            row += r.cells()
        row += [f"{fmt(best.median / peer.median)}x", "yes" if best.median >= a.goal else "no"]
        rows.append(row)
    print(table(header, rows))
    print()
    print(
        table(
            ["peer (N=2)", "steps/s wall", "steps/CPU-s (parent + workers)"],
            [["highway-env highway-fast-v0, AsyncVectorEnv, 2 workers", *peer.cells()]],
        )
    )
    print()
    print("where a vector step's time goes (default pool):")
    header = ["N", "env.step µs", "env._core.step µs", "Python layer µs", "core steps/s wall"]
    header += ["core steps/CPU-s"]
    print(table(header, python_share([1, 2, 256], a.seconds, a.repeats)))
    print(load())


if __name__ == "__main__":
    main()
