"""Records one highway-env episode as a golden scene (the shape of ``data/golden/highway_*.json``).

Run in a virtual environment outside the repository with the reference installed::

    python -m venv /tmp/hwenv && /tmp/hwenv/bin/pip install highway-env==1.12.1 gymnasium==1.4.0
    /tmp/hwenv/bin/python crates/env-highway/tools/record_highway_scene.py OUT.json \
        --env highway-v0 --seed 0 --config '{"observation": {"type": "TimeToCollision"}}' \
        --actions random:7

The scene right after reset (every vehicle, ego first), then per policy step the action, the
observation, the reward and its components, the flags, and every vehicle's state. Actions
are ``random:SEED`` (uniform, from numpy's generator with that seed) or a comma-separated
list, repeated to the episode's end. Recording with ``--config '{}'`` and ``--actions`` of a
golden file reproduces that file.
"""

from __future__ import annotations

import argparse
import json

import gymnasium as gym
import highway_env  # noqa: F401  (registers the ids)
import numpy as np

ACTIONS = "0 LANE_LEFT,1 IDLE,2 LANE_RIGHT,3 FASTER,4 SLOWER"


def lane(index) -> list:
    return [index[0], index[1], int(index[2])]


def vehicle_json(v) -> dict:
    out = {
        "kind": type(v).__name__,
        "position": [float(x) for x in v.position],
        "heading": float(v.heading),
        "speed": float(v.speed),
        "lane_index": lane(v.lane_index),
        "target_lane_index": lane(v.target_lane_index),
        "target_speed": float(v.target_speed),
        "crashed": bool(v.crashed),
        "check_collisions": bool(v.check_collisions),
    }
    if out["kind"] == "IDMVehicle":
        out.update(
            timer=float(v.timer),
            delta=float(v.DELTA),
            enable_lane_change=bool(v.enable_lane_change),
        )
    else:
        out.update(
            speed_index=int(v.speed_index),
            target_speeds=[float(s) for s in v.target_speeds],
        )
    return out


def state_json(v) -> dict:
    return {
        "position": [float(x) for x in v.position],
        "heading": float(v.heading),
        "speed": float(v.speed),
        "lane": int(v.lane_index[2]),
        "target_lane": int(v.target_lane_index[2]),
        "crashed": bool(v.crashed),
    }


def nested(obs) -> list:
    """The observation in its shape, float32 values widened to float64."""
    return np.asarray(obs, dtype=np.float64).tolist()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out")
    parser.add_argument("--env", default="highway-v0")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--config", default="{}", help="a highway-env config dict, as JSON"
    )
    parser.add_argument("--actions", default="random:0")
    args = parser.parse_args()
    env = gym.make(args.env, config=json.loads(args.config))
    obs, _ = env.reset(seed=args.seed)
    base = env.unwrapped
    if args.actions.startswith("random:"):
        rng = np.random.default_rng(int(args.actions.split(":", 1)[1]))

        def action(_t: int) -> int:
            return int(rng.integers(base.action_space.n))
    else:
        fixed = [int(a) for a in args.actions.split(",")]

        def action(t: int) -> int:
            return fixed[min(t, len(fixed) - 1)]

    config = {
        k: v for k, v in base.config.items() if k not in ("observation", "action")
    }
    doc = {
        "meta": {"gymnasium": gym.__version__, "highway_env": "1.12.1"},
        "about": "scene after reset (vehicles in road order, ego first), then per policy step: "
        f"action ({ACTIONS}), observation, reward, flags and every vehicle's state",
        "env_id": args.env,
        "seed": args.seed,
        "config": json.loads(json.dumps(config, default=float)),
        "observation_config": base.config["observation"],
        "action_config": base.config["action"],
        "vehicles": [vehicle_json(v) for v in base.road.vehicles],
        "initial_obs": nested(obs),
        "steps": [],
    }
    t, done = 0, False
    while not done:
        a = action(t)
        obs, reward, terminated, truncated, info = env.step(a)
        doc["steps"].append(
            {
                "action": a,
                "obs": nested(obs),
                "reward": float(reward),
                "terminated": bool(terminated),
                "truncated": bool(truncated),
                "rewards": {k: float(v) for k, v in info["rewards"].items()},
                "speed": float(info["speed"]),
                "crashed": bool(info["crashed"]),
                "vehicles": [state_json(v) for v in base.road.vehicles],
            }
        )
        t, done = t + 1, terminated or truncated
    with open(args.out, "w") as out:
        json.dump(doc, out)
        out.write("\n")


if __name__ == "__main__":
    main()
