import gymnasium as gym
import numpy as np
import pytest
from conftest import ALL_IDS
from gymnasium.error import ResetNeeded

import rl_driving


@pytest.mark.parametrize("env_id", ALL_IDS)
def test_a_step_before_the_first_reset_raises(env_id):
    env = gym.make(env_id)
    with pytest.raises(ResetNeeded):
        env.step(0)


@pytest.mark.parametrize("env_id", ALL_IDS)
def test_an_action_out_of_range_is_a_value_error_naming_the_space(env_id):
    env = gym.make(env_id)
    env.reset(seed=0)
    n = env.action_space.n
    for bad in [-1, n, 2**40]:
        with pytest.raises(ValueError, match=rf"Discrete\({n}\)"):
            env.unwrapped.step(bad)


@pytest.mark.parametrize("env_id", ALL_IDS)
@pytest.mark.parametrize("bad", [1.5, "1", None, [1]])
def test_an_action_of_the_wrong_type_is_a_type_error(env_id, bad):
    env = gym.make(env_id)
    env.reset(seed=0)
    with pytest.raises(TypeError):
        env.unwrapped.step(bad)


def test_numpy_integers_are_actions():
    env = gym.make("rl_driving/highway-fast-v0")
    env.reset(seed=0)
    for a in [np.int64(1), np.int32(3), np.uint8(4), np.array(2)]:
        env.step(a)


def test_a_bad_seed_is_refused():
    env = gym.make("rl_driving/highway-v0")
    # Gymnasium's own check in `Env.reset` refuses a negative seed; ours one past 64 bits.
    with pytest.raises(gym.error.Error, match="greater or equal to zero"):
        env.reset(seed=-1)
    with pytest.raises(ValueError, match="2\\^64"):
        env.reset(seed=2**64)


def test_a_bad_render_mode_or_reset_option_is_a_value_error():
    # (`gym.make` itself turns "human" into "rgb_array" under a pygame window wrapper.)
    with pytest.raises(ValueError, match="render_mode"):
        rl_driving.HighwayEnv(render_mode="human")
    with pytest.raises(ValueError, match="render_mode"):
        gym.make("rl_driving/Taxi-v3", render_mode="rgb_array")
    env = gym.make("rl_driving/highway-v0")
    with pytest.raises(ValueError, match="scene"):
        env.reset(options={"sceen": {}})


@pytest.mark.parametrize("env_id", ["rl_driving/highway-fast-v0", "rl_driving/CartPole-v1"])
def test_vector_envs_refuse_bad_input(env_id):
    envs = gym.make_vec(env_id, num_envs=3, vectorization_mode="vector_entry_point")
    with pytest.raises(ResetNeeded):
        envs.step(np.zeros(3, dtype=np.int64))
    envs.reset(seed=0)
    with pytest.raises(ValueError, match="shape"):
        envs.step(np.zeros(2, dtype=np.int64))
    with pytest.raises(TypeError, match="integers"):
        envs.step(np.zeros(3))
    with pytest.raises(ValueError, match="env 1"):
        envs.step(np.array([0, 7, 0]))
    with pytest.raises(ValueError, match="env 2"):
        envs.step(np.array([0, 0, -1]))
    # Nothing moved: the next step works.
    envs.step(np.zeros(3, dtype=np.int64))
    with pytest.raises(ValueError, match="autoreset_mode"):
        gym.make_vec(
            env_id, num_envs=2, vectorization_mode="vector_entry_point", autoreset_mode="x"
        )
    with pytest.raises(ValueError, match="num_envs"):
        gym.make_vec(env_id, num_envs=0, vectorization_mode="vector_entry_point")


def test_a_vector_env_config_error_names_the_key():
    with pytest.raises(ValueError, match="lanes_count"):
        gym.make_vec(
            "rl_driving/highway-v0",
            num_envs=2,
            vectorization_mode="vector_entry_point",
            config={"lanes_count": 0},
        )
