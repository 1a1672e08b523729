import copy
import pickle

import gymnasium as gym
import numpy as np
import pytest


def test_rgb_array_frames_are_drawn_headless():
    env = gym.make("rl_driving/highway-v0", render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    assert frame.shape == (150, 600, 3) and frame.dtype == np.uint8
    assert len(np.unique(frame.reshape(-1, 3), axis=0)) > 3, "road, lanes and vehicles"
    env.unwrapped.configure({"screen_width": 320, "screen_height": 240})
    env.reset(seed=0)
    assert env.render().shape == (240, 320, 3)


def test_without_a_render_mode_render_returns_none():
    env = gym.make("rl_driving/highway-v0")
    env.reset(seed=0)
    with pytest.warns(UserWarning, match="render_mode"):
        assert env.unwrapped.render() is None


def test_taxi_renders_ansi_text():
    env = gym.make("rl_driving/Taxi-v3", render_mode="ansi")
    env.reset(seed=0)
    text = env.render()
    assert isinstance(text, str) and "+---------+" in text


@pytest.mark.parametrize(
    "env_id", ["rl_driving/highway-v0", "rl_driving/Taxi-v4", "rl_driving/CartPole-v1"]
)
def test_deepcopy_is_exact_and_independent(env_id, rng):
    env = gym.make(env_id)
    env.reset(seed=2)
    env.step(1)
    twin = copy.deepcopy(env)
    for _ in range(10):
        a = int(rng.integers(0, env.action_space.n))
        x, y = env.step(a), twin.step(a)
        np.testing.assert_array_equal(x[0], y[0])
        assert x[1:4] == y[1:4]
        if x[2] or x[3]:
            break


@pytest.mark.parametrize("env_id", ["rl_driving/highway-fast-v0", "rl_driving/CartPole-v1"])
def test_pickling_keeps_the_configuration(env_id):
    kwargs = {"config": {"lanes_count": 2}} if "highway" in env_id else {}
    env = gym.make(env_id, **kwargs)
    env.reset(seed=1)
    clone = pickle.loads(pickle.dumps(env))
    if "highway" in env_id:
        assert clone.unwrapped.config == env.unwrapped.config
    a, _ = env.reset(seed=9)
    b, _ = clone.reset(seed=9)
    np.testing.assert_array_equal(a, b)
