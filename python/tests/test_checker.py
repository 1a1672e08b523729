import warnings

import gymnasium as gym
import pytest
from conftest import ALL_IDS, HIGHWAY_IDS
from gymnasium.utils.env_checker import check_env


@pytest.mark.parametrize("env_id", ALL_IDS)
def test_gymnasiums_env_checker_passes(env_id):
    env = gym.make(env_id)
    with warnings.catch_warnings():
        # highway-env's Kinematics box is unbounded, which the checker remarks on.
        warnings.filterwarnings("ignore", message=".*infinity.*")
        warnings.filterwarnings("ignore", message=".*out of date.*")
        check_env(env.unwrapped, skip_render_check=True)


@pytest.mark.parametrize("env_id", HIGHWAY_IDS)
@pytest.mark.parametrize(
    "observation",
    [
        {"type": "OccupancyGrid"},
        {"type": "OccupancyGrid", "as_image": True, "features": ["presence", "on_road"]},
        {"type": "Kinematics", "vehicles_count": 7, "features": ["presence", "x", "y", "cos_h"]},
    ],
)
def test_the_checker_passes_with_other_observations(env_id, observation):
    env = gym.make(env_id, config={"observation": observation})
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*infinity.*")
        check_env(env.unwrapped, skip_render_check=True)
