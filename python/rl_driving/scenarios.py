"""highway-env's other scenarios as Gymnasium envs: exit, merge, roundabout, u-turn, ...

The ids are exit, merge, roundabout, two-way, u-turn and the intersection's.

Each is configured as highway-env configures it (the same keys and defaults, nested
``observation`` and ``action`` dicts), simulated in Rust. An unknown key or a bad value is a
``ValueError`` naming the key and what is allowed.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
from gymnasium.utils import RecordConstructorArgs

from rl_driving import _native
from rl_driving.highway import DrivingEnv


class ScenarioEnv(DrivingEnv):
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

    @classmethod
    def _new_core(cls, config_json: str) -> Any:
        return _native.ScenarioCore(cls.ENV_ID, config_json)

    @classmethod
    def _default_json(cls) -> str:
        return _native.scenario_default_config(cls.ENV_ID)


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


class IntersectionEnv(ScenarioEnv):
    """highway-env's ``intersection-v0``: cross a four-way intersection with spawned traffic.

    Speed-only actions (SLOWER, IDLE, FASTER); the road gives the horizontal road the right
    of way and makes traffic yield. ``info`` has ``agents_rewards`` and
    ``agents_terminated``, one entry per controlled vehicle. To replay an episode recorded
    with highway-env (``data/golden/intersection_*.json``), pass it to
    ``reset(options={"scene": episode})``: its draws, not the seed's, make the scene and
    the vehicles that enter, and a step that asks for a draw the recording does not have
    is a ``ValueError``.
    """

    ENV_ID = "intersection-v0"


class ConnectedLaneIntersectionEnv(ScenarioEnv):
    """``intersection-v2``: intersection-v0 searching connected lanes for neighbours."""

    ENV_ID = "intersection-v2"


class MultiAgentIntersectionEnv(ScenarioEnv):
    """highway-env's ``intersection-multi-agent-v0``: two controlled vehicles at the crossing.

    Each has its action (a tuple of actions is a step) and its observation (a tuple of
    them); the reward is their mean, the episode ends on any crash or when both arrived.
    """

    ENV_ID = "intersection-multi-agent-v0"


class MultiAgentWrappedIntersectionEnv(ScenarioEnv):
    """``intersection-multi-agent-v1``: multi-agent-v0 in :class:`MultiAgentWrapper`.

    ``gymnasium.make`` adds the wrapper, as highway-env registers the id.
    """

    ENV_ID = "intersection-multi-agent-v1"


class ConnectedLaneMultiAgentIntersectionEnv(ScenarioEnv):
    """``intersection-multi-agent-v2``: multi-agent-v1 searching connected lanes."""

    ENV_ID = "intersection-multi-agent-v2"


class MultiAgentWrapper(gym.Wrapper, RecordConstructorArgs):
    """highway-env's ``MultiAgentWrapper``: each controlled vehicle's reward and end.

    ``step`` returns ``info["agents_rewards"]`` as the reward and
    ``info["agents_terminated"]`` as ``terminated``; ``truncated`` stays one flag.
    """

    def __init__(self, env: gym.Env) -> None:
        gym.Wrapper.__init__(self, env)
        RecordConstructorArgs.__init__(self)

    def step(self, action: Any) -> tuple[Any, Any, Any, bool, dict[str, Any]]:
        """The wrapped env's step, with the tuples as reward and ``terminated``."""
        obs, _, _, truncated, info = super().step(action)
        return obs, info["agents_rewards"], info["agents_terminated"], truncated, info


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
    ("intersection-v0", "IntersectionEnv", None),
    ("intersection-v2", "ConnectedLaneIntersectionEnv", None),
    ("intersection-multi-agent-v0", "MultiAgentIntersectionEnv", None),
    ("intersection-multi-agent-v1", "MultiAgentWrappedIntersectionEnv", None),
    ("intersection-multi-agent-v2", "ConnectedLaneMultiAgentIntersectionEnv", None),
]

# The ids highway-env registers with its MultiAgentWrapper around the env.
WRAPPED = {"intersection-multi-agent-v1", "intersection-multi-agent-v2"}
