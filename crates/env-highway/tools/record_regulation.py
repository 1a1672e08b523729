"""Records highway-env's right-of-way decisions (``RegulatedRoad.enforce_road_rules``).

Run in a virtual environment outside the repository with the reference installed::

    python -m venv /tmp/hwenv && /tmp/hwenv/bin/pip install highway-env==1.12.1 gymnasium==1.4.0
    /tmp/hwenv/bin/python crates/env-highway/tools/record_regulation.py \
        data/golden/regulation_intersection.json --seeds 0,1,2,3 --steps 40

intersection-v0 is played with uniform random actions (numpy's generator with the seed);
at every regulation step of its road the file gets every vehicle as
``record_scenario.py`` writes it, with its yielding state, before the rules are enforced,
and each vehicle's target speed and yielding state after. A replay puts the vehicles
before on the intersection's road, enforces the rules and compares.
"""

from __future__ import annotations

import argparse
import json

import gymnasium as gym
import highway_env  # noqa: F401  (registers the ids)
import numpy as np
from highway_env.road.regulation import RegulatedRoad
from record_scenario import vehicle_json


def with_yield(v) -> dict:
    out = vehicle_json(v)
    out["is_yielding"] = bool(getattr(v, "is_yielding", False))
    timer = getattr(v, "yield_timer", None)
    out["yield_timer"] = None if timer is None else int(timer)
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out")
    parser.add_argument("--seeds", default="0,1,2,3")
    parser.add_argument("--steps", type=int, default=40)
    args = parser.parse_args()
    calls = []
    original = RegulatedRoad.enforce_road_rules

    def recording(road):
        before = [with_yield(v) for v in road.vehicles]
        original(road)
        after = [
            {
                "target_speed": float(v.target_speed),
                "is_yielding": bool(getattr(v, "is_yielding", False)),
            }
            for v in road.vehicles
        ]
        calls.append({"seed": seed, "before": before, "after": after})

    RegulatedRoad.enforce_road_rules = recording
    for seed in [int(s) for s in args.seeds.split(",")]:
        env = gym.make("intersection-v0")
        env.reset(seed=seed)
        rng = np.random.default_rng(seed)
        for _ in range(args.steps):
            _, _, terminated, truncated, _ = env.step(
                int(rng.integers(env.action_space.n))
            )
            if terminated or truncated:
                break
    doc = {
        "kind": "regulation",
        "env_id": "intersection-v0",
        "regulation_frequency": RegulatedRoad.REGULATION_FREQUENCY,
        "yield_duration": RegulatedRoad.YIELD_DURATION,
        "calls": calls,
    }
    with open(args.out, "w", encoding="utf-8") as f:
        json.dump(doc, f)
        f.write("\n")
    yielded = sum(a["is_yielding"] for c in calls for a in c["after"])
    print(f"{len(calls)} regulation steps, {yielded} vehicles told to yield")


if __name__ == "__main__":
    main()
