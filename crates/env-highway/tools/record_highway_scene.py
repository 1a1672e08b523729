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

With several controlled vehicles (``controlled_vehicles``), each step also has
``agents_rewards`` and ``agents_terminated``: for each controlled vehicle, highway-env's own
``_reward`` and ``_is_terminated`` with that vehicle first among ``controlled_vehicles``. With
a ``MultiAgentAction`` an action is a list, one per vehicle (``random:SEED`` draws each; in
a fixed list ``a/b`` gives vehicle 0 ``a`` and vehicle 1 ``b``), and a
MultiAgentObservation's tuple is recorded as a list of each vehicle's observation.

``--max-steps N`` stops after N steps. A vehicle whose speed crosses zero steers through
a controller that divides by its speed, which amplifies the last-bit differences between
numpy's vectorised ``arctan``/``arcsin`` and the C library's by about ten a frame:
``highway_highway_fast_v0_ma3_ttc_seed76_first11.json`` is its episode's first 11 steps,
before traffic vehicle 14, braking behind a crash, starts to roll backwards.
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
    """The observation in its shape (a tuple as the list of its parts), float32 widened."""
    if isinstance(obs, tuple):
        return [nested(part) for part in obs]
    return np.asarray(obs, dtype=np.float64).tolist()


def agents(base, action) -> tuple[list, list]:
    """Each controlled vehicle's reward and end, as the env computes the first one's."""
    controlled = list(base.controlled_vehicles)
    rewards, terminated = [], []
    for v in controlled:
        base.controlled_vehicles = [v] + [u for u in controlled if u is not v]
        rewards.append(float(base._reward(action)))
        terminated.append(bool(base._is_terminated()))
    base.controlled_vehicles = controlled
    return rewards, terminated


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out")
    parser.add_argument("--env", default="highway-v0")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--config", default="{}", help="a highway-env config dict, as JSON"
    )
    parser.add_argument("--actions", default="random:0")
    parser.add_argument("--max-steps", type=int, default=None)
    args = parser.parse_args()
    env = gym.make(args.env, config=json.loads(args.config))
    obs, _ = env.reset(seed=args.seed)
    base = env.unwrapped
    multi = isinstance(base.action_space, gym.spaces.Tuple)
    if args.actions.startswith("random:"):
        rng = np.random.default_rng(int(args.actions.split(":", 1)[1]))

        def action(_t: int):
            if multi:
                return tuple(int(rng.integers(s.n)) for s in base.action_space.spaces)
            return int(rng.integers(base.action_space.n))
    else:
        fixed = [tuple(int(b) for b in a.split("/")) for a in args.actions.split(",")]

        def action(t: int):
            a = fixed[min(t, len(fixed) - 1)]
            return a if multi else a[0]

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
    while not done and (args.max_steps is None or t < args.max_steps):
        a = action(t)
        obs, reward, terminated, truncated, info = env.step(a)
        step = {}
        if len(base.controlled_vehicles) > 1:
            step["agents_rewards"], step["agents_terminated"] = agents(base, a)
        doc["steps"].append(
            {
                "action": list(a) if multi else a,
                **step,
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
