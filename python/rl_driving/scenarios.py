"""highway-env's other scenarios as Gymnasium envs: exit, merge, roundabout, two-way, u-turn.

Each is configured as highway-env configures it (the same keys and defaults, nested
``observation`` and ``action`` dicts), simulated in Rust. An unknown key or a bad value is a
``ValueError`` naming the key and what is allowed.
"""

from __future__ import annotations

import copy
import json
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from rl_driving import _native
from rl_driving._copy import Copyable
from rl_driving._json import dumps
from rl_driving.highway import _box, load_scene
from rl_driving.views import ActionTypeView, RoadView, SceneViews, VehicleView


class ScenarioEnv(Copyable):
    """One of highway-env's scenarios; subclasses name the id (``ENV_ID``).

    ``self.config`` is live, as in :class:`rl_driving.HighwayEnv`: :meth:`configure` and
    assignments take effect at the next :meth:`reset`. Seeds draw scenes from ChaCha8, not
    numpy: the same distributions as highway-env, other numbers. To start from a scene
    recorded with highway-env (``data/golden/scenario_*.json``), pass it to
    ``reset(options={"scene": scene})``. ``vehicle``, ``controlled_vehicles`` and ``road``
    (its ``network`` of straight, sine and circular lanes, its ``vehicles`` and its
    ``objects``) are read-only snapshots of the scene, as for highway-v0;
    ``render_mode="rgb_array"`` draws it from above, curved lanes included.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 15}  # noqa: RUF012
    ENV_ID = ""

    def __init__(self, config: dict[str, Any] | None = None, render_mode: str | None = None):
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode {render_mode!r} is not supported by {self.ENV_ID}; "
                "allowed: None, 'rgb_array'"
            )
        self.render_mode = render_mode
        self._init_kwargs = {"config": copy.deepcopy(config), "render_mode": render_mode}
        self.config: dict[str, Any] = self.default_config()
        if config is not None:
            self._check_dict(config)
            self.config.update(config)
        self._core = _native.ScenarioCore(self.ENV_ID, dumps(self.config))
        self._adopt_config()
        self._seeded = False

    @classmethod
    def default_config(cls) -> dict[str, Any]:
        """The defaults of this env id as a highway-env config dict (a new dict each call)."""
        return json.loads(_native.scenario_default_config(cls.ENV_ID))

    @staticmethod
    def _check_dict(config: Any) -> None:
        if not isinstance(config, dict):
            raise TypeError(f"config must be a dict, got {type(config).__name__}")

    def configure(self, config: dict[str, Any]) -> None:
        """Update ``self.config`` with ``config`` (checked now; applied at the next reset)."""
        self._check_dict(config)
        merged = {**self.config, **config}
        _native.ScenarioCore(self.ENV_ID, dumps(merged))  # raises ValueError naming a bad key
        self.config.update(config)

    def _adopt_config(self) -> None:
        self.config = json.loads(self._core.config_json())
        self._applied = copy.deepcopy(self.config)
        self.observation_space = _box(self._core.observation_space())
        self.action_space = spaces.Discrete(self._core.action_count())

    def _sync_config(self) -> None:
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
                seed = int(self.np_random.integers(2**63))
            obs = self._core.reset(seed)
        self._seeded = True
        return obs, self._core.info()

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """One decision of the ego, ``1 / policy_frequency`` seconds of simulation."""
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

    @property
    def time(self) -> float:
        """Simulated seconds since the reset."""
        return self._core.time()

    @property
    def action_labels(self) -> list[str]:
        """Each action's label, in index order (``DiscreteMetaAction.actions``)."""
        return self._core.action_labels()

    @property
    def action_type(self) -> ActionTypeView:
        """The action type: ``actions`` (index to label) and ``actions_indexes``."""
        return ActionTypeView(
            self._core.action_labels(),
            self.config.get("action", {}),
            self._core.target_speeds(),
        )

    def get_available_actions(self) -> list[int]:
        """The actions that change something in the current state (highway-env's method)."""
        return self._core.available_actions()

    def _views(self) -> SceneViews:
        return SceneViews(self._core.views_json())

    @property
    def vehicle(self) -> VehicleView:
        """The ego vehicle, a read-only snapshot (highway-env's ``env.vehicle``)."""
        return self._views().vehicle

    @property
    def controlled_vehicles(self) -> list[VehicleView]:
        """The vehicles the agent controls: the ego alone."""
        return self._views().controlled_vehicles

    @property
    def road(self) -> RoadView:
        """The road, a read-only snapshot: ``network``, ``vehicles`` and ``objects``."""
        return self._views().road


