"""Steps per second of one highway env: rl_driving against highway-env 1.12.1, same run.

Each env is made with ``gymnasium.make`` (so with Gymnasium's default wrappers), reset with
``seed=0`` and stepped with uniform random actions of its ``Discrete(5)`` space from
``numpy.random.default_rng(0)``, reset at ``terminated or truncated``. Resets are counted in
the time. highway-env is slow, so it gets its own, longer, window (``--slow-seconds``).

A second table splits the cost of one ``rl_driving/highway-fast-v0`` step between the
Gymnasium wrappers, the Python ``step`` method and the native call (the same seed and actions
through each layer, interleaved), beside native calls that do less (``info()`` builds only the
info dict; ``time()`` returns a float). A third does the same for CartPole-v1, whose physics
cost next to nothing, so that the layers' own cost shows, beside Gymnasium's CartPole.

Run: ``python python/bench/single_env.py [--seconds 3] [--slow-seconds 20] [--repeats 3]``
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import highway_env  # noqa: F401  (registers highway-v0 and highway-fast-v0)
import numpy as np
from _timing import Rate, fmt, load, measure, table

import rl_driving
from rl_driving import _native

FAST = "highway-fast-v0"


def actions(n: int, size: int = 1 << 16) -> list[int]:
    return np.random.default_rng(0).integers(0, n, size=size).tolist()


def stepper(step, reset, n_actions: int):
    """A ``window`` step function: one env step with the next random action, reset when done."""
    acts = actions(n_actions)
    i = 0

    def one() -> int:
        nonlocal i
        out = step(acts[i & 0xFFFF])
        i += 1
        if out[2] or out[3]:
            reset()
        return 1

    return one


def bench_env(env_id: str, seconds: float, repeats: int) -> Rate:
    env = gym.make(env_id)
    env.reset(seed=0)
    rate = measure(stepper(env.step, env.reset, int(env.action_space.n)), seconds, repeats)
    env.close()
    return rate


def fixed_steps(step, reset, acts: list[int]) -> tuple[float, float]:
    """Wall and CPU seconds of stepping ``acts`` from ``reset(0)`` (``reset(None)`` when done)."""
    reset(0)
    t0, c0 = time.perf_counter(), time.process_time()
    for a in acts:
        out = step(a)
        if out[2] or out[3]:
            reset(None)
    return time.perf_counter() - t0, time.process_time() - c0


def layers(cases, k: int, n_actions: int, repeats: int) -> list[list[str]]:
    """The same ``k`` steps (same seed, same actions) through each layer, interleaved."""
    acts = actions(n_actions, k)
    fixed_steps(cases[0][1], cases[0][2], acts[: k // 10])  # warm-up
    wall: dict[str, list[float]] = {c[0]: [] for c in cases}
    cpu: dict[str, list[float]] = {c[0]: [] for c in cases}
    for _ in range(repeats):
        for name, step, reset in cases:
            w, c = fixed_steps(step, reset, acts)
            wall[name].append(k / w)
            cpu[name].append(k / c)
    rows, us = [], []
    for name, *_ in cases:
        r = Rate(wall[name], cpu[name])
        us.append(1e6 / r.median)
        rows.append([name, f"{us[-1]:.3f}", *r.cells()])
    rows.append(["= wrappers (row 1 - row 2)", f"{us[0] - us[1]:.3f}", "", ""])
    rows.append(["= Python method (row 2 - row 3)", f"{us[1] - us[2]:.3f}", "", ""])
    return rows


def calls(cases, seconds: float, repeats: int) -> list[list[str]]:
    """Calls per second of argument-less calls."""
    rows = []
    for name, call in cases:

        def one(call=call) -> int:
            call()
            return 1

        r = measure(one, seconds, repeats)
        rows.append([name, f"{1e6 / r.median:.3f}", *r.cells()])
    return rows


def overhead_highway(seconds: float, repeats: int) -> list[list[str]]:
    env = gym.make("rl_driving/highway-fast-v0")
    raw = _native.HighwayCore(_native.highway_default_config(FAST))
    core = env.unwrapped._core

    def env_reset(seed):
        env.reset(seed=seed)

    cases = [
        ("gym.make(...).step(a): OrderEnforcing, PassiveEnvChecker", env.step, env_reset),
        ("env.unwrapped.step(a): the Python method", env.unwrapped.step, env_reset),
        ("env.unwrapped._core.step(a): native", core.step, env_reset),
        ("_native.HighwayCore(cfg).step(a): native, own core", raw.step, raw.reset),
    ]
    rows = layers(cases, int(seconds * 40_000), 5, repeats)
    # Native calls that do no simulation: the same binding path, less work.
    return rows + calls(
        [
            ("core.info(): builds the info dict only", core.info),
            ("core.time(): returns a float", core.time),
            ("Python no-op function call", lambda: None),
        ],
        seconds / 3,
        repeats,
    )


def overhead_cartpole(seconds: float, repeats: int) -> list[list[str]]:
    """CartPole's simulation is ~nothing: what is left is the layers' cost."""
    env = gym.make("rl_driving/CartPole-v1")
    core = env.unwrapped._core
    theirs = gym.make("CartPole-v1")

    def env_reset(seed):
        env.reset(seed=seed)

    def theirs_reset(seed):
        theirs.reset(seed=seed)

    cases = [
        ("gym.make(...).step(a): + TimeLimit", env.step, env_reset),
        ("env.unwrapped.step(a): the Python method", env.unwrapped.step, env_reset),
        ("env.unwrapped._core.step(a): native", core.step, env_reset),
        ("Gymnasium CartPole-v1, gym.make(...).step(a)", theirs.step, theirs_reset),
        ("Gymnasium CartPole-v1, env.unwrapped.step(a)", theirs.unwrapped.step, theirs_reset),
    ]
    return layers(cases, int(seconds * 300_000), 2, repeats)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seconds", type=float, default=3.0, help="window for rl_driving envs")
    p.add_argument("--slow-seconds", type=float, default=20.0, help="window for highway-env")
    p.add_argument("--repeats", type=int, default=3)
    a = p.parse_args()
    print(load())
    print(
        f"numpy {np.__version__}, gymnasium {gym.__version__}, rl_driving {rl_driving.__version__}"
    )
    rates = {}
    for name in ["highway-v0", "highway-fast-v0"]:
        rates["rl_driving/" + name] = bench_env("rl_driving/" + name, a.seconds, a.repeats)
        rates[name] = bench_env(name, a.slow_seconds, a.repeats)
    rows = []
    for name in ["highway-v0", "highway-fast-v0"]:
        ours, theirs = rates["rl_driving/" + name], rates[name]
        rows.append([f"rl_driving/{name}", *ours.cells()])
        rows.append([f"highway-env {name}", *theirs.cells()])
        rows.append(
            [
                "ratio",
                f"**{fmt(ours.median / theirs.median)}x**",
                f"**{fmt(ours.cpu_median / theirs.cpu_median)}x**",
            ]
        )
    header = ["env (gym.make, 1 env)", "steps/s wall", "steps/CPU-s"]
    print(table(header, rows))
    print()
    print("binding overhead, rl_driving/highway-fast-v0, per call:")
    header = ["call", "µs/call (median)", "calls/s wall", "calls/CPU-s"]
    print(table(header, overhead_highway(a.seconds, a.repeats)))
    print()
    print("the same layers around CartPole-v1 (rl_driving/CartPole-v1, Gymnasium's CartPole-v1):")
    print(table(header, overhead_cartpole(a.seconds, a.repeats)))
    print(load())


if __name__ == "__main__":
    main()
