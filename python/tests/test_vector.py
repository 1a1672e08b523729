import gymnasium as gym
import numpy as np
import pytest
from conftest import assert_same
from gymnasium.vector import AutoresetMode

import rl_driving

VECTOR_IDS = ["rl_driving/highway-fast-v0", "rl_driving/highway-v0", "rl_driving/CartPole-v1"]
MODES = [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP]


def pair(env_id, n, mode, **kwargs):
    native = gym.make_vec(
        env_id, num_envs=n, vectorization_mode="vector_entry_point", autoreset_mode=mode, **kwargs
    )
    sync = gym.make_vec(
        env_id,
        num_envs=n,
        vectorization_mode="sync",
        vector_kwargs={"autoreset_mode": mode},
        **kwargs,
    )
    return native, sync


@pytest.mark.parametrize("env_id", VECTOR_IDS)
@pytest.mark.parametrize("mode", MODES)
def test_the_native_vector_env_is_n_single_envs(env_id, mode, rng):
    # Against Gymnasium's SyncVectorEnv over our single envs: the same arrays, dtypes and
    # info dicts (keys, `_key` masks, final_obs/final_info), through episode ends.
    n = 4
    steps = 120 if "CartPole" in env_id else 70
    native, sync = pair(env_id, n, mode)
    assert native.metadata["autoreset_mode"] == mode
    assert native.observation_space == sync.observation_space
    assert native.action_space == sync.action_space
    a, b = native.reset(seed=11), sync.reset(seed=11)
    assert_same(a, b, "reset")
    ends = 0
    for t in range(steps):
        actions = rng.integers(0, native.single_action_space.n, size=n)
        a, b = native.step(actions), sync.step(actions)
        assert_same(a, b, f"step {t}")
        ends += int((a[2] | a[3]).sum())
    assert ends > 0, "the run must cross episode ends"


def test_the_vector_env_equals_single_envs_made_with_gym_make(rng):
    n = 3
    envs = gym.make_vec(
        "rl_driving/highway-fast-v0", num_envs=n, vectorization_mode="vector_entry_point"
    )
    singles = [gym.make("rl_driving/highway-fast-v0") for _ in range(n)]
    obs, _ = envs.reset(seed=100)
    for i, env in enumerate(singles):
        first, _ = env.reset(seed=100 + i)
        np.testing.assert_array_equal(obs[i], first)
    live = [True] * n
    for t in range(40):
        actions = rng.integers(0, 5, size=n)
        obs, rewards, terminated, truncated, _ = envs.step(actions)
        for i, env in enumerate(singles):
            if not live[i]:
                continue  # its next step is the vector env's autoreset
            o, r, te, tr, _ = env.step(int(actions[i]))
            np.testing.assert_array_equal(obs[i], o, err_msg=f"env {i} step {t}")
            assert (rewards[i], terminated[i], truncated[i]) == (r, te, tr)
            live[i] = not (te or tr)


def test_returned_arrays_are_not_overwritten_by_the_next_step():
    envs = gym.make_vec(
        "rl_driving/highway-fast-v0", num_envs=2, vectorization_mode="vector_entry_point"
    )
    obs, _ = envs.reset(seed=0)
    kept = obs.copy()
    first, rewards, *_ = envs.step(np.array([3, 3]))
    kept_first, kept_rewards = first.copy(), rewards.copy()
    envs.step(np.array([0, 2]))
    np.testing.assert_array_equal(obs, kept)
    np.testing.assert_array_equal(first, kept_first)
    np.testing.assert_array_equal(rewards, kept_rewards)


def test_per_env_seeds_and_a_list_of_seeds():
    envs = gym.make_vec(
        "rl_driving/highway-fast-v0", num_envs=3, vectorization_mode="vector_entry_point"
    )
    by_base, _ = envs.reset(seed=40)
    by_list, _ = envs.reset(seed=[40, 41, 42])
    np.testing.assert_array_equal(by_base, by_list)
    again, _ = envs.reset(seed=40)
    np.testing.assert_array_equal(by_base, again)
    assert not np.array_equal(by_base[0], by_base[1])


def test_disabled_autoreset_resets_the_masked_envs_only():
    envs = gym.make_vec(
        "rl_driving/highway-fast-v0",
        num_envs=2,
        vectorization_mode="vector_entry_point",
        autoreset_mode=AutoresetMode.DISABLED,
    )
    envs.reset(seed=0)
    for _ in range(3):
        obs, *_ = envs.step(np.array([1, 1]))
    after, info = envs.reset(options={"reset_mask": np.array([True, False])})
    np.testing.assert_array_equal(after[1], obs[1])
    assert info["_speed"].tolist() == [True, False]
    single = gym.make("rl_driving/highway-fast-v0")
    single.reset(seed=0)
    for _ in range(3):
        single.step(1)
    restarted, _ = single.reset()
    np.testing.assert_array_equal(after[0], restarted)


