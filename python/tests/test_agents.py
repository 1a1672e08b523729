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
