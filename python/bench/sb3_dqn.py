"""End to end: SB3 DQN with the study's Table 3.1 settings on highway-v0, ours against highway-env.

The study's DQN (``learning_rate=5e-4, buffer_size=50000, exploration_fraction=0.1,
exploration_final_eps=0.02, batch_size=32, gamma=0.99``, SB3's other defaults) learns for
``--steps`` steps on ``rl_driving/highway-v0`` and, with ``--peer-steps``, on highway-env's
``highway-v0`` (a few thousand steps, then extrapolated: highway-env takes hours for 50,000).
It prints the wall time, the CPU time, and where the time goes: stepping the env (inside
``VecEnv.step_wait``), SB3's gradient updates (``DQN.train``), and the rest of SB3's loop
(action selection, replay buffer, callbacks). Torch runs on one thread, as the peer figures.

    python python/bench/sb3_dqn.py --steps 50000 --peer-steps 2000

Needs ``stable-baselines3`` (and so torch) and, for the peer, ``highway-env``.
"""

import argparse
import time
from collections.abc import Callable
from typing import Any

import gymnasium as gym
import torch
from stable_baselines3 import DQN
from stable_baselines3.common.vec_env import DummyVecEnv

import rl_driving
from rl_driving.sb3 import VecEnv

TABLE_3_1 = {
    "learning_rate": 5e-4,
    "buffer_size": 50000,
    "exploration_fraction": 0.1,
    "exploration_final_eps": 0.02,
    "batch_size": 32,
    "gamma": 0.99,
}


class Clock:
    """Wall seconds spent inside the wrapped calls."""

    def __init__(self) -> None:
        self.seconds = 0.0

    def wrap(self, f: Callable[..., Any]) -> Callable[..., Any]:
        def timed(*args: Any, **kwargs: Any) -> Any:
            t = time.perf_counter()
            try:
                return f(*args, **kwargs)
            finally:
                self.seconds += time.perf_counter() - t

        return timed


def run(env: Any, steps: int) -> dict[str, float]:
    model = DQN("MlpPolicy", env, seed=0, **TABLE_3_1)
    env_clock, train_clock = Clock(), Clock()
    env.step_wait = env_clock.wrap(env.step_wait)
    model.train = train_clock.wrap(model.train)
    wall, cpu = time.perf_counter(), time.process_time()
    model.learn(total_timesteps=steps)
    wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    return {
        "steps": steps,
        "wall": wall,
        "cpu": cpu,
        "env": env_clock.seconds,
        "train": train_clock.seconds,
        "rest": wall - env_clock.seconds - train_clock.seconds,
    }


def report(name: str, r: dict[str, float], extrapolate_to: int | None = None) -> None:
    rate = r["steps"] / r["wall"]
    print(
        f"{name}: {r['steps']:.0f} steps in {r['wall']:.1f} s wall ({r['cpu']:.1f} s CPU), "
        f"{rate:,.0f} steps/s; env {r['env'] / r['wall']:.0%}, "
        f"SB3 updates {r['train'] / r['wall']:.0%}, rest of SB3 {r['rest'] / r['wall']:.0%}"
    )
    if extrapolate_to:
        hours = extrapolate_to / rate / 3600
        print(f"  extrapolated to {extrapolate_to} steps: {hours:.1f} h")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--steps", type=int, default=50_000)
    parser.add_argument("--peer-steps", type=int, default=0)
    args = parser.parse_args()
    torch.set_num_threads(1)
    print(f"rl_driving {rl_driving.__version__}, torch {torch.__version__}, 1 thread")
    ours = run(VecEnv("rl_driving/highway-v0", n_envs=1), args.steps)
    report("rl_driving/highway-v0", ours)
    if args.peer_steps:
        import highway_env  # noqa: F401  (registers highway-v0)

        peer = run(DummyVecEnv([lambda: gym.make("highway-v0")]), args.peer_steps)
        report("highway-env highway-v0", peer, extrapolate_to=args.steps)
        ratio = (args.steps / ours["wall"]) / (args.peer_steps / peer["wall"])
        print(f"ours is {ratio:,.0f}x faster end to end")


if __name__ == "__main__":
    main()
