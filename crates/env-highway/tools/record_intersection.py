"""Records one highway-env intersection episode with every random draw it made.

Run in a virtual environment outside the repository with the reference installed, one
process per file (intersection-v0 writes its IDM parameters onto the vehicle class)::

    python -m venv /tmp/hwenv && /tmp/hwenv/bin/pip install highway-env==1.12.1 gymnasium==1.4.0
    /tmp/hwenv/bin/python crates/env-highway/tools/record_intersection.py OUT.json \
        --env intersection-v0 --seed 0 --actions random:7

The intersection draws from the env's generator when it makes its scene and after every
step (a vehicle spawned with probability ``spawn_probability``, its entry, exit, position,
speed and IDM exponent). The file lists those draws in the order they were made, for the
reset and for each step apart: the method, its arguments and the value it returned. A
replay hands them back in that order instead of drawing, so it builds the same scenes and
spawns the same vehicles. Then, as ``record_scenario.py``: after the reset and after each
step, every vehicle in road order (with its yielding state), the controlled vehicles'
places in that list, the observation, the reward and its terms, the flags and ``info``.
The replays compare to 1e-6: numpy's vectorised ``arctan2``, ``arcsin``, ``tan`` and
``arctan`` (its SIMD loops on an AVX-512 machine) differ from the C library's in the last
bit for a few percent of arguments. A controlled vehicle braking to a stop can amplify
those bits by about 1e7 a step through its lateral controller, which divides by its
speed: ``intersection_multi_agent_v1_seed43_first11.json`` is that episode's first 11
steps, before its first vehicle stops on the exit (``--max-steps 11``).

Actions are ``random:SEED`` (uniform, from numpy's generator with that seed) or a
comma-separated list, repeated to the episode's end. On the multi-agent ids a step's
action is one per controlled vehicle (random ones drawn in their order; a listed one
given to each), and where highway-env's ``MultiAgentWrapper`` makes the reward and
``terminated`` tuples, they are written as lists.
"""

from __future__ import annotations

import argparse
import json

import gymnasium as gym
import highway_env  # noqa: F401  (registers the ids)
import numpy as np
from gymnasium.utils import seeding
from record_regulation import with_yield
from record_scenario import nested

ACTIONS = "0 SLOWER,1 IDLE,2 FASTER"


class Recording:
    """numpy's Generator, with every draw the intersection makes written down."""

    def __init__(self, generator: np.random.Generator) -> None:
        self._generator = generator
        self.draws: list[dict] = []

    def uniform(self, low=0.0, high=1.0, size=None):
        assert size is None, "the intersection draws one uniform at a time"
        value = self._generator.uniform(low, high)
        self.draws.append(
            {"f": "uniform", "low": float(low), "high": float(high), "value": value}
        )
        return value

    def normal(self, loc=0.0, scale=1.0, size=None):
        assert size is None, "the intersection draws one normal at a time"
        value = self._generator.normal(loc, scale)
        self.draws.append(
            {"f": "normal", "loc": float(loc), "scale": float(scale), "value": value}
        )
        return value

    def integers(self, low, high=None, size=None, **kwargs):
        assert size is None, "the intersection draws one integer at a time"
        value = self._generator.integers(low, high, **kwargs)
        low, high = (0, low) if high is None else (low, high)
        self.draws.append(
            {"f": "integers", "low": int(low), "high": int(high), "value": int(value)}
        )
        return value

    def choice(self, a, size=None, replace=True):
        population = list(a)
        assert population == list(range(len(population))), "a choice among 0..n"
        value = self._generator.choice(a, size=size, replace=replace)
        self.draws.append(
            {
                "f": "choice",
                "n": len(population),
                "size": int(size),
                "replace": bool(replace),
                "value": [int(x) for x in value],
            }
        )
        return value

    def __getattr__(self, name):
        raise AttributeError(f"the recording does not know draws of `{name}`")

    def take(self) -> list[dict]:
        out, self.draws = self.draws, []
        return out


