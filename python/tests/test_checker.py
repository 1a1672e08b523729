import warnings

import gymnasium as gym
import pytest
from conftest import ALL_IDS, HIGHWAY_IDS
from gymnasium.utils.env_checker import check_env

GRAYSCALE = {
    "type": "GrayscaleObservation",
    "observation_shape": (64, 32),
    "stack_size": 3,
    "weights": [0.2989, 0.5870, 0.1140],
}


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
        GRAYSCALE,
        {"type": "TupleObservation", "observation_configs": [{"type": "Kinematics"}, GRAYSCALE]},
    ],
)
def test_the_checker_passes_with_other_observations(env_id, observation):
    env = gym.make(env_id, config={"observation": observation})
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*infinity.*")
        check_env(env.unwrapped, skip_render_check=True)


@pytest.mark.parametrize("env_id", ["rl_driving/roundabout-v0", "rl_driving/u-turn-v0"])
def test_the_checker_passes_with_pictures_on_the_scenarios(env_id):
    observation = {"type": "TupleObservation", "observation_configs": [GRAYSCALE]}
    for config in [{"observation": GRAYSCALE}, {"observation": observation}]:
        env = gym.make(env_id, config=config)
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", message=".*out of date.*")
            check_env(env.unwrapped, skip_render_check=True)
