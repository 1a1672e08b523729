"""Episode statistics of highway-env's scenarios: rl_driving against highway-env 1.12.1.

For each id and policy (``random``: uniform actions from ``numpy.random.default_rng``;
``idle``: always IDLE), ``--episodes`` fresh episodes of each env from seeds 0, 1, ...:
mean and standard deviation of the return and of the length, and the crash rate, with the
z-score of each difference (Welch's for the means, the pooled two-proportion test for the
crash rates and, on the intersection, the arrival rates: an episode arrives when a step's
``arrived_reward`` term is set). Both envs draw their scenes from their own generators: the same
distributions, other numbers.

With ``--config`` (a highway-env config dict, as JSON) both envs are made with it; with
several controlled vehicles the rate at which the last of them has crashed by the end of
the episode is compared too (``other_crash_rate``).

Run: ``python python/bench/episode_stats.py --ids merge-v0,roundabout-v0 [--episodes 1000]``
"""

from __future__ import annotations

import argparse
import json
import math

import gymnasium as gym
import highway_env  # noqa: F401  (registers the reference's ids)
import numpy as np

import rl_driving  # noqa: F401  (registers ours)


def episodes(
    env_id: str, policy: str, n: int, config: dict | None = None
) -> dict[str, list[float]]:
    env = gym.make(env_id, **({"config": config} if config else {}))
    rng = np.random.default_rng(12345)
    out: dict[str, list[float]] = {
        "return": [],
        "length": [],
        "crashed": [],
        "arrived": [],
        "other_crashed": [],
    }
    space = env.action_space
    # The multi-agent ids: a tuple of actions, drawn in the agents' order.
    agents = len(space) if isinstance(space, gym.spaces.Tuple) else 0
    actions = int(space[0].n) if agents else int(space.n)

    def act():
        if policy != "random":
            return (1,) * agents if agents else 1
        if agents:
            return tuple(int(rng.integers(actions)) for _ in range(agents))
        return int(rng.integers(actions))

    for seed in range(n):
        env.reset(seed=seed)
        total, length, crashed, arrived, done = 0.0, 0, False, False, False
        while not done:
            _, reward, terminated, truncated, info = env.step(act())
            if isinstance(terminated, tuple):
                # MultiAgentWrapper's: the mean reward; the end when every agent's.
                reward, terminated = float(np.mean(reward)), all(terminated)
            total, length = total + float(reward), length + 1
            crashed = crashed or bool(info["crashed"])
            arrived = arrived or bool(info["rewards"].get("arrived_reward", 0))
            done = terminated or truncated or length >= 1000
        out["return"].append(total)
        out["length"].append(float(length))
        out["crashed"].append(float(crashed))
        out["arrived"].append(float(arrived))
        controlled = env.unwrapped.controlled_vehicles
        if len(controlled) > 1:
            out["other_crashed"].append(float(controlled[-1].crashed))
    env.close()
    return out


def welch(a: list[float], b: list[float]) -> float:
    va, vb = np.var(a, ddof=1) / len(a), np.var(b, ddof=1) / len(b)
    if va + vb == 0:
        return 0.0 if np.mean(a) == np.mean(b) else math.inf
    return float((np.mean(a) - np.mean(b)) / math.sqrt(va + vb))


def proportions(a: list[float], b: list[float]) -> float:
    pa, pb = np.mean(a), np.mean(b)
    p = (sum(a) + sum(b)) / (len(a) + len(b))
    se = math.sqrt(p * (1 - p) * (1 / len(a) + 1 / len(b)))
    return 0.0 if se == 0 else float((pa - pb) / se)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ids", required=True)
    parser.add_argument("--policies", default="random,idle")
    parser.add_argument("--episodes", type=int, default=1000)
    parser.add_argument("--config", default=None, help="a highway-env config dict, as JSON")
    args = parser.parse_args()
    config = json.loads(args.config) if args.config else None
    for env_id in args.ids.split(","):
        for policy in args.policies.split(","):
            ours = episodes(f"rl_driving/{env_id}", policy, args.episodes, config)
            theirs = episodes(env_id, policy, args.episodes, config)
            row = {"id": env_id, "policy": policy, "episodes": args.episodes}
            if config:
                row["config"] = config
            for key in ("return", "length"):
                row[key] = [
                    round(float(np.mean(ours[key])), 4),
                    round(float(np.std(ours[key], ddof=1)), 4),
                    round(float(np.mean(theirs[key])), 4),
                    round(float(np.std(theirs[key], ddof=1)), 4),
                    round(welch(ours[key], theirs[key]), 2),
                ]
            rates = [("crash_rate", "crashed")]
            if env_id.startswith("intersection"):
                rates.append(("arrival_rate", "arrived"))
            if ours["other_crashed"]:
                rates.append(("other_crash_rate", "other_crashed"))
            for name, key in rates:
                row[name] = [
                    round(float(np.mean(ours[key])), 4),
                    round(float(np.mean(theirs[key])), 4),
                    round(proportions(ours[key], theirs[key]), 2),
                ]
            print(json.dumps(row), flush=True)


if __name__ == "__main__":
    main()
