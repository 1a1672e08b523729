"""Records one highway-env scenario episode as a golden scene (``data/golden/scenario_*.json``).

Run in a virtual environment outside the repository with the reference installed::

    python -m venv /tmp/hwenv && /tmp/hwenv/bin/pip install highway-env==1.12.1 gymnasium==1.4.0
    /tmp/hwenv/bin/python crates/env-highway/tools/record_scenario.py OUT.json \
        --env merge-v0 --seed 0 --actions random:7

The scene right after reset (every vehicle in road order with its lanes, route and IDM
state, and every road object), then per policy step the action, the observation, the
reward and its terms, the flags, and the state of every vehicle and object. Lanes are
``[from, to, id]`` with the network's node names; a route's step has ``null`` for any lane.
Actions are ``random:SEED`` (uniform, from numpy's generator with that seed) or a
comma-separated list, repeated to the episode's end; ``--max-steps`` bounds an episode
that has no time limit.
"""

from __future__ import annotations

import argparse
import json

import gymnasium as gym
import highway_env  # noqa: F401  (registers the ids)
import numpy as np
from highway_env.vehicle.behavior import IDMVehicle
from highway_env.vehicle.controller import MDPVehicle

ACTIONS = "0 LANE_LEFT,1 IDLE,2 LANE_RIGHT,3 FASTER,4 SLOWER"


def lane(index) -> list:
    return [index[0], index[1], None if index[2] is None else int(index[2])]


def vehicle_json(v) -> dict:
    out = {
        "kind": type(v).__name__,
        "position": [float(x) for x in v.position],
        "heading": float(v.heading),
        "speed": float(v.speed),
        "lane_index": lane(v.lane_index),
        "target_lane_index": lane(v.target_lane_index),
        "target_speed": float(v.target_speed),
        "route": None if v.route is None else [lane(r) for r in v.route],
        "crashed": bool(v.crashed),
        "check_collisions": bool(v.check_collisions),
    }
    if isinstance(v, IDMVehicle):
        out.update(
            timer=float(v.timer),
            delta=float(v.DELTA),
            enable_lane_change=bool(v.enable_lane_change),
        )
    elif isinstance(v, MDPVehicle):
        out.update(
            speed_index=int(v.speed_index),
            target_speeds=[float(s) for s in v.target_speeds],
        )
    return out


def object_json(o) -> dict:
    return {
        "kind": type(o).__name__,
        "position": [float(x) for x in o.position],
        "heading": float(o.heading),
        "speed": float(o.speed),
        "lane_index": lane(o.lane_index),
        "crashed": bool(o.crashed),
        "hit": bool(o.hit),
    }


def state_json(v) -> dict:
    out = {
        "position": [float(x) for x in v.position],
        "heading": float(v.heading),
        "speed": float(v.speed),
        "lane_index": lane(v.lane_index),
        "target_lane_index": lane(v.target_lane_index),
        "target_speed": float(v.target_speed),
        "crashed": bool(v.crashed),
    }
    if isinstance(v, IDMVehicle):
        out["timer"] = float(v.timer)
    return out


def nested(obs):
    """The observation in its shape, float32 values widened to float64 (NaN as null)."""
    if isinstance(obs, list):
        return [nested(x) for x in obs]
    if isinstance(obs, np.ndarray):
        return nested(obs.astype(np.float64).tolist())
    return None if np.isnan(obs) else float(obs)


def number(x) -> float:
    return float(x)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out")
    parser.add_argument("--env", default="merge-v0")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--config", default="{}", help="a config dict, as JSON")
    parser.add_argument("--actions", default="random:0")
    parser.add_argument("--max-steps", type=int, default=60)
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
        "about": "scenario scene after reset (vehicles in road order, then road objects), "
        f"then per policy step: action ({ACTIONS}), observation, reward and its terms, "
        "flags, and every vehicle's and object's state",
        "env_id": args.env,
        "seed": args.seed,
        "config": json.loads(json.dumps(config, default=float)),
        "observation_config": base.config["observation"],
        "action_config": base.config["action"],
        "ego": base.road.vehicles.index(base.vehicle),
        "vehicles": [vehicle_json(v) for v in base.road.vehicles],
        "objects": [object_json(o) for o in base.road.objects],
        "initial_obs": nested(obs),
        "steps": [],
    }
    t, done = 0, False
    while not done and t < args.max_steps:
        a = action(t)
        obs, reward, terminated, truncated, info = env.step(a)
        doc["steps"].append(
            {
                "action": a,
                "obs": nested(obs),
                "reward": float(reward),
                "terminated": bool(terminated),
                "truncated": bool(truncated),
                "rewards": {k: number(v) for k, v in info["rewards"].items()},
                "speed": float(info["speed"]),
                "crashed": bool(info["crashed"]),
                **(
                    {"is_success": bool(info["is_success"])}
                    if "is_success" in info
                    else {}
                ),
                "vehicles": [state_json(v) for v in base.road.vehicles],
                "objects": [
                    {"crashed": bool(o.crashed), "hit": bool(o.hit)}
                    for o in base.road.objects
                ],
            }
        )
        t, done = t + 1, terminated or truncated
    with open(args.out, "w") as out:
        json.dump(doc, out)
        out.write("\n")


if __name__ == "__main__":
    main()
