"""Steps per second of CartPole-v1 vector envs from Python: rl_driving against its peers, same run.

- rl_driving: ``gymnasium.make_vec("rl_driving/CartPole-v1", N, "vector_entry_point")``, N
  envs in one Rust loop (single-threaded);
- Gymnasium: ``gymnasium.make_vec("CartPole-v1", N, "vector_entry_point")``, numpy-vectorized;
- rlox (if installed): ``rlox.VecEnv(n=N, seed=0).step_all(actions)``, Rust with rayon;
- EnvPool (if installed): ``envpool.make("CartPole-v1", env_type="gymnasium", num_envs=N)``,
  C++ with its own thread pool (default ``num_threads``).

Each is reset once (seed 0) and stepped with uniform random int64 action arrays drawn up front
from ``numpy.random.default_rng(0)``; all auto-reset ended envs. Rate = N * vector steps / s.

Run: ``python python/bench/cartpole_vector.py [--seconds 3] [--num-envs 1,64,256]``
"""

from __future__ import annotations

import argparse
import importlib.util
import os

import gymnasium as gym
import numpy as np
from _timing import Rate, fmt, load, measure, table

import rl_driving


def gym_vec(env_id: str):
    def make(n: int):
        env = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point")
        env.reset(seed=0)
        return env.step

    return make


def rlox_vec(n: int):
    import rlox

    env = rlox.VecEnv(n=n, seed=0)
    env.reset_all()
    return env.step_all


def envpool_vec(n: int):
    import envpool

    env = envpool.make("CartPole-v1", env_type="gymnasium", num_envs=n, seed=0)
    env.reset()
    return env.step


def bench(make, n: int, seconds: float, repeats: int, chunk: int = 256) -> Rate:
    step = make(n)
    acts = np.random.default_rng(0).integers(0, 2, size=(chunk, n), dtype=np.int64)
    i = 0

    def one() -> int:
        nonlocal i
        step(acts[i % chunk])
        i += 1
        return n

    return measure(one, seconds, repeats)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seconds", type=float, default=3.0)
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--num-envs", default="1,64,256")
    p.add_argument("--goal", type=float, default=5.0, help="wanted ratio to rlox")
    a = p.parse_args()
    peers = {"rl_driving": gym_vec("rl_driving/CartPole-v1"), "Gymnasium": gym_vec("CartPole-v1")}
    for name, make in [("rlox", rlox_vec), ("envpool", envpool_vec)]:
        if importlib.util.find_spec(name) is not None:
            peers[name] = make
        else:
            print(f"{name} is not installed: skipped")
    print(load())
    shown = ["numpy", "gymnasium", *(m for m in ["envpool"] if m in peers)]
    versions = [f"{m} {__import__(m).__version__}" for m in shown]
    versions += [f"rl_driving {rl_driving.__version__}"]
    print(f"cores {os.cpu_count()}, " + ", ".join(versions))
    rows = []
    for n in [int(x) for x in a.num_envs.split(",")]:
        rates = {name: bench(make, n, a.seconds, a.repeats) for name, make in peers.items()}
        ours = rates["rl_driving"]
        for name, r in rates.items():
            ratio = "" if name == "rl_driving" else f"{fmt(ours.median / r.median)}x"
            cpu_ratio = "" if name == "rl_driving" else f"{fmt(ours.cpu_median / r.cpu_median)}x"
            rows.append([str(n), name, *r.cells(), ratio, cpu_ratio])
        if "rlox" in rates:
            met = ours.median >= a.goal * rates["rlox"].median
            rows.append([str(n), f"goal >= {a.goal:g}x rlox (wall)", "yes" if met else "no"])
            rows[-1] += ["", "", ""]
    header = ["N", "env", "steps/s wall", "steps/CPU-s", "rl_driving / env (wall)", "(CPU)"]
    print(table(header, rows))
    print(load())


if __name__ == "__main__":
    main()
