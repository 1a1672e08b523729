"""The ego attention in torch: a saved agent's network gives its values and starts an SB3 policy."""

from __future__ import annotations

import numpy as np
import pytest

torch = pytest.importorskip("torch")
pytest.importorskip("stable_baselines3")

from stable_baselines3 import DQN  # noqa: E402

import rl_driving  # noqa: E402
from rl_driving.sb3_attention import EgoAttentionExtractor, q_network  # noqa: E402


def test_the_saved_network_in_torch_gives_the_agents_values(attention_agent):
    agent = rl_driving.load_agent(attention_agent)
    env = agent.make_env("rl_driving/highway-v0")
    obs, _ = env.reset(seed=2)
    batch = [obs]
    for _ in range(3):
        obs, *_ = env.step(1)
        batch.append(obs)
    batch = np.stack(batch)
    net = q_network(agent)
    with torch.no_grad():
        q = net(torch.from_numpy(batch)).numpy()
        _, weights = net.encoder.encode(torch.from_numpy(batch[:1]))
    np.testing.assert_allclose(q, agent.q_values(batch), rtol=1e-4, atol=1e-5)
    np.testing.assert_allclose(weights[0].numpy(), agent.attention(batch[0]), atol=1e-6)


def test_the_extractor_starts_an_sb3_policy_from_a_saved_agent(attention_agent):
    agent = rl_driving.load_agent(attention_agent)
    env = rl_driving.load_agent(attention_agent).make_env("rl_driving/highway-v0")
    kwargs = {"embedding_layers": [16, 8], "heads": 2}
    model = DQN(
        "MlpPolicy",
        env,
        policy_kwargs={
            "features_extractor_class": EgoAttentionExtractor,
            "features_extractor_kwargs": kwargs,
        },
        learning_starts=10,
        buffer_size=100,
    )
    extractor = model.q_net.features_extractor
    assert extractor.features_dim == 8
    extractor.load_agent(agent)
    obs, _ = env.reset(seed=1)
    encoder = q_network(agent).encoder
    with torch.no_grad():
        x = torch.from_numpy(obs[None])
        np.testing.assert_allclose(extractor(x).numpy(), encoder(x).numpy(), atol=1e-6)
    model.learn(20)
    other = DQN(
        "MlpPolicy",
        env,
        policy_kwargs={
            "features_extractor_class": EgoAttentionExtractor,
            "features_extractor_kwargs": {"embedding_layers": [16, 16], "heads": 2},
        },
    )
    with pytest.raises(ValueError, match="the agent's encoder is"):
        other.q_net.features_extractor.load_agent(agent)
