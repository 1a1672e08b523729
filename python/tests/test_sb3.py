"""The Stable-Baselines3 adapter. Skipped where SB3 (and torch) are not installed, as in CI."""

import gymnasium as gym
import numpy as np
import pytest

sb3 = pytest.importorskip("stable_baselines3")

from stable_baselines3.common.env_checker import check_env  # noqa: E402
from stable_baselines3.common.vec_env import DummyVecEnv, VecMonitor, VecNormalize  # noqa: E402

from rl_driving.sb3 import VecEnv  # noqa: E402


def test_the_adapter_steps_as_dummy_vec_env_over_the_single_envs(rng):
    n = 3
    ours = VecEnv("rl_driving/highway-fast-v0", n_envs=n)
    dummy = DummyVecEnv([lambda: gym.make("rl_driving/highway-fast-v0") for _ in range(n)])
    ours.seed(21)
    dummy.seed(21)
    np.testing.assert_array_equal(ours.reset(), dummy.reset())
    assert ours.reset_infos == dummy.reset_infos
    ends = 0
    for _ in range(60):
        actions = rng.integers(0, 5, size=n)
        ours.step_async(actions)
        dummy.step_async(actions)
        (o1, r1, d1, i1), (o2, r2, d2, i2) = ours.step_wait(), dummy.step_wait()
        np.testing.assert_array_equal(o1, o2)
        np.testing.assert_array_equal(r1, r2)
        assert r1.dtype == r2.dtype and d1.dtype == d2.dtype
        np.testing.assert_array_equal(d1, d2)
        for a, b in zip(i1, i2, strict=True):
            assert set(a) == set(b)
            if "terminal_observation" in a:
                np.testing.assert_array_equal(
                    a.pop("terminal_observation"), b.pop("terminal_observation")
                )
            assert a == b
        assert ours.reset_infos == dummy.reset_infos
        ends += int(d1.sum())
    assert ends > 0


def test_the_rest_of_the_vec_env_interface():
    env = VecEnv("rl_driving/highway-fast-v0", n_envs=2, render_mode="rgb_array")
    assert env.seed(5) == [5, 6]
    env.reset()
    assert env.get_attr("config")[0]["lanes_count"] == 3
    assert env.get_attr("render_mode", indices=[1]) == ["rgb_array"]
    assert env.has_attr("config") and not env.has_attr("no_such_attribute")
    env.set_attr("config", {"lanes_count": 2})
    env.env_method("configure", {"vehicles_count": 5})
    env.reset()
    assert env.get_attr("config")[0]["lanes_count"] == 2
    assert env.env_is_wrapped(gym.Wrapper) == [False, False]
    frames = env.env_method("render")
    assert len(frames) == 2 and frames[0].shape == (150, 600, 3)
    assert len(env.get_images()) == 2
    with pytest.raises(ValueError, match="share"):
        env.set_attr("config", {"lanes_count": 3}, indices=[0])
    env.set_options({"reset_mask": np.array([True, True])})
    env.reset()
    env.close()


def test_vec_monitor_and_vec_normalize_wrap_it():
    env = VecNormalize(VecMonitor(VecEnv("rl_driving/highway-fast-v0", n_envs=4)))
    env.reset()
    episodes = 0
    for _ in range(40):
        _, rewards, _, infos = env.step(np.full(4, 1))
        assert rewards.shape == (4,)
        episodes += sum("episode" in info for info in infos)
    assert episodes > 0


def test_the_single_env_passes_sb3s_checker():
    check_env(gym.make("rl_driving/highway-v0").unwrapped)


def test_the_studys_table_3_1_dqn_trains_on_it(tmp_path):
    # The study's DQN (Table 3.1) with SB3's other defaults, a short smoke run.
    env = VecEnv("rl_driving/highway-v0", n_envs=1)
    model = sb3.DQN(
        "MlpPolicy",
        env,
        learning_rate=5e-4,
        buffer_size=50000,
        exploration_fraction=0.1,
        exploration_final_eps=0.02,
        batch_size=32,
        gamma=0.99,
        learning_starts=100,
        seed=0,
    )
    model.learn(total_timesteps=300)
    assert model.num_timesteps == 300
    model.save(tmp_path / "dqn")
    action, _ = sb3.DQN.load(tmp_path / "dqn").predict(env.reset(), deterministic=True)
    assert action.shape == (1,)


def test_cartpole_through_the_adapter():
    env = VecEnv("rl_driving/CartPole-v1", n_envs=8)
    env.seed(0)
    env.reset()
    model = sb3.DQN("MlpPolicy", env, learning_starts=50, seed=0)
    model.learn(total_timesteps=400)
