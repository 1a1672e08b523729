"""Records highway-env's pictures of an episode (``data/golden/frames/<id>/``).

Run in a virtual environment outside the repository with the reference installed::

    python -m venv /tmp/hwenv && /tmp/hwenv/bin/pip install highway-env==1.12.1 gymnasium==1.4.0
    /tmp/hwenv/bin/python crates/env-highway/tools/record_frames.py data/golden/frames \
        --env roundabout-v0 --seed 3 --steps 6

After the reset and after each step (uniform random actions from numpy's generator with the
seed) it writes the ``rgb_array`` frame of ``env.render()`` and the newest frame of a
``GrayscaleObservation`` as PNG files, and in ``frames.json`` the config, the observation's
settings (and the ``config`` it changed, with ``--scaling``) and, per frame, every vehicle (class, position, heading, crashed) and road object
(class, position, heading, crashed, hit) in road order with the ego's place among the
vehicles: what a renderer needs to draw the same picture.
"""

from __future__ import annotations

import argparse
import json
import os

import gymnasium as gym
import highway_env  # noqa: F401  (registers the ids)
import numpy as np
import pygame

GRAYSCALE = {
    "type": "GrayscaleObservation",
    # A tuple: the reference prepends the stack size with `(stack_size,) + shape`.
    "observation_shape": (128, 64),
    "stack_size": 4,
    "weights": [0.2989, 0.5870, 0.1140],
    "scaling": 1.75,
}


def save_png(path: str, image: np.ndarray) -> None:
    """An ``H x W x 3`` or ``H x W`` uint8 array as a PNG file."""
    if image.ndim == 2:
        image = np.repeat(image[..., None], 3, axis=2)
    surface = pygame.surfarray.make_surface(
        np.ascontiguousarray(np.moveaxis(image, 0, 1))
    )
    pygame.image.save(surface, path)


def bodies(env) -> dict:
    road = env.unwrapped.road
    vehicles = [
        {
            "kind": type(v).__name__,
            "position": [float(x) for x in v.position],
            "heading": float(v.heading),
            "crashed": bool(v.crashed),
        }
        for v in road.vehicles
    ]
    objects = [
        {
            "kind": type(o).__name__,
            "position": [float(x) for x in o.position],
            "heading": float(o.heading),
            "crashed": bool(o.crashed),
            "hit": bool(getattr(o, "hit", False)),
        }
        for o in road.objects
    ]
    return {
        "ego": road.vehicles.index(env.unwrapped.vehicle),
        "vehicles": vehicles,
        "objects": objects,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", help="folder that receives <id>/")
    parser.add_argument("--env", required=True)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--steps", type=int, default=6)
    parser.add_argument(
        "--scaling",
        type=float,
        help="the rgb_array frame's scaling (wide lines above 6.7)",
    )
    args = parser.parse_args()
    config = {"offscreen_rendering": True, "observation": GRAYSCALE}
    if args.scaling:
        config["scaling"] = args.scaling
    env = gym.make(args.env, render_mode="rgb_array", config=config)
    name = args.env if not args.scaling else f"{args.env}_scaling{args.scaling:g}"
    folder = os.path.join(args.out, name)
    os.makedirs(folder, exist_ok=True)
    obs, _ = env.reset(seed=args.seed)
    rng = np.random.default_rng(args.seed)
    frames = []
    for step in range(args.steps + 1):
        if step > 0:
            obs, _, terminated, truncated, _ = env.step(
                int(rng.integers(env.action_space.n))
            )
        name = f"s{args.seed}_{step:02d}"
        save_png(os.path.join(folder, f"{name}_rgb.png"), env.render())
        # The observation is C x W x H; a picture is H x W.
        save_png(os.path.join(folder, f"{name}_gray.png"), obs[-1].T)
        frames.append(
            {"name": name, "stack_nonzero": int((obs[:-1] != 0).sum()), **bodies(env)}
        )
        if step > 0 and (terminated or truncated):
            break
    meta_path = os.path.join(folder, "frames.json")
    meta = {"env_id": args.env, "observation": GRAYSCALE, "frames": []}
    if os.path.exists(meta_path):
        with open(meta_path, encoding="utf-8") as f:
            meta = json.load(f)
    if args.scaling:
        meta["config"] = {"scaling": args.scaling}
    meta["frames"] = [
        f for f in meta["frames"] if not f["name"].startswith(f"s{args.seed}_")
    ]
    meta["frames"].extend(frames)
    with open(meta_path, "w", encoding="utf-8") as f:
        json.dump(meta, f, indent=1)
        f.write("\n")


if __name__ == "__main__":
    main()
