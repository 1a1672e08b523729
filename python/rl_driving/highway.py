"""highway-v0 and highway-fast-v0 as Gymnasium envs, configured as highway-env configures them."""

from __future__ import annotations

import copy
import itertools
import json
import os
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from rl_driving import _native
from rl_driving._copy import Copyable
from rl_driving._json import dumps
from rl_driving.views import ActionTypeView, RoadView, SceneViews, VehicleView


def load_scene(source: str | os.PathLike[str] | dict[str, Any]) -> dict[str, Any]:
    """A recorded scene, to start an episode from with ``env.reset(options={"scene": scene})``.

    ``source`` is a path to a JSON file or an already loaded dict. A golden file of
    ``data/golden/`` (``vehicles`` plus the ``config``, ``observation_config`` and
    ``action_config`` it was recorded with, over the defaults of its ``env_id``) also sets
    the configuration; a bare ``{"vehicles": [...]}`` keeps the env's. An intersection
    episode (``data/golden/intersection_*.json``) is a scene made by its recorded draws.
    """
    if isinstance(source, dict):
        scene = source
    else:
        with open(source, encoding="utf-8") as f:
            scene = json.load(f)
    if isinstance(scene, dict) and scene.get("kind") == "intersection":
        return scene
    if not isinstance(scene, dict) or not isinstance(scene.get("vehicles"), list):
        raise ValueError(
            "a scene is a JSON object with `vehicles`, the list of its vehicles, or a "
            'recorded intersection episode (`kind` "intersection")'
        )
    return scene


def _space(parts: tuple[Any, ...]) -> spaces.Space:
    """The observation space the native core describes.

    A ``Box`` from ``(low, high, shape, dtype)``, or for a TupleObservation's
    ``("tuple", [parts])`` a ``Tuple`` of the parts' spaces.
    """
    if isinstance(parts[0], str):
        return spaces.Tuple([_space(p) for p in parts[1]])
    low, high, shape, dtype = parts
    dtype = np.dtype(dtype)
    return spaces.Box(
        low=low.astype(dtype), high=high.astype(dtype), shape=tuple(shape), dtype=dtype
    )