def test_max_episode_steps_truncates_as_a_time_limit():
    envs = gym.make_vec(
        "rl_driving/highway-fast-v0",
        num_envs=2,
        vectorization_mode="vector_entry_point",
        max_episode_steps=3,
        config={"vehicles_count": 1},
    )
    envs.reset(seed=0)
    flags = [envs.step(np.array([1, 1]))[3].tolist() for _ in range(4)]
    assert flags == [[False, False], [False, False], [True, True], [False, False]]


def test_the_vector_config_is_live_and_checked(rng):
    envs = gym.make_vec(
        "rl_driving/highway-v0",
        num_envs=2,
        vectorization_mode="vector_entry_point",
        config={"lanes_count": 3, "observation": {"type": "Kinematics", "vehicles_count": 4}},
    )
    obs, _ = envs.reset(seed=0)
    assert obs.shape == (2, 4, 5)
    envs.unwrapped.config["observation"] = {"type": "OccupancyGrid"}
    obs, _ = envs.reset(seed=0)
    assert obs.shape == (2, 4, 11, 11)
    assert envs.single_observation_space.shape == (4, 11, 11)
    envs.step(rng.integers(0, 5, size=2))
    envs.unwrapped.config["lanes_count"] = 0
    with pytest.raises(ValueError, match="lanes_count"):
        envs.reset()


def test_the_vector_env_renders_every_env():
    envs = gym.make_vec(
        "rl_driving/highway-fast-v0",
        num_envs=2,
        vectorization_mode="vector_entry_point",
        render_mode="rgb_array",
    )
    envs.reset(seed=0)
    frames = envs.render()
    assert len(frames) == 2 and frames[0].shape == (150, 600, 3) and frames[0].dtype == np.uint8


def test_an_own_thread_pool_gives_the_same_numbers(rng):
    kwargs = {"num_envs": 8, "vectorization_mode": "vector_entry_point"}
    shared = gym.make_vec("rl_driving/highway-fast-v0", **kwargs)
    own = gym.make_vec("rl_driving/highway-fast-v0", num_threads=2, **kwargs)
    assert_same(shared.reset(seed=3), own.reset(seed=3))
    for _ in range(40):
        actions = rng.integers(0, 5, size=8)
        assert_same(shared.step(actions), own.step(actions))


# The ids of one controlled vehicle: the multi-agent ones have no native vector env.
SCENARIO_IDS = [
    f"rl_driving/{name}"
    for name, _, _ in rl_driving.scenarios.SCENARIOS
    if "multi-agent" not in name
]


@pytest.mark.parametrize("env_id", SCENARIO_IDS)
@pytest.mark.parametrize("mode", MODES)
def test_each_scenario_s_native_vector_env_is_n_single_envs(env_id, mode, rng):
    # The same as highway's, with each scenario's own reward terms, exit's `is_success`
    # and two-way's registered limit of 15 steps.
    n = 3
    native, sync = pair(env_id, n, mode)
    assert isinstance(native.unwrapped, rl_driving.ScenarioVectorEnv)
    assert native.observation_space == sync.observation_space
    a, b = native.reset(seed=5), sync.reset(seed=5)
    assert_same(a, b, "reset")
    ends = 0
    for t in range(40):
        actions = rng.integers(0, native.single_action_space.n, size=n)
        a, b = native.step(actions), sync.step(actions)
        assert_same(a, b, f"step {t}")
        ends += int((a[2] | a[3]).sum())
    assert ends > 0, "the run must cross episode ends"
    if env_id.endswith("exit-v0"):
        assert "is_success" in a[4]


def test_a_scenario_vector_config_is_live_and_checked():
    envs = gym.make_vec("rl_driving/merge-v0", num_envs=2, vectorization_mode="vector_entry_point")
    with pytest.raises(ValueError, match="merging_speed_reward"):
        envs.unwrapped.configure({"no_such_key": 1})
    envs.unwrapped.configure({"collision_reward": -3})
    envs.reset(seed=0)
    assert envs.unwrapped.config["collision_reward"] == -3
    assert envs.get_attr("time") == (0.0, 0.0)
