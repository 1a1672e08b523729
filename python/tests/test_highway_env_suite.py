"""What highway-env 1.12.1's own suite (``tests/envs/test_gym.py`` of its v1.12.1 tag) checks
of the scenario ids, checked here on ours with the ids swapped for ``rl_driving/...``.

Where ours differs by design it says so: a config key an env does not have is refused
(highway-env stores it unread), so the connected-lane and vectorization checks set
``duration`` only on the ids that have that key.
"""

import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import rl_driving

IDS = rl_driving._native.scenario_ids()
# The deprecation notices Gymnasium gives for a -v0 id with a newer version registered,
# and the notes on unbounded boxes: the warnings highway-env's suite allows.
ALLOWED = ("out of date", "infinity", "is different from the unwrapped version")


@pytest.mark.parametrize("env_id", IDS)
def test_the_api_checker_passes_with_no_warning_but_the_allowed(env_id):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        env = gym.make(f"rl_driving/{env_id}")
        check_env(env, skip_render_check=True)
        env.close()
    allowed = ALLOWED
    if env_id in rl_driving.scenarios.WRAPPED:
        # MultiAgentWrapper returns each vehicle's reward and end, tuples that the checker
        # notes as highway-env's own envs make it note them.
        allowed += ("must be a float", "to be a boolean")
    unexpected = [str(w.message) for w in caught if not any(a in str(w.message) for a in allowed)]
    assert not unexpected, unexpected


# highway-env steps these to the episode's end with random actions; the exit, generic and
# v1 ids too, here.
@pytest.mark.parametrize("env_id", IDS)
def test_a_random_episode_stays_in_the_observation_space_to_its_end(env_id):
    env = gym.make(f"rl_driving/{env_id}")
    env.action_space.seed(1)
    obs, _ = env.reset(seed=1)
    assert env.observation_space.contains(obs)
    done, steps = False, 0
    while not done:
        obs, _, terminated, truncated, _ = env.step(env.action_space.sample())
        assert env.observation_space.contains(obs)
        done, steps = terminated or truncated, steps + 1
        # merge-v0 has no time limit: a random episode still ends, past the ramp or in a crash.
        assert steps < 1000
    env.close()


def _has_duration(env_id):
    return "duration" in gym.make(f"rl_driving/{env_id}").unwrapped.config


@pytest.mark.parametrize(
    ("old", "new"),
    [
        ("exit-v0", "exit-v1"),
        ("merge-v0", "merge-v1"),
        ("merge-generic-v0", "merge-generic-v1"),
        ("roundabout-v0", "roundabout-v1"),
        ("roundabout-generic-v0", "roundabout-generic-v1"),
        ("u-turn-v0", "u-turn-v1"),
        ("intersection-v0", "intersection-v2"),
    ],
)
def test_the_v1_ids_search_connected_lanes_and_the_v0_ids_do_not(old, new):
    config = {"duration": 1} if _has_duration(new) else {}
    old_env = gym.make(f"rl_driving/{old}").unwrapped
    new_env = gym.make(f"rl_driving/{new}", config=config).unwrapped
    assert old_env.config["neighbour_vehicles_connected_lanes"] is False
    assert new_env.config["neighbour_vehicles_connected_lanes"] is True
    if config:
        assert new_env.config["duration"] == 1


@pytest.mark.parametrize("env_id", ["merge-v0", "roundabout-v0", "two-way-v0", "intersection-v0"])
def test_a_sync_vector_env_s_speed_info_is_a_float_array(env_id):
    def thunk(**config):
        if not _has_duration(env_id):
            config.pop("duration")
        return lambda: gym.make(f"rl_driving/{env_id}", config=config)

    envs = gym.vector.SyncVectorEnv(
        [thunk(duration=2, simulation_frequency=2), thunk(duration=1, simulation_frequency=2)],
        autoreset_mode="SameStep",
    )
    _, info = envs.reset(seed=0)
    assert np.issubdtype(info["speed"].dtype, np.floating)
    action = np.zeros(envs.action_space.shape, envs.action_space.dtype)
    for _ in range(2):
        _, _, _, truncated, info = envs.step(action)
        assert np.issubdtype(info["speed"].dtype, np.floating)
        if truncated[0]:
            break
    envs.close()


def test_a_config_given_at_reset_is_applied():
    env = gym.make("rl_driving/roundabout-v0").unwrapped
    assert env.config["duration"] == 11
    env.reset(options={"config": {"duration": 22}})
    assert env.config["duration"] == 22
