"""The ego-attention encoder in PyTorch: an SB3 features extractor that loads saved agents.

agent-dqn's ego-attention network (rl-agents' ``EgoAttentionNetwork``, Leurent and Mercat 2019)
reads a Kinematics observation as rows of vehicles, the ego first: an embedding MLP for the
ego's row and one for every other row, keys and values of every row, the ego's query, heads
over a softmax in which absent vehicles (presence below 0.5) are masked, and a last map
averaged with the ego's embedding. :class:`EgoAttentionExtractor` is that encoder for SB3's
``features_extractor_class``, with the same parameter names as the saved ``model.safetensors``,
so a network trained by ``cargo xtask reproduce`` starts an SB3 policy::

    from stable_baselines3 import DQN
    from rl_driving.sb3_attention import EgoAttentionExtractor

    env = gym.make("rl_driving/highway-v0", config={"observation": {
        "type": "Kinematics", "vehicles_count": 15, "see_behind": True,
        "features": ["presence", "x", "y", "vx", "vy", "cos_h", "sin_h"]}})
    model = DQN("MlpPolicy", env, policy_kwargs={
        "features_extractor_class": EgoAttentionExtractor,
        "features_extractor_kwargs": {"embedding_layers": [64, 64], "heads": 2}})

    agent = rl_driving.load_agent("results/run/model_seed0")
    model.q_net.features_extractor.load_agent(agent)

:func:`q_network` builds the whole saved network (the encoder and its towers) as a torch module
whose Q-values are the agent's. Needs torch and, for the extractor, stable-baselines3; neither
is a dependency of the package.
"""

from __future__ import annotations

import itertools
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from torch import nn

from rl_driving.agents import Agent


class _Embedding(nn.Module):
    """An MLP with a ReLU after every layer (``layers.0``, ``layers.1``, ...)."""

    def __init__(self, widths: list[int]):
        super().__init__()
        self.layers = nn.ModuleList(nn.Linear(a, b) for a, b in itertools.pairwise(widths))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """The last layer's output, after its ReLU."""
        for layer in self.layers:
            x = torch.relu(layer(x))
        return x


class _EgoAttention(nn.Module):
    """The ego's query over every row's key and value, heads side by side, then ``combine``."""

    def __init__(self, size: int, heads: int):
        super().__init__()
        self.heads = heads
        self.value_all = nn.Linear(size, size, bias=False)
        self.key_all = nn.Linear(size, size, bias=False)
        self.query_ego = nn.Linear(size, size, bias=False)
        self.attention_combine = nn.Linear(size, size, bias=False)

    def forward(
        self, ego: torch.Tensor, every: torch.Tensor, absent: torch.Tensor
    ) -> tuple[torch.Tensor, torch.Tensor]:
        batch, n, size = every.shape
        d = size // self.heads

        def split(t: torch.Tensor) -> torch.Tensor:
            return t.view(batch, -1, self.heads, d).transpose(1, 2)

        q = split(self.query_ego(ego))
        k, v = split(self.key_all(every)), split(self.value_all(every))
        scores = (q @ k.transpose(-2, -1)) / d**0.5
        weights = torch.softmax(scores.masked_fill(absent.view(batch, 1, 1, n), -1e9), dim=-1)
        heads = (weights @ v).transpose(1, 2).reshape(batch, size)
        return (self.attention_combine(heads) + ego) / 2, weights.view(batch, self.heads, n)


