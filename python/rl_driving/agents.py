"""Agents trained by ``cargo xtask reproduce``, played from Python.

A run folder holds one agent per seed (``results/highway-best/model_seed0/`` and so on): its
network (``model.safetensors``, PyTorch's layout), its settings (``config.json``) and the env
config it was trained on (``env.json``), each with its checksum. ``load_agent`` checks them
and refuses a corrupt or mismatched file; the agent then acts greedily, the network alone, and
``make_env`` builds an env that shows it the observations it was trained on::

    agent = rl_driving.load_agent("results/highway-best/model_seed0")
    env = agent.make_env("rl_driving/highway-v0")
    obs, info = env.reset(seed=0)
    action, _ = agent.predict(obs)
"""

from __future__ import annotations

import json
import os
from typing import Any

import gymnasium as gym
import numpy as np

from rl_driving import _native

# What of the saved env config the network's inputs and outputs depend on.
_INTERFACE = ("observation", "action")


class Agent:
    """A saved DQN agent's greedy policy, with Stable-Baselines3's ``predict``."""

    def __init__(self, path: str | os.PathLike[str]) -> None:
        self.path = os.fspath(path)
        self._core = _native.AgentCore(self.path)
        saved = self._core.env_config_json()
        self.env_config: dict[str, Any] | None = json.loads(saved) if saved else None

    @property
    def obs_dim(self) -> int:
        """Length of one observation (flattened)."""
        return self._core.obs_dim

    @property
    def n_actions(self) -> int:
        """Number of discrete actions."""
        return self._core.n_actions

    @property
    def network(self) -> dict[str, Any]:
        """The network's shape, as a dict.

        Its keys: ``obs_dim``, ``n_actions``, ``hidden_layers``, ``dueling`` and ``encoder``
        (``"Flat"``, or ``{"EgoAttention": {...}}`` with its ``features``,
        ``embedding_layers``, ``heads`` and ``presence_feature``).
        """
        return json.loads(self._core.network_json())

    def tensors(self) -> dict[str, np.ndarray]:
        """Every weight and bias by its name in ``model.safetensors``, in PyTorch's layout."""
        return self._core.tensors()

    def attention(self, observation: np.ndarray) -> np.ndarray | None:
        """The weights the ego gives each vehicle of one observation, ``(heads, vehicles)``.

        Each head's weights sum to 1 and an absent vehicle's is 0; ``None`` for a network
        without an ego attention.
        """
        return self._core.attention(np.asarray(observation, dtype=np.float32))

    def q_values(self, observation: np.ndarray) -> np.ndarray:
        """The action values of one observation or a batch, ``(rows, n_actions)``."""
        return self._core.q_values(np.asarray(observation, dtype=np.float32))

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, None]:
        """The greedy action of an observation, or of each of a batch (as SB3's ``predict``).

        The agent is deterministic and has no recurrent state: ``state`` and ``episode_start``
        are accepted for SB3's signature and ignored, and ``deterministic=False`` is refused.
        """
        if not deterministic:
            raise ValueError("a saved DQN agent acts greedily: deterministic=False is not offered")
        obs = np.asarray(observation, dtype=np.float32)
        actions = self._core.act(obs)
        if obs.size == self.obs_dim:
            return np.asarray(actions[0]), None
        return actions, None

    def make_env(self, env_id: str = "rl_driving/highway-v0", **kwargs: Any) -> gym.Env:
        """``gymnasium.make(env_id)`` with the agent's observation and action settings.

        Other config keys come from ``kwargs["config"]`` (for example another traffic density);
        the observation and action are the agent's, whatever that config says.
        """
        config = dict(kwargs.pop("config", None) or {})
        if self.env_config is not None:
            for key in _INTERFACE:
                if key in self.env_config:
                    config[key] = self.env_config[key]
        return gym.make(env_id, config=config, **kwargs)


def load_agent(path: str | os.PathLike[str]) -> Agent:
    """The agent saved in folder ``path``; ``FileNotFoundError`` or ``ValueError`` says why not."""
    return Agent(path)
