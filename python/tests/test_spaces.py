import gymnasium as gym
import numpy as np
import pytest
from conftest import HIGHWAY_IDS
from gymnasium import spaces

# As highway-env 1.12.1 declares them (recorded from the reference with these configs).
REFERENCE_SPACES = [
    ({"type": "Kinematics"}, spaces.Box(-np.inf, np.inf, (5, 5), np.float32)),
    ({"type": "OccupancyGrid"}, spaces.Box(-np.inf, np.inf, (4, 11, 11), np.float32)),
    (
        {"type": "OccupancyGrid", "as_image": True, "features": ["presence", "on_road"]},
        spaces.Box(0, 255, (2, 11, 11), np.uint8),
    ),
    (
        {"type": "Kinematics", "vehicles_count": 7, "features": ["presence", "x", "y", "cos_h"]},
        spaces.Box(-np.inf, np.inf, (7, 4), np.float32),
    ),
    (
        {
            "type": "GrayscaleObservation",
            "observation_shape": (128, 64),
            "stack_size": 4,
            "weights": [0.2989, 0.5870, 0.1140],
            "scaling": 1.75,
        },
        spaces.Box(0, 255, (4, 128, 64), np.uint8),
    ),
]


@pytest.mark.parametrize("env_id", HIGHWAY_IDS)
@pytest.mark.parametrize(("observation", "expected"), REFERENCE_SPACES)
def test_highway_spaces_equal_highway_envs(env_id, observation, expected):
    env = gym.make(env_id, config={"observation": observation})
    assert env.observation_space == expected
    assert env.action_space == spaces.Discrete(5)
    obs, _ = env.reset(seed=1)
    assert obs.dtype == expected.dtype and obs.shape == expected.shape
    assert env.observation_space.contains(obs)
    obs, *_ = env.step(1)
    assert obs.dtype == expected.dtype and env.observation_space.contains(obs)


def test_other_action_spaces_follow_the_action_config():
    env = gym.make(
        "rl_driving/highway-fast-v0",
        config={"action": {"type": "DiscreteMetaAction", "longitudinal": False}},
    )
    assert env.action_space == spaces.Discrete(3)


@pytest.mark.parametrize("name", ["CartPole-v1", "Taxi-v4"])
def test_classic_spaces_equal_gymnasiums(name):
    ours = gym.make(f"rl_driving/{name}")
    theirs = gym.make(name)
    assert ours.observation_space == theirs.observation_space
    assert ours.action_space == theirs.action_space


def test_highway_info_carries_highway_envs_keys_and_types():
    env = gym.make("rl_driving/highway-v0")
    _, info = env.reset(seed=0)
    assert set(info) == {"speed", "crashed", "rewards"}
    _, reward, terminated, truncated, info = env.step(3)
    assert isinstance(reward, float)
    assert isinstance(terminated, bool) and isinstance(truncated, bool)
    assert set(info) == {"speed", "crashed", "action", "rewards"}
    assert info["action"] == 3 and isinstance(info["crashed"], bool)
    assert set(info["rewards"]) == {
        "collision_reward",
        "right_lane_reward",
        "high_speed_reward",
        "on_road_reward",
    }


def test_taxi_info_is_gymnasiums():
    ours = gym.make("rl_driving/Taxi-v3")
    _, info = ours.reset(seed=0)
    assert info["prob"] == 1.0
    assert info["action_mask"].dtype == np.int8 and info["action_mask"].shape == (6,)
