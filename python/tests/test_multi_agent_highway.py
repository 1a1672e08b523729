"""highway-v0 with several controlled vehicles, configured as highway-env's users do."""

import itertools
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium import spaces
from gymnasium.utils.env_checker import check_env

import rl_driving

# highway-env's multi-agent config (its documentation's "multi-agent setting").
MULTI = {
    "controlled_vehicles": 2,
    "observation": {
        "type": "MultiAgentObservation",
        "observation_config": {"type": "Kinematics"},
    },
    "action": {
        "type": "MultiAgentAction",
        "action_config": {"type": "DiscreteMetaAction"},
    },
}


def test_each_vehicle_has_its_action_and_observation_in_tuple_spaces():
    env = gym.make("rl_driving/highway-v0", config=MULTI)
    assert env.action_space == spaces.Tuple([spaces.Discrete(5), spaces.Discrete(5)])
    assert isinstance(env.observation_space, spaces.Tuple)
    assert [s.shape for s in env.observation_space.spaces] == [(5, 5), (5, 5)]
    obs, info = env.reset(seed=4)
    assert isinstance(obs, tuple) and len(obs) == 2
    assert env.observation_space.contains(obs)
    assert not np.array_equal(obs[0], obs[1])
    # Each controlled vehicle's reward and end, in reset's info too.
    assert len(info["agents_rewards"]) == 2 and len(info["agents_terminated"]) == 2
    _, reward, terminated, _, info = env.step((3, 4))
    assert info["action"] == (3, 4)
    assert isinstance(info["agents_rewards"], tuple)
    # highway-env's reward and end are the first controlled vehicle's.
    assert reward == info["agents_rewards"][0]
    assert terminated == info["agents_terminated"][0]
    speeds = [v.target_speed for v in env.unwrapped.controlled_vehicles]
    assert speeds == [30.0, 20.0]


def test_a_step_takes_one_action_per_vehicle_each_in_its_space():
    env = gym.make("rl_driving/highway-v0", config=MULTI)
    env.reset(seed=0)
    for bad in [(1,), (1, 1, 1), (1, 5)]:
        with pytest.raises(ValueError, match="Discrete"):
            env.unwrapped.step(bad)


def test_available_actions_are_every_combination_of_each_vehicle_s():
    env = gym.make("rl_driving/highway-v0", config=MULTI)
    env.reset(seed=2)
    base = env.unwrapped
    each = base._core.available_actions_per_agent()
    assert len(each) == 2
    assert base.get_available_actions() == list(itertools.product(*each))


def test_the_multi_agent_wrapper_gives_each_vehicle_s_reward_and_end():
    env = rl_driving.MultiAgentWrapper(gym.make("rl_driving/highway-v0", config=MULTI))
    env.reset(seed=1)
    _, rewards, terminated, truncated, info = env.step((1, 1))
    assert rewards == info["agents_rewards"] and len(rewards) == 2
    assert terminated == info["agents_terminated"]
    assert isinstance(truncated, bool)


def test_without_the_multi_agent_types_the_first_vehicle_acts_and_observes():
    env = gym.make("rl_driving/highway-v0", config={"controlled_vehicles": 2})
    obs, info = env.reset(seed=9)
    assert env.action_space == spaces.Discrete(5)
    assert obs.shape == (5, 5)
    controlled = env.unwrapped.controlled_vehicles
    assert len(controlled) == 2
    np.testing.assert_array_equal(controlled[0].position, env.unwrapped.vehicle.position)
    _, reward, *_, info = env.step(3)
    assert info["action"] == 3
    assert reward == info["agents_rewards"][0]
    assert [v.target_speed for v in env.unwrapped.controlled_vehicles] == [30.0, 25.0]


def test_one_controlled_vehicle_keeps_highway_env_s_info():
    env = gym.make("rl_driving/highway-v0")
    _, info = env.reset(seed=0)
    assert "agents_rewards" not in info and "agents_terminated" not in info


def test_the_api_checker_passes_on_the_multi_agent_config():
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        env = gym.make("rl_driving/highway-fast-v0", config=MULTI)
        check_env(env, skip_render_check=True)
    allowed = ("out of date", "infinity", "is different from the unwrapped version")
    unexpected = [str(w.message) for w in caught if not any(a in str(w.message) for a in allowed)]
    assert not unexpected, unexpected


def test_the_native_vector_env_refuses_several_controlled_vehicles():
    with pytest.raises(ValueError, match="controlled_vehicles") as e:
        gym.make_vec(
            "rl_driving/highway-fast-v0",
            num_envs=2,
            vectorization_mode="vector_entry_point",
            config={"controlled_vehicles": 2},
        )
    assert "the native vector env" in str(e.value)
    venv = gym.make_vec(
        "rl_driving/highway-fast-v0", num_envs=2, vectorization_mode="vector_entry_point"
    )
    with pytest.raises(ValueError, match="controlled_vehicles"):
        venv.unwrapped._core.configure('{"controlled_vehicles": 3}')
    # Refused before anything changed: the envs still step.
    venv.reset(seed=0)
    venv.step(np.array([1, 1]))


def test_bad_counts_name_the_key():
    for n in (0, 17):
        with pytest.raises(ValueError, match="controlled_vehicles"):
            gym.make("rl_driving/highway-v0", config={"controlled_vehicles": n})
