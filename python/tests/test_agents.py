"""Saved agents from Python: the checks on loading, greedy actions, and the agent's env."""

from __future__ import annotations

import json
import pathlib
import shutil
import struct

import numpy as np
import pytest

import rl_driving

AGENT = pathlib.Path(__file__).parent / "data" / "agent"


def numpy_q_values(folder: pathlib.Path, obs: np.ndarray) -> np.ndarray:
    """The dueling network's action values computed here from the safetensors file alone."""
    raw = (folder / "model.safetensors").read_bytes()
    (length,) = struct.unpack("<Q", raw[:8])
    header = json.loads(raw[8 : 8 + length])
    body = raw[8 + length :]

    def tensor(name: str) -> np.ndarray:
        spec = header[name]
        start, end = spec["data_offsets"]
        return np.frombuffer(body[start:end], dtype=np.float32).reshape(spec["shape"])

    def tower(prefix: str, x: np.ndarray) -> np.ndarray:
        layers = sorted({int(k.split(".")[1]) for k in header if k.startswith(prefix + ".")})
        for i in layers:
            # PyTorch's nn.Linear layout: weight is (out, in).
            x = x @ tensor(f"{prefix}.{i}.weight").T + tensor(f"{prefix}.{i}.bias")
            if i != layers[-1]:
                x = np.maximum(x, 0.0)
        return x

    x = obs.reshape(-1, 25).astype(np.float32)
    advantage, value = tower("advantage", x), tower("value", x)
    return value + advantage - advantage.mean(axis=1, keepdims=True)


def test_the_agent_acts_greedily_on_the_values_of_its_saved_network():
    agent = rl_driving.load_agent(AGENT)
    assert (agent.obs_dim, agent.n_actions) == (25, 5)
    env = agent.make_env("rl_driving/highway-fast-v0")
    obs, _ = env.reset(seed=3)
    batch = [obs]
    for _ in range(5):
        action, state = agent.predict(obs)
        assert state is None and action.shape == () and 0 <= int(action) < 5
        obs, *_ = env.step(int(action))
        batch.append(obs)
    batch = np.stack(batch)
    q = agent.q_values(batch)
    np.testing.assert_allclose(q, numpy_q_values(AGENT, batch), rtol=1e-5, atol=1e-6)
    actions, _ = agent.predict(batch)
    assert actions.shape == (6,)
    np.testing.assert_array_equal(actions, np.argmax(q, axis=1))


def test_the_agent_s_env_takes_its_observation_whatever_the_config_says():
    agent = rl_driving.load_agent(AGENT)
    assert agent.env_config is not None
    env = agent.make_env(
        "rl_driving/highway-v0",
        config={"observation": {"type": "OccupancyGrid"}, "vehicles_density": 1.5},
    )
    assert env.observation_space.shape == (5, 5)
    assert env.unwrapped.config["vehicles_density"] == 1.5
    assert env.unwrapped.config["observation"]["type"] == "Kinematics"


def test_bad_observations_and_options_are_refused_with_the_reason():
    agent = rl_driving.load_agent(AGENT)
    with pytest.raises(ValueError, match="25 values"):
        agent.predict(np.zeros(24, dtype=np.float32))
    with pytest.raises(ValueError, match="finite"):
        agent.predict(np.full(25, np.nan, dtype=np.float32))
    with pytest.raises(ValueError, match="deterministic"):
        agent.predict(np.zeros(25, dtype=np.float32), deterministic=False)


def test_a_missing_or_corrupt_agent_is_refused(tmp_path):
    with pytest.raises(FileNotFoundError):
        rl_driving.load_agent(tmp_path / "none")
    copy = tmp_path / "agent"
    shutil.copytree(AGENT, copy)
    weights = bytearray((copy / "model.safetensors").read_bytes())
    weights[-3] ^= 0x40
    (copy / "model.safetensors").write_bytes(bytes(weights))
    with pytest.raises(ValueError, match=r"(?i)checksum|crc"):
        rl_driving.load_agent(copy)
    shutil.copy(AGENT / "model.safetensors", copy / "model.safetensors")
    env_text = (copy / "env.json").read_text()
    (copy / "env.json").write_text(env_text.replace('"lanes_count": 3', '"lanes_count": 4'))
    with pytest.raises(ValueError, match=r"(?i)checksum|crc"):
        rl_driving.load_agent(copy)