class EgoAttentionEncoder(nn.Module):
    """Rows of ``features`` values, the ego's first, to ``embedding_layers[-1]`` features."""

    def __init__(
        self,
        features: int,
        embedding_layers: list[int],
        heads: int,
        presence_feature: int = 0,
    ):
        super().__init__()
        widths = [features, *embedding_layers]
        if embedding_layers[-1] % heads:
            raise ValueError(
                f"heads must divide the feature size {embedding_layers[-1]}, got {heads}"
            )
        if not 0 <= presence_feature < features:
            raise ValueError(f"presence_feature must be below {features}, got {presence_feature}")
        self.features = features
        self.presence_feature = presence_feature
        self.ego_embedding = _Embedding(widths)
        self.others_embedding = _Embedding(widths)
        self.attention_layer = _EgoAttention(embedding_layers[-1], heads)

    def encode(self, obs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """The encoding ``(batch, E)`` and the attention weights ``(batch, heads, rows)``."""
        x = obs.reshape(obs.shape[0], -1, self.features)
        absent = x[:, :, self.presence_feature] < 0.5
        ego = self.ego_embedding(x[:, 0])
        every = torch.cat([ego.unsqueeze(1), self.others_embedding(x[:, 1:])], dim=1)
        return self.attention_layer(ego, every, absent)

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        """The encoding ``(batch, E)``."""
        return self.encode(obs)[0]


def _encoder_shape(agent: Agent) -> dict[str, Any]:
    encoder = agent.network["encoder"]
    if not isinstance(encoder, dict) or "EgoAttention" not in encoder:
        raise ValueError(f"{agent.path}: the agent's network has no ego attention ({encoder!r})")
    return encoder["EgoAttention"]


def _load(module: nn.Module, tensors: dict[str, np.ndarray], prefix: str = "") -> None:
    """Saved tensors into ``module``'s parameters of the same names (after ``prefix``)."""
    state = {
        name: torch.from_numpy(np.array(tensors[prefix + name])) for name in module.state_dict()
    }
    module.load_state_dict(state)


class EgoAttentionExtractor(BaseFeaturesExtractor):
    """SB3's features extractor of the ego attention: a Kinematics observation to its encoding.

    The observation space is ``(vehicles, features)`` (Kinematics) or flat, with ``features``
    given. ``features_dim`` is the last embedding width.
    """

    def __init__(
        self,
        observation_space: gym.spaces.Box,
        embedding_layers: list[int] | tuple[int, ...] = (64, 64),
        heads: int = 2,
        presence_feature: int = 0,
        features: int | None = None,
    ):
        shape = observation_space.shape
        if features is None:
            if len(shape) != 2:
                raise ValueError(
                    f"an observation space of shape {shape}: give `features` (values per "
                    "vehicle) for a flat one"
                )
            features = shape[-1]
        if int(np.prod(shape)) % features:
            raise ValueError(f"features={features} does not divide the observation's shape {shape}")
        super().__init__(observation_space, features_dim=list(embedding_layers)[-1])
        self.encoder = EgoAttentionEncoder(
            features, list(embedding_layers), heads, presence_feature
        )

    def forward(self, observations: torch.Tensor) -> torch.Tensor:
        """The encoding of a batch of observations, ``(batch, features_dim)``."""
        return self.encoder(observations)

    def load_agent(self, agent: Agent) -> None:
        """Loads a saved agent's encoder weights; refused if its encoder has another shape."""
        shape = _encoder_shape(agent)
        mine = {
            "features": self.encoder.features,
            "embedding_layers": [layer.out_features for layer in self.encoder.ego_embedding.layers],
            "heads": self.encoder.attention_layer.heads,
            "presence_feature": self.encoder.presence_feature,
        }
        if shape != mine:
            raise ValueError(
                f"{agent.path}: the agent's encoder is {shape}, this extractor's {mine}"
            )
        _load(self.encoder, agent.tensors())


class _Tower(nn.Module):
    def __init__(self, widths: list[int]):
        super().__init__()
        self.layers = nn.ModuleList(nn.Linear(a, b) for a, b in itertools.pairwise(widths))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        for layer in self.layers[:-1]:
            x = torch.relu(layer(x))
        return self.layers[-1](x)


class SavedQNetwork(nn.Module):
    """A saved agent's whole network in torch: the encoder, then its tower or dueling towers."""

    def __init__(self, agent: Agent):
        super().__init__()
        net = agent.network
        shape = _encoder_shape(agent)
        self.encoder = EgoAttentionEncoder(
            shape["features"], shape["embedding_layers"], shape["heads"], shape["presence_feature"]
        )
        widths = [shape["embedding_layers"][-1], *net["hidden_layers"]]
        self.dueling = net["dueling"]
        names = ("advantage", "value") if self.dueling else ("q",)
        outputs = (net["n_actions"], 1) if self.dueling else (net["n_actions"],)
        self.towers = nn.ModuleDict(
            {name: _Tower([*widths, out]) for name, out in zip(names, outputs, strict=True)}
        )
        tensors = agent.tensors()
        _load(self.encoder, tensors)
        for name, tower in self.towers.items():
            # A tower's layers are `q.0.weight`, `q.0.bias`, ... in the saved file.
            _load(tower.layers, tensors, prefix=f"{name}.")

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        """The action values of a batch of observations, ``(batch, n_actions)``."""
        x = self.encoder(obs)
        if self.dueling:
            a, v = self.towers["advantage"](x), self.towers["value"](x)
            return v + a - a.mean(dim=1, keepdim=True)
        return self.towers["q"](x)


def q_network(agent: Agent) -> SavedQNetwork:
    """The agent's ego-attention network as a torch module: the same Q-values, to fine-tune."""
    return SavedQNetwork(agent)
