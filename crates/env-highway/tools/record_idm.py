"""Records highway-env's IDM under an env's changed parameters (``data/golden/idm_*.json``).

Run in a fresh process, in a virtual environment outside the repository with the reference
installed (the intersection writes its parameters onto the ``IDMVehicle`` class, so they
would leak into envs made later in the same process)::

    python -m venv /tmp/hwenv && /tmp/hwenv/bin/pip install highway-env==1.12.1 gymnasium==1.4.0
    /tmp/hwenv/bin/python crates/env-highway/tools/record_idm.py \
        data/golden/idm_intersection.json --seeds 0,1,2,3,4,5

For each seed, intersection-v0 is reset and played a few random steps; at each step every
vehicle is written as ``record_scenario.py`` writes it, with the vehicle ahead of it on its
lane and its IDM acceleration and desired gap behind that one, computed by an
``IDMVehicle`` with the parameters the env set (also written).
"""

from __future__ import annotations

import argparse
import json

import gymnasium as gym
import highway_env  # noqa: F401  (registers the ids)
import numpy as np
from highway_env.vehicle.behavior import IDMVehicle
from record_scenario import vehicle_json


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out")
    parser.add_argument("--seeds", default="0,1,2,3,4,5")
    parser.add_argument("--steps", type=int, default=6)
    args = parser.parse_args()
    scenes = []
    for seed in [int(s) for s in args.seeds.split(",")]:
        env = gym.make("intersection-v0")
        env.reset(seed=seed)
        rng = np.random.default_rng(seed)
        for _ in range(args.steps):
            road = env.unwrapped.road
            vehicles = list(road.vehicles)
            rows = []
            for v in vehicles:
                front, _ = road.neighbour_vehicles(v, v.lane_index)
                reasoner = v if isinstance(v, IDMVehicle) else None
                row = {"front": None if front is None else vehicles.index(front)}
                if reasoner is not None:
                    row["acceleration"] = float(reasoner.acceleration(v, front))
                    if front is not None:
                        row["desired_gap"] = float(reasoner.desired_gap(v, front))
                rows.append(row)
            scenes.append(
                {
                    "seed": seed,
                    "vehicles": [vehicle_json(v) for v in vehicles],
                    "idm": rows,
                }
            )
            _, _, terminated, truncated, _ = env.step(
                int(rng.integers(env.action_space.n))
            )
            if terminated or truncated:
                break
    doc = {
        "kind": "idm",
        "env_id": "intersection-v0",
        "params": {
            "comfort_acc_max": float(IDMVehicle.COMFORT_ACC_MAX),
            "comfort_acc_min": float(IDMVehicle.COMFORT_ACC_MIN),
            "distance_wanted": float(IDMVehicle.DISTANCE_WANTED),
        },
        "scenes": scenes,
    }
    with open(args.out, "w", encoding="utf-8") as f:
        json.dump(doc, f)
        f.write("\n")
    with_front = sum(r["front"] is not None for s in scenes for r in s["idm"])
    print(f"{len(scenes)} scenes, {with_front} vehicles with one ahead")


if __name__ == "__main__":
    main()
