"""The GrayscaleObservation: highway-env's stacked pictures for CNN agents, on every id."""

import copy

import gymnasium as gym
import numpy as np
import pytest
from conftest import HIGHWAY_IDS
from gymnasium import spaces
from test_scenarios import SCENARIO_IDS

# highway-env's documented CNN setup (docs: observations, GrayscaleObservation).
GRAYSCALE = {
    "type": "GrayscaleObservation",
    "observation_shape": (128, 64),
    "stack_size": 4,
    "weights": [0.2989, 0.5870, 0.1140],
    "scaling": 1.75,
}


@pytest.mark.parametrize("env_id", HIGHWAY_IDS + [f"rl_driving/{i}" for i in SCENARIO_IDS])
def test_pictures_stack_newest_last_from_zeros_at_each_reset(env_id):
    env = gym.make(env_id, config={"observation": GRAYSCALE})
    assert env.observation_space == spaces.Box(0, 255, (4, 128, 64), np.uint8)
    obs, _ = env.reset(seed=3)
    assert obs.dtype == np.uint8 and env.observation_space.contains(obs)
    assert not obs[:3].any(), "the reference's stack starts from zeros"
    assert obs[3].min() > 0, "the grey ground is drawn everywhere"
    newer, *_ = env.step(1)
    np.testing.assert_array_equal(newer[2], obs[3])
    assert not newer[:2].any()
    again, _ = env.reset(seed=3)
    np.testing.assert_array_equal(again, obs)


def test_the_picture_is_the_rgb_frame_in_gray_levels_when_drawn_alike():
    # With the rgb_array window's own size, scale and centring, the newest picture is the
    # rendered frame's np.dot with the weights, clipped and truncated, transposed to W x H.
    config = {
        "screen_width": 200,
        "screen_height": 100,
        "scaling": 3.0,
        "observation": {**GRAYSCALE, "observation_shape": (200, 100), "scaling": None},
    }
    for env_id in ["rl_driving/highway-v0", "rl_driving/roundabout-v0"]:
        env = gym.make(env_id, config=config, render_mode="rgb_array")
        obs, _ = env.reset(seed=1)
        for _ in range(3):
            frame = env.render()
            gray = np.dot(frame[..., :3], GRAYSCALE["weights"]).clip(0, 255).astype(np.uint8)
            np.testing.assert_array_equal(obs[-1], gray.T)
            obs, *_ = env.step(3)


def test_bad_grayscale_keys_name_themselves():
    with pytest.raises(ValueError, match="stack_size"):
        gym.make(
            "rl_driving/merge-v0",
            config={"observation": {k: v for k, v in GRAYSCALE.items() if k != "stack_size"}},
        )
    with pytest.raises(ValueError, match="observation_shape"):
        gym.make(
            "rl_driving/highway-v0",
            config={"observation": {**GRAYSCALE, "observation_shape": (0, 64)}},
        )


def test_the_native_vector_env_returns_uint8_stacks():
    envs = gym.make_vec(
        "rl_driving/merge-v0",
        num_envs=2,
        vectorization_mode="vector_entry_point",
        config={"observation": GRAYSCALE},
    )
    obs, _ = envs.reset(seed=0)
    assert obs.dtype == np.uint8 and obs.shape == (2, 4, 128, 64)
    assert envs.single_observation_space == spaces.Box(0, 255, (4, 128, 64), np.uint8)
    obs, *_ = envs.step(np.array([1, 1]))
    assert obs.dtype == np.uint8 and obs[:, 3].min() > 0
    envs.close()


def test_reset_options_switch_to_pictures_and_copies_keep_the_stack():
    env = gym.make("rl_driving/highway-fast-v0")
    obs, _ = env.reset(seed=1, options={"config": {"observation": GRAYSCALE}})
    assert obs.shape == (4, 128, 64) and obs.dtype == np.uint8
    assert env.observation_space == spaces.Box(0, 255, (4, 128, 64), np.uint8)
    env.step(1)
    twin = copy.deepcopy(env.unwrapped)
    a, *_ = env.unwrapped.step(3)
    b, *_ = twin.step(3)
    np.testing.assert_array_equal(a, b)
    assert a[:2].any() and not a[0].any()