def info_json(info: dict) -> dict:
    return {
        "speed": float(info["speed"]),
        "crashed": bool(info["crashed"]),
        "rewards": {k: float(v) for k, v in info["rewards"].items()},
        "agents_rewards": [float(r) for r in info["agents_rewards"]],
        "agents_terminated": [bool(t) for t in info["agents_terminated"]],
    }


def scene_json(base) -> dict:
    vehicles = base.road.vehicles
    return {
        "vehicles": [with_yield(v) for v in vehicles],
        "controlled": [
            next(k for k, v in enumerate(vehicles) if v is c)
            for c in base.controlled_vehicles
        ],
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out")
    parser.add_argument("--env", default="intersection-v0")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--config", default="{}", help="a config dict, as JSON")
    parser.add_argument("--actions", default="random:0")
    parser.add_argument("--max-steps", type=int, default=60)
    args = parser.parse_args()
    recordings: list[Recording] = []
    original = seeding.np_random

    def recording_np_random(seed=None):
        generator, used = original(seed)
        recordings.append(Recording(generator))
        return recordings[-1], used

    env = gym.make(args.env, config=json.loads(args.config))
    env.action_space.seed(args.seed)
    seeding.np_random = recording_np_random
    obs, info = env.reset(seed=args.seed)
    seeding.np_random = original
    base = env.unwrapped
    draws = next(r for r in recordings if base.np_random is r)
    assert base.road.np_random is draws
    space = env.action_space
    agents = len(space) if isinstance(space, gym.spaces.Tuple) else 0
    if args.actions.startswith("random:"):
        rng = np.random.default_rng(int(args.actions.split(":", 1)[1]))

        def one(_t: int, n: int) -> int:
            return int(rng.integers(n))
    else:
        fixed = [int(a) for a in args.actions.split(",")]

        def one(t: int, _n: int) -> int:
            return fixed[min(t, len(fixed) - 1)]

    def action(t: int):
        if agents:
            return tuple(one(t, int(s.n)) for s in space)
        return one(t, int(space.n))


    config = {
        k: v for k, v in base.config.items() if k not in ("observation", "action")
    }
    doc = {
        "meta": {"gymnasium": gym.__version__, "highway_env": "1.12.1"},
        "about": "intersection episode: the draws of the reset, the scene after it "
        "(vehicles in road order, the controlled ones' places), its observation and "
        f"info; then per policy step: action ({ACTIONS}), the step's draws, "
        "observation, reward, flags, info and the scene after the step",
        "kind": "intersection",
        "env_id": args.env,
        "seed": args.seed,
        "config": json.loads(json.dumps(config, default=float)),
        "observation_config": base.config["observation"],
        "action_config": base.config["action"],
        "reset": {
            "draws": draws.take(),
            **scene_json(base),
            "obs": nested(list(obs)) if isinstance(obs, tuple) else nested(obs),
            "info": info_json(info),
        },
        "steps": [],
    }
    t, done = 0, False
    while not done and t < args.max_steps:
        a = action(t)
        obs, reward, terminated, truncated, info = env.step(a)
        doc["steps"].append(
            {
                "action": list(a) if agents else a,
                "draws": draws.take(),
                "obs": nested(list(obs)) if isinstance(obs, tuple) else nested(obs),
                "reward": [float(r) for r in reward]
                if isinstance(reward, tuple)
                else float(reward),
                "terminated": [bool(x) for x in terminated]
                if isinstance(terminated, tuple)
                else bool(terminated),
                "truncated": bool(truncated),
                "info": info_json(info),
                **scene_json(base),
            }
        )
        # Under MultiAgentWrapper, the env's own end: a crash, or all arrived.
        ended = base._is_terminated() if isinstance(terminated, tuple) else terminated
        t, done = t + 1, ended or truncated
    with open(args.out, "w", encoding="utf-8") as out:
        json.dump(doc, out)
        out.write("\n")
    print(
        f"{args.env} seed {args.seed}: {len(doc['steps'])} steps, "
        f"{sum(len(s['draws']) for s in doc['steps'])} draws in the steps"
    )


if __name__ == "__main__":
    main()