class DrivingEnv(Copyable):
    """What highway-v0 and the other scenarios share.

    A highway-env config dict applied over the id's defaults and checked in Rust, the live
    ``self.config``, resets from a seed, a recorded scene or a config, rendering, the action
    type and the scene views. Subclasses name their id (``ENV_ID``) and how to build their
    native core (:meth:`_new_core`) and read its defaults (:meth:`_default_json`).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 15}  # noqa: RUF012
    ENV_ID = ""

    def __init__(self, config: dict[str, Any] | None = None, render_mode: str | None = None):
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode {render_mode!r} is not supported by {self.ENV_ID}; allowed: None, "
                + ", ".join(repr(m) for m in self.metadata["render_modes"])
            )
        self.render_mode = render_mode
        self._init_kwargs = {"config": copy.deepcopy(config), "render_mode": render_mode}
        self.config: dict[str, Any] = self.default_config()
        if config is not None:
            self._check_dict(config)
            self.config.update(config)
        self._core = self._new_core(dumps(self.config))
        self._adopt_config()
        self._seeded = False

    @classmethod
    def _new_core(cls, config_json: str) -> Any:
        """The native env of this id from a whole config dict in JSON.

        A bad key or value is a ``ValueError`` naming it.
        """
        raise NotImplementedError

    @classmethod
    def _default_json(cls) -> str:
        raise NotImplementedError

    @classmethod
    def default_config(cls) -> dict[str, Any]:
        """The defaults of this env id as a highway-env config dict (a new dict each call)."""
        return json.loads(cls._default_json())

    @staticmethod
    def _check_dict(config: Any) -> None:
        if not isinstance(config, dict):
            raise TypeError(f"config must be a dict, got {type(config).__name__}")

    def configure(self, config: dict[str, Any]) -> None:
        """Update ``self.config`` with ``config`` (checked now; applied at the next reset)."""
        self._check_dict(config)
        merged = {**self.config, **config}
        self._new_core(dumps(merged))  # raises ValueError naming a bad key
        self.config.update(config)

    def _adopt_config(self) -> None:
        """Take the core's whole configuration as the live dict, and its spaces."""
        self.config = json.loads(self._core.config_json())
        self._applied = copy.deepcopy(self.config)
        self.observation_space = _space(self._core.observation_space())
        n = self._core.action_count()
        if self.config.get("action", {}).get("type") == "MultiAgentAction":
            # highway-env's MultiAgentAction: one action per controlled vehicle.
            self.action_space = spaces.Tuple(
                [spaces.Discrete(n) for _ in range(self._core.agent_count())]
            )
        else:
            self.action_space = spaces.Discrete(n)

    def _sync_config(self) -> None:
        """Apply edits made to ``self.config`` since the last reset."""
        if self.config != self._applied:
            self._core.configure(dumps(self.config))
            self._adopt_config()

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """A new scene, drawn or, with ``options={"scene": scene}``, recorded.

        As in highway-env, ``options={"config": {...}}`` configures the env first.
        """
        super().reset(seed=seed)
        options = dict(options or {})
        scene = options.pop("scene", None)
        config = options.pop("config", None)
        if options:
            raise ValueError(f"unknown reset options {sorted(options)}; allowed: config, scene")
        if config is not None:
            self.configure(config)
        self._sync_config()
        if scene is not None:
            obs = self._core.reset_to_scene(dumps(load_scene(scene)))
            self._adopt_config()
        else:
            if seed is None and not self._seeded:
                # Gymnasium's convention: the first reset without a seed draws one at random.
                seed = int(self.np_random.integers(2**63))
            obs = self._core.reset(seed)
        self._seeded = True
        return obs, self._core.info()

    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict[str, Any]]:
        """One decision, ``1 / policy_frequency`` seconds of simulation.

        The ego's action, or with a ``MultiAgentAction`` a tuple of each controlled vehicle's.
        """
        if isinstance(self.action_space, spaces.Tuple):
            return self._core.step_agents([int(a) for a in action])
        return self._core.step(action)

    def render(self) -> np.ndarray | None:
        """The scene seen from above, ``(screen_height, screen_width, 3)`` ``uint8``, headless."""
        if self.render_mode is None:
            gym.logger.warn(
                "render() was called without a render_mode; "
                'make the env with render_mode="rgb_array"'
            )
            return None
        return self._core.render()

    def get_available_actions(self) -> list[Any]:
        """The actions that change something in the current state (highway-env's method).

        With a ``MultiAgentAction``, the tuples of every combination of each vehicle's, as
        highway-env's ``itertools.product`` gives them, in a list.
        """
        if isinstance(self.action_space, spaces.Tuple):
            return list(itertools.product(*self._core.available_actions_per_agent()))
        return self._core.available_actions()

    @property
    def time(self) -> float:
        """Simulated seconds since the reset."""
        return self._core.time()

    @property
    def action_labels(self) -> list[str]:
        """Each action's label, in index order (``DiscreteMetaAction.actions``)."""
        return self._core.action_labels()

    def _views(self) -> SceneViews:
        return SceneViews(self._core.views_json())

    @property
    def vehicle(self) -> VehicleView:
        """The ego vehicle, a read-only snapshot (highway-env's ``env.vehicle``)."""
        return self._views().vehicle

    @property
    def controlled_vehicles(self) -> list[VehicleView]:
        """The vehicles the agent controls: the ego, first, and any others the config adds."""
        return self._views().controlled_vehicles

    @property
    def action_type(self) -> ActionTypeView:
        """The action type: ``actions`` (index to label) and ``actions_indexes``."""
        return ActionTypeView(
            self._core.action_labels(),
            self.config.get("action", {}),
            self.vehicle.target_speeds,
        )

    @property
    def road(self) -> RoadView:
        """The road, a read-only snapshot: ``network``, ``vehicles`` and ``objects``."""
        return self._views().road


class HighwayEnv(DrivingEnv):
    """highway-env's ``highway-v0``: a multi-lane highway, IDM and MOBIL traffic.

    ``config`` is a highway-env config dict (the same keys, nested ``observation`` and
    ``action`` dicts), applied over :meth:`default_config`. Unlike highway-env, an unknown key
    or a bad value raises a ``ValueError`` naming the key and what is allowed.

    ``self.config`` is live: :meth:`configure` and assignments such as
    ``env.unwrapped.config["lanes_count"] = 3`` take effect at the next :meth:`reset`, which
    raises a ``ValueError`` if the dict has become invalid.

    Seeds draw scenes from ChaCha8, not numpy: the same distribution as highway-env, other
    numbers. To start from a scene recorded with highway-env, pass it to
    ``reset(options={"scene": load_scene(path)})``.
    """

    ENV_ID = "highway-v0"

    @classmethod
    def _new_core(cls, config_json: str) -> Any:
        return _native.HighwayCore(config_json)

    @classmethod
    def _default_json(cls) -> str:
        return _native.highway_default_config(cls.ENV_ID)

    def scene(self) -> dict[str, Any]:
        """The current scene in the golden files' ``vehicles`` shape."""
        return {"vehicles": json.loads(self._core.scene_json())}

    def __getstate__(self) -> dict[str, Any]:
        """Pickle the configuration, as ``EzPickle`` envs do: unpickled, it needs a reset."""
        return {"config": copy.deepcopy(self.config), "render_mode": self.render_mode}


class HighwayFastEnv(HighwayEnv):
    """highway-env's ``highway-fast-v0``: 5 Hz simulation, 3 lanes, 20 vehicles, 30 s.

    Only the controlled vehicle checks collisions (``traffic_check_collisions`` false).
    """

    ENV_ID = "highway-fast-v0"
