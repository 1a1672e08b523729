import json

import gymnasium as gym
import numpy as np
import pytest
from conftest import GOLDEN

import rl_driving

FILES = sorted(GOLDEN.glob("highway_*.json"))
# The golden files' tolerances (shared/fixtures/README.md): float32 observations and long
# float64 accumulations to 1e-6, short float64 computations such as rewards to 1e-9 relative.
ABS, REL = 1e-6, 1e-9


def close(got, expected):
    return abs(got - expected) <= max(ABS, REL * abs(expected))


def test_there_are_golden_scenes():
    assert len(FILES) >= 8


def flat(obs):
    """An observation's values, a tuple's parts one after the other, as float64."""
    if isinstance(obs, (tuple, list)) and obs and not np.isscalar(obs[0]):
        return np.concatenate([flat(part) for part in obs])
    return np.asarray(obs, dtype=np.float64).ravel()


@pytest.mark.parametrize("path", FILES, ids=lambda p: p.stem)
def test_a_recorded_highway_env_scene_replays_through_the_python_api(path):
    doc = json.loads(path.read_text())
    env = gym.make(f"rl_driving/{doc['env_id']}")
    obs, info = env.reset(options={"scene": rl_driving.load_scene(path)})
    np.testing.assert_allclose(flat(obs), flat(doc["initial_obs"]), atol=ABS)
    # The config the scene was recorded with is now the env's.
    for key, value in doc["config"].items():
        assert env.unwrapped.config[key] == value, key
    for t, step in enumerate(doc["steps"]):
        action = step["action"]
        obs, reward, terminated, truncated, info = env.step(
            tuple(action) if isinstance(action, list) else action
        )
        np.testing.assert_allclose(flat(obs), flat(step["obs"]), atol=ABS, err_msg=f"step {t} obs")
        assert close(reward, step["reward"]), f"step {t} reward {reward} vs {step['reward']}"
        assert terminated == step["terminated"] and truncated == step["truncated"], f"step {t}"
        assert close(info["speed"], step["speed"]), f"step {t} speed"
        assert info["crashed"] == step["crashed"], f"step {t} crashed"
        for term, value in step["rewards"].items():
            assert close(info["rewards"][term], value), f"step {t} {term}"
        # Recorded with several controlled vehicles: each one's reward and end.
        if "agents_rewards" in step:
            pairs = zip(info["agents_rewards"], step["agents_rewards"], strict=True)
            for k, (got, want) in enumerate(pairs):
                assert close(got, want), f"step {t} agent {k}"
            assert list(info["agents_terminated"]) == step["agents_terminated"], f"step {t}"


def test_a_bare_scene_keeps_the_envs_config():
    doc = json.loads((GOLDEN / "highway_highway_v0_seed0.json").read_text())
    env = gym.make("rl_driving/highway-v0")
    obs, _ = env.reset(options={"scene": {"vehicles": doc["vehicles"]}})
    np.testing.assert_allclose(obs, np.asarray(doc["initial_obs"]), atol=ABS)


def test_a_malformed_scene_is_a_value_error():
    env = gym.make("rl_driving/highway-v0")
    with pytest.raises(ValueError, match="vehicles"):
        env.reset(options={"scene": {"cars": []}})
    with pytest.raises(ValueError, match="MDPVehicle"):
        env.reset(options={"scene": {"vehicles": []}})


def test_the_scene_of_an_env_starts_another_env_in_the_same_state():
    env = gym.make("rl_driving/highway-v0")
    env.reset(seed=7)
    for _ in range(3):
        env.step(1)
    other = gym.make("rl_driving/highway-v0")
    a, _ = other.reset(options={"scene": env.unwrapped.scene()})
    for action in [3, 0, 1, 2]:
        b, *_ = env.step(action)
        a, *_ = other.step(action)
        np.testing.assert_allclose(a, b, atol=1e-9)
