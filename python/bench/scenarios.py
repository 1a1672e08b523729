"""Steps per second of highway-env's scenarios: rl_driving against highway-env 1.12.1, same run.

For each scenario id both envs are made with ``gymnasium.make`` (Gymnasium's default wrappers),
reset with ``seed=0`` and stepped with uniform random actions from
``numpy.random.default_rng(0)``, reset at ``terminated or truncated`` (resets counted in the
time). highway-env gets its own, longer, window (``--slow-seconds``).

On the multi-agent ids a random number is every agent's action, and a
``MultiAgentWrapper`` episode ends when every agent's has ended.

With ``--grayscale``, both observe highway-env's documented CNN setup (a GrayscaleObservation
of four 128 x 64 pictures at 1.75 px/m); ``--ids`` takes highway-v0 and highway-fast-v0 too.

Run: ``python python/bench/scenarios.py [--seconds 2] [--slow-seconds 10] [--repeats 3]``
"""

from __future__ import annotations

import argparse

import gymnasium as gym
import highway_env  # noqa: F401  (registers the reference's ids)
from _timing import fmt, load, measure, table
from single_env import stepper

import rl_driving

GRAYSCALE = {
    "observation": {
        "type": "GrayscaleObservation",
        "observation_shape": (128, 64),
        "stack_size": 4,
        "weights": [0.2989, 0.5870, 0.1140],
        "scaling": 1.75,
    }
}


def bench(env_id: str, seconds: float, repeats: int, config: dict | None = None):
    env = gym.make(env_id, config=config) if config else gym.make(env_id)
    env.reset(seed=0)
    step, n = env.step, getattr(env.action_space, "n", None)
    if isinstance(env.action_space, gym.spaces.Tuple):
        # The multi-agent ids: one random number is every agent's action (its digits in
        # base n), and an episode that MultiAgentWrapper reports per agent ends when
        # every agent's has.
        base, agents = int(env.action_space[0].n), len(env.action_space)

        def step(a: int):
            obs, reward, terminated, truncated, info = env.step(
                tuple(a // base**k % base for k in range(agents))
            )
            done = all(terminated) if isinstance(terminated, tuple) else terminated
            return obs, reward, done, truncated, info

        n = base**agents
    rate = measure(stepper(step, env.reset, int(n)), seconds, repeats)
    env.close()
    return rate


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=2.0)
    parser.add_argument("--slow-seconds", type=float, default=10.0)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--ids", default=",".join(rl_driving._native.scenario_ids()))
    parser.add_argument("--grayscale", action="store_true", help="observe pictures")
    args = parser.parse_args()
    config = GRAYSCALE if args.grayscale else None
    print(f"load before: {load()}")
    rows = []
    for env_id in args.ids.split(","):
        ours = bench(f"rl_driving/{env_id}", args.seconds, args.repeats, config)
        theirs = bench(env_id, args.slow_seconds, 1, config)
        rows.append(
            [
                env_id,
                fmt(ours.median),
                fmt(ours.cpu_median),
                fmt(theirs.median),
                fmt(theirs.cpu_median),
                f"{ours.median / theirs.median:,.0f}x",
            ]
        )
    print(
        table(
            ["env", "ours, steps/s", "per CPU-s", "highway-env", "per CPU-s", "ratio"],
            rows,
        )
    )
    print(f"load after: {load()}")


if __name__ == "__main__":
    main()
