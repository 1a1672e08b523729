"""Fast, faithful driving and control environments for Gymnasium, simulated in Rust.

Importing the package registers, in its own namespace:

- ``rl_driving/highway-v0`` and ``rl_driving/highway-fast-v0``: highway-env 1.12.1's
  environments, configured by the same config dicts;
- ``rl_driving/Taxi-v3`` (the deterministic Taxi) and ``rl_driving/Taxi-v4`` (Gymnasium 1.4's
  name, with ``is_rainy`` and ``fickle_passenger``), 200 steps per episode;
- ``rl_driving/CartPole-v1``, 500 steps per episode;
- highway-env's other scenarios: ``rl_driving/exit-v0``, ``exit-v1``, ``merge-v0``,
  ``merge-v1``, ``merge-generic-v0``, ``merge-generic-v1``, ``roundabout-v0``,
  ``roundabout-v1``, ``roundabout-generic-v0``, ``roundabout-generic-v1``, ``two-way-v0``
  (15 steps), ``u-turn-v0``, ``u-turn-v1``, ``intersection-v0``, ``intersection-v2``
  and ``intersection-multi-agent-v0``, ``-v1`` and ``-v2`` (the last two in
  ``MultiAgentWrapper``, as highway-env registers them).

``gymnasium.make("rl_driving:rl_driving/highway-v0")`` imports the package itself, which is what
lets the child processes of ``AsyncVectorEnv`` and SB3's ``SubprocVecEnv`` find the envs.
The highway, scenario and CartPole ids have a native vector env:
``gymnasium.make_vec(id, num_envs, vectorization_mode="vector_entry_point")``.

``rl_driving.train`` trains one seed of a highway experiment as ``cargo xtask reproduce``
does; ``python -m rl_driving.sweep`` runs settings x seeds of one on Ray Tune.
"""

from gymnasium.envs.registration import register, registry

from rl_driving._native import __version__
from rl_driving.agents import Agent, load_agent
from rl_driving.classic import CartPoleEnv, TaxiEnv
from rl_driving.highway import HighwayEnv, HighwayFastEnv, load_scene
from rl_driving.scenarios import SCENARIOS, WRAPPED, MultiAgentWrapper, ScenarioEnv
from rl_driving.training import train
from rl_driving.vector import (
    CartPoleVectorEnv,
    HighwayFastVectorEnv,
    HighwayVectorEnv,
    ScenarioVectorEnv,
)

__all__ = [
    "Agent",
    "CartPoleEnv",
    "CartPoleVectorEnv",
    "HighwayEnv",
    "HighwayFastEnv",
    "HighwayFastVectorEnv",
    "HighwayVectorEnv",
    "MultiAgentWrapper",
    "ScenarioEnv",
    "ScenarioVectorEnv",
    "TaxiEnv",
    "__version__",
    "load_agent",
    "load_scene",
    "train",
]

# (id, entry point, vector entry point, max_episode_steps, reward_threshold), as Gymnasium and
# highway-env register the originals: highway-env sets no step limit (the episode is truncated
# after `duration` seconds by the env itself).
_ENVS = [
    (
        "highway-v0",
        "rl_driving.highway:HighwayEnv",
        "rl_driving.vector:HighwayVectorEnv",
        None,
        None,
    ),
    (
        "highway-fast-v0",
        "rl_driving.highway:HighwayFastEnv",
        "rl_driving.vector:HighwayFastVectorEnv",
        None,
        None,
    ),
    ("Taxi-v3", "rl_driving.classic:TaxiEnv", None, 200, 8),
    ("Taxi-v4", "rl_driving.classic:TaxiEnv", None, 200, 8),
    (
        "CartPole-v1",
        "rl_driving.classic:CartPoleEnv",
        "rl_driving.vector:CartPoleVectorEnv",
        500,
        475.0,
    ),
]

_ENVS += [
    (
        name,
        f"rl_driving.scenarios:{cls}",
        f"rl_driving.vector:{cls.removesuffix('Env')}VectorEnv",
        steps,
        None,
    )
    for name, cls, steps in SCENARIOS
]

for _name, _entry, _vector, _steps, _threshold in _ENVS:
    _id = f"rl_driving/{_name}"
    if _id not in registry:
        register(
            id=_id,
            entry_point=_entry,
            vector_entry_point=_vector,
            max_episode_steps=_steps,
            reward_threshold=_threshold,
            # As highway-env registers its multi-agent -v1 and -v2.
            additional_wrappers=(MultiAgentWrapper.wrapper_spec(),) if _name in WRAPPED else (),
        )
