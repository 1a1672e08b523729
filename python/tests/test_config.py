import gymnasium as gym
import numpy as np
import pytest

# highway-env 1.12.1's highway-v0 defaults (its `default_config`), which ours must equal.
HIGHWAY_ENV_DEFAULTS = {
    "simulation_frequency": 15,
    "policy_frequency": 1,
    "other_vehicles_type": "highway_env.vehicle.behavior.IDMVehicle",
    "screen_width": 600,
    "screen_height": 150,
    "centering_position": [0.3, 0.5],
    "scaling": 5.5,
    "show_trajectories": False,
    "render_agent": True,
    "manual_control": False,
    "real_time_rendering": False,
    "neighbour_vehicles_connected_lanes": False,
    "lanes_count": 4,
    "vehicles_count": 50,
    "controlled_vehicles": 1,
    "initial_lane_id": None,
    "duration": 40,
    "ego_spacing": 2,
    "vehicles_density": 1,
    "collision_reward": -1,
    "right_lane_reward": 0.1,
    "high_speed_reward": 0.4,
    "lane_change_reward": 0,
    "reward_speed_range": [20, 30],
    "normalize_reward": True,
    "offroad_terminal": False,
}


def test_the_default_config_has_highway_envs_keys_and_values():
    config = gym.make("rl_driving/highway-v0").unwrapped.config
    for key, value in HIGHWAY_ENV_DEFAULTS.items():
        assert config[key] == value, key
    assert config["observation"]["type"] == "Kinematics"
    assert config["action"]["type"] == "DiscreteMetaAction"
    fast = gym.make("rl_driving/highway-fast-v0").unwrapped.config
    assert (fast["simulation_frequency"], fast["lanes_count"], fast["vehicles_count"]) == (5, 3, 20)
    assert (fast["duration"], fast["ego_spacing"]) == (30, 1.5)


def test_a_highway_env_config_dict_is_taken_as_is():
    # The study's evaluation traffic, with a nested observation dict and numpy values.
    config = {
        "lanes_count": np.int64(3),
        "duration": 1000,
        "vehicles_density": 1.0,
        "vehicles_count": 50,
        "observation": {"type": "Kinematics", "vehicles_count": 7, "normalize": False},
        "reward_speed_range": np.array([15.0, 20.0]),
    }
    env = gym.make("rl_driving/highway-v0", config=config)
    obs, _ = env.reset(seed=0)
    assert obs.shape == (7, 5)
    assert env.unwrapped.config["lanes_count"] == 3
    assert env.unwrapped.config["observation"]["normalize"] is False
    assert len({round(float(y), 6) for y in obs[obs[:, 0] == 1][:, 2]}) <= 3


def test_an_unknown_key_is_a_value_error_naming_it_and_the_allowed_keys():
    with pytest.raises(ValueError, match="lanes_cout") as e:
        gym.make("rl_driving/highway-v0", config={"lanes_cout": 3})
    assert "lanes_count" in str(e.value)
    with pytest.raises(ValueError, match="observation"):
        gym.make("rl_driving/highway-v0", config={"observation": {"type": "Lidar"}})
    with pytest.raises(ValueError, match=r"observation\.vehicles_cont"):
        gym.make(
            "rl_driving/highway-v0",
            config={"observation": {"type": "Kinematics", "vehicles_cont": 3}},
        )


@pytest.mark.parametrize(
    ("config", "key"),
    [
        ({"lanes_count": 0}, "lanes_count"),
        ({"lanes_count": 2.5}, "lanes_count"),
        ({"duration": "long"}, "duration"),
        ({"policy_frequency": 4}, "policy_frequency"),
        ({"vehicles_count": 10**9}, "vehicles_count"),
        ({"duration": float("nan")}, "finite"),
    ],
)
def test_a_bad_value_is_a_value_error_naming_the_key(config, key):
    with pytest.raises(ValueError, match=key):
        gym.make("rl_driving/highway-v0", config=config)


def test_a_config_that_is_not_a_dict_is_a_type_error():
    with pytest.raises(TypeError, match="dict"):
        gym.make("rl_driving/highway-v0", config=[("lanes_count", 3)])
    with pytest.raises(TypeError, match="JSON"):
        gym.make("rl_driving/highway-v0", config={"lanes_count": object()})


def test_configure_and_the_live_dict_take_effect_at_the_next_reset():
    env = gym.make("rl_driving/highway-v0")
    env.reset(seed=0)
    env.unwrapped.configure({"observation": {"type": "Kinematics", "vehicles_count": 3}})
    # As in highway-env, nothing changes before the reset.
    assert env.step(1)[0].shape == (5, 5)
    obs, _ = env.reset(seed=0)
    assert obs.shape == (3, 5)
    assert env.observation_space.shape == (3, 5)
    env.unwrapped.config["lanes_count"] = 2
    env.unwrapped.config["vehicles_count"] = 4
    env.reset(seed=0)
    assert env.unwrapped.config["lanes_count"] == 2
    vehicles = env.unwrapped.scene()["vehicles"]
    assert len(vehicles) == 5
    assert {v["lane_index"][2] for v in vehicles} <= {0, 1}


def test_a_live_edit_with_a_bad_value_raises_at_reset():
    env = gym.make("rl_driving/highway-v0")
    env.reset(seed=0)
    env.unwrapped.config["lanes_count"] = -1
    with pytest.raises(ValueError, match="lanes_count"):
        env.reset()
    env.unwrapped.config["lanes_count"] = 3
    env.reset()
    assert env.unwrapped.config["lanes_count"] == 3


def test_configure_checks_at_once():
    env = gym.make("rl_driving/highway-v0")
    with pytest.raises(ValueError, match="speed_range"):
        env.unwrapped.configure({"speed_range": [1, 2]})
    assert "speed_range" not in env.unwrapped.config
