"""Sizes passed to the native module are checked against their budgets before anything is
allocated: too large is a ValueError naming the limit, never an aborted interpreter."""

import pathlib

import gymnasium as gym
import numpy as np
import pytest

import rl_driving

VECTOR_IDS = ["rl_driving/highway-fast-v0", "rl_driving/highway-v0", "rl_driving/CartPole-v1"]
AGENT = pathlib.Path(__file__).parent / "data" / "agent"


@pytest.mark.parametrize("env_id", VECTOR_IDS)
def test_too_many_envs_is_a_value_error_naming_the_limit(env_id):
    with pytest.raises(
        ValueError, match=r"num_envs 1000000000 would need .*; the limit is 4\.0 GiB in all"
    ):
        gym.make_vec(env_id, num_envs=10**9, vectorization_mode="vector_entry_point")
    # Within the budget, the same call builds.
    envs = gym.make_vec(env_id, num_envs=64, vectorization_mode="vector_entry_point")
    assert envs.reset(seed=0)[0].shape[0] == 64


def test_envs_of_a_large_config_are_counted_with_their_size():
    big = {"vehicles_count": 20_000}
    with pytest.raises(ValueError, match=r"num_envs 1000 would need .*the limit is 4\.0 GiB"):
        gym.make_vec(
            "rl_driving/highway-fast-v0",
            num_envs=1000,
            vectorization_mode="vector_entry_point",
            config=big,
        )
    envs = gym.make_vec(
        "rl_driving/highway-fast-v0", num_envs=1000, vectorization_mode="vector_entry_point"
    )
    # A config that passes alone but not a thousand times over is refused at the reset
    # that would apply it, and the envs keep the config they had.
    envs.unwrapped.config["vehicles_count"] = 20_000
    with pytest.raises(ValueError, match=r"num_envs 1000 would need"):
        envs.reset(seed=0)


def test_too_many_threads_is_a_value_error_naming_the_limit():
    with pytest.raises(ValueError, match="num_threads 1000000 is more than the limit of 1024"):
        gym.make_vec(
            "rl_driving/highway-fast-v0",
            num_envs=2,
            vectorization_mode="vector_entry_point",
            num_threads=10**6,
        )


def test_a_batch_of_observations_past_the_budget_is_a_value_error():
    agent = rl_driving.load_agent(AGENT)
    # A broadcast array: 100 million observations over 25 floats of memory.
    huge = np.broadcast_to(np.zeros(25, dtype=np.float32), (10**8, 25))
    with pytest.raises(ValueError, match=r"batch: 100000000 observations would need .* 1 GiB"):
        agent.predict(huge)
    assert agent.predict(np.zeros((3, 25), dtype=np.float32))[0].shape == (3,)