def numpy_attention_q_values(agent: rl_driving.Agent, obs: np.ndarray) -> np.ndarray:
    """The ego-attention network's values computed here from the saved tensors alone."""
    t = agent.tensors()
    x = obs.reshape(-1, 15, 7).astype(np.float32)

    def dense(prefix: str, h: np.ndarray, relu_last: bool) -> np.ndarray:
        layers = sorted({int(k.split(".")[-2]) for k in t if k.startswith(prefix + ".")})
        for i in layers:
            h = h @ t[f"{prefix}.{i}.weight"].T + t[f"{prefix}.{i}.bias"]
            if relu_last or i != layers[-1]:
                h = np.maximum(h, 0.0)
        return h

    ego = dense("ego_embedding.layers", x[:, 0], True)
    every = np.concatenate([ego[:, None], dense("others_embedding.layers", x[:, 1:], True)], 1)
    batch, _, size = every.shape
    heads, d = 2, size // 2

    def split(v: np.ndarray) -> np.ndarray:
        return v.reshape(batch, -1, heads, d).transpose(0, 2, 1, 3)

    q = split(ego @ t["attention_layer.query_ego.weight"].T)
    k = split(every @ t["attention_layer.key_all.weight"].T)
    v = split(every @ t["attention_layer.value_all.weight"].T)
    scores = q @ k.transpose(0, 1, 3, 2) / np.sqrt(d)
    scores = np.where((x[:, :, 0] < 0.5)[:, None, None, :], -1e9, scores)
    p = np.exp(scores - scores.max(-1, keepdims=True))
    p /= p.sum(-1, keepdims=True)
    att = (p @ v).transpose(0, 2, 1, 3).reshape(batch, size)
    encoded = (att @ t["attention_layer.attention_combine.weight"].T + ego) / 2
    advantage = dense("advantage", encoded, False)
    value = dense("value", encoded, False)
    return value + advantage - advantage.mean(axis=1, keepdims=True)


def test_an_ego_attention_agent_reads_the_vehicles_as_its_tensors_say(attention_agent):
    agent = rl_driving.load_agent(attention_agent)
    assert agent.network["encoder"] == {
        "EgoAttention": {
            "features": 7,
            "embedding_layers": [16, 8],
            "heads": 2,
            "presence_feature": 0,
        }
    }
    assert agent.network["hidden_layers"] == [8] and agent.network["dueling"]
    tensors = agent.tensors()
    assert tensors["attention_layer.query_ego.weight"].shape == (8, 8)
    assert tensors["ego_embedding.layers.0.weight"].shape == (16, 7)
    env = agent.make_env("rl_driving/highway-v0")
    obs, _ = env.reset(seed=5)
    assert obs.shape == (15, 7)
    batch = [obs]
    for _ in range(4):
        obs, *_ = env.step(int(agent.predict(obs)[0]))
        batch.append(obs)
    # A row whose vehicles beyond the fifth are absent, whatever their values say.
    sparse = batch[0].copy()
    sparse[5:, 0] = 0.0
    sparse[5:, 1:] = 0.7
    batch = np.stack([*batch, sparse])
    np.testing.assert_allclose(
        agent.q_values(batch), numpy_attention_q_values(agent, batch), rtol=1e-4, atol=1e-5
    )
    weights = agent.attention(sparse)
    assert weights.shape == (2, 15)
    np.testing.assert_allclose(weights.sum(axis=1), 1.0, rtol=1e-6)
    assert (weights[:, 5:] == 0).all()
    with pytest.raises(ValueError, match="one observation"):
        agent.attention(batch)
    assert rl_driving.load_agent(AGENT).attention(np.zeros(25, np.float32)) is None