class ExitEnv(ScenarioEnv):
    """highway-env's ``exit-v0``: take the exit of a six-lane highway (``info["is_success"]``)."""

    ENV_ID = "exit-v0"


class ConnectedLaneExitEnv(ScenarioEnv):
    """``exit-v1``: exit-v0 searching connected lanes for neighbours."""

    ENV_ID = "exit-v1"


class MergeEnv(ScenarioEnv):
    """highway-env's ``merge-v0``: a highway joined by a ramp that ends at an obstacle."""

    ENV_ID = "merge-v0"


class ConnectedLaneMergeEnv(ScenarioEnv):
    """``merge-v1``: merge-v0 searching connected lanes for neighbours."""

    ENV_ID = "merge-v1"


class MergeGenericEnv(ScenarioEnv):
    """``merge-generic-v0``: merge-v0 with the lanes, traffic and segment lengths as keys."""

    ENV_ID = "merge-generic-v0"


class ConnectedLaneMergeGenericEnv(ScenarioEnv):
    """``merge-generic-v1``: merge-generic-v0 searching connected lanes for neighbours."""

    ENV_ID = "merge-generic-v1"


class RoundaboutEnv(ScenarioEnv):
    """highway-env's ``roundabout-v0``: a two-lane roundabout with routed traffic."""

    ENV_ID = "roundabout-v0"


class ConnectedLaneRoundaboutEnv(ScenarioEnv):
    """``roundabout-v1``: roundabout-v0 searching connected lanes for neighbours."""

    ENV_ID = "roundabout-v1"


class RoundaboutGenericEnv(ScenarioEnv):
    """``roundabout-generic-v0``: roundabout-v0 with the ring's lanes and radius as keys."""

    ENV_ID = "roundabout-generic-v0"


class ConnectedLaneRoundaboutGenericEnv(ScenarioEnv):
    """``roundabout-generic-v1``: roundabout-generic-v0 searching connected lanes."""

    ENV_ID = "roundabout-generic-v1"


class TwoWayEnv(ScenarioEnv):
    """highway-env's ``two-way-v0``: overtaking with oncoming traffic (15 steps)."""

    ENV_ID = "two-way-v0"


class UTurnEnv(ScenarioEnv):
    """highway-env's ``u-turn-v0``: overtaking through a U-turn."""

    ENV_ID = "u-turn-v0"


class ConnectedLaneUTurnEnv(ScenarioEnv):
    """``u-turn-v1``: u-turn-v0 searching connected lanes for neighbours."""

    ENV_ID = "u-turn-v1"


# (id, class name, max_episode_steps) as highway-env registers them.
SCENARIOS = [
    ("exit-v0", "ExitEnv", None),
    ("exit-v1", "ConnectedLaneExitEnv", None),
    ("merge-v0", "MergeEnv", None),
    ("merge-v1", "ConnectedLaneMergeEnv", None),
    ("merge-generic-v0", "MergeGenericEnv", None),
    ("merge-generic-v1", "ConnectedLaneMergeGenericEnv", None),
    ("roundabout-v0", "RoundaboutEnv", None),
    ("roundabout-v1", "ConnectedLaneRoundaboutEnv", None),
    ("roundabout-generic-v0", "RoundaboutGenericEnv", None),
    ("roundabout-generic-v1", "ConnectedLaneRoundaboutGenericEnv", None),
    ("two-way-v0", "TwoWayEnv", 15),
    ("u-turn-v0", "UTurnEnv", None),
    ("u-turn-v1", "ConnectedLaneUTurnEnv", None),
]
