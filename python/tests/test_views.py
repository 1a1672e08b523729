"""The read-only scene views highway-env scripts use (``env.unwrapped.vehicle``,
``road.vehicles``, ``controlled_vehicles``, ``road.network``) and
``reset(options={"config": ...})``."""

import json

import gymnasium as gym
import numpy as np
import pytest
from conftest import GOLDEN

import rl_driving

ABS = 1e-6


def test_the_views_follow_a_recorded_highway_env_episode_vehicle_for_vehicle():
    path = GOLDEN / "highway_highway_v0_seed0.json"
    doc = json.loads(path.read_text())
    env = gym.make("rl_driving/highway-v0")
    env.reset(options={"scene": rl_driving.load_scene(path)})
    ego = env.unwrapped.vehicle
    first = doc["vehicles"][0]
    assert ego.kind == "MDPVehicle" and ego.route is None
    np.testing.assert_allclose(ego.position, first["position"])
    assert ego.lane_index == tuple(first["lane_index"]) == ("0", "1", 3)
    assert ego.speed_index == first["speed_index"]
    np.testing.assert_array_equal(ego.target_speeds, first["target_speeds"])
    assert env.unwrapped.controlled_vehicles[0].position.tolist() == ego.position.tolist()
    for t, step in enumerate(doc["steps"]):
        env.step(step["action"])
        vehicles = env.unwrapped.road.vehicles
        assert len(vehicles) == len(step["vehicles"])
        for i, (v, expected) in enumerate(zip(vehicles, step["vehicles"], strict=True)):
            at = f"step {t} vehicle {i}"
            np.testing.assert_allclose(v.position, expected["position"], atol=ABS, err_msg=at)
            assert abs(v.heading - expected["heading"]) <= ABS, at
            assert abs(v.speed - expected["speed"]) <= ABS, at
            assert v.lane_index[2] == expected["lane"], at
            assert v.target_lane_index[2] == expected["target_lane"], at
            assert v.crashed == expected["crashed"], at
        np.testing.assert_allclose(
            env.unwrapped.vehicle.velocity,
            env.unwrapped.vehicle.speed * np.array([np.cos(ego.heading), np.sin(ego.heading)]),
        )


def test_the_network_view_has_the_highway_s_lanes():
    env = gym.make("rl_driving/highway-v0", config={"lanes_count": 3})
    env.reset(seed=1)
    network = env.unwrapped.road.network
    assert list(network.graph) == ["0"] and list(network.graph["0"]) == ["1"]
    lanes = network.graph["0"]["1"]
    assert len(lanes) == 3 and network.lanes_list() == lanes
    lane = network.get_lane(("0", "1", 2))
    assert lane.start.tolist() == [0.0, 8.0] and lane.end.tolist() == [10000.0, 8.0]
    assert lane.length == 10000.0 and lane.speed_limit == 30.0
    assert lane.line_types == [1, 3]
    ego = env.unwrapped.vehicle
    lane = network.get_lane(ego.lane_index)
    assert lane.on_lane(ego.position) == ego.on_road is True
    s, r = lane.local_coordinates(ego.position)
    np.testing.assert_allclose(lane.position(s, r), ego.position)
    assert network.all_side_lanes(ego.lane_index) == [("0", "1", i) for i in range(3)]


def test_views_are_snapshots_that_refuse_writes():
    env = gym.make("rl_driving/highway-v0")
    env.reset(seed=3)
    ego = env.unwrapped.vehicle
    before = ego.position.copy()
    with pytest.raises(AttributeError, match="read-only"):
        ego.speed = 40.0
    with pytest.raises(ValueError):
        ego.position[0] = 0.0
    env.step(1)
    # The old snapshot stays as it was; a new read sees the step.
    assert ego.position.tolist() == before.tolist()
    assert env.unwrapped.vehicle.position[0] > before[0]
    with pytest.raises(AttributeError, match="no timer"):
        _ = ego.timer
    other = env.unwrapped.road.vehicles[1]
    assert other.kind == "IDMVehicle" and other.timer >= 0 and 3.5 <= other.DELTA <= 4.5


def test_reset_options_config_configures_then_resets_as_highway_env_does():
    env = gym.make("rl_driving/highway-v0")
    obs, _ = env.reset(seed=0, options={"config": {"lanes_count": 2, "vehicles_count": 7}})
    assert env.unwrapped.config["lanes_count"] == 2
    assert len(env.unwrapped.road.network.lanes_list()) == 2
    assert len(env.unwrapped.road.vehicles) == 8
    # The same as configuring first and resetting with the same seed.
    other = gym.make("rl_driving/highway-v0", config={"lanes_count": 2, "vehicles_count": 7})
    again, _ = other.reset(seed=0)
    np.testing.assert_array_equal(obs, again)
    # It lasts, as configure does.
    env.reset(seed=1)
    assert env.unwrapped.config["lanes_count"] == 2
    with pytest.raises(ValueError, match="lane_count"):
        env.reset(options={"config": {"lane_count": 3}})
    with pytest.raises(ValueError, match="allowed: config, scene"):
        env.reset(options={"seed": 3})


def test_the_action_type_names_each_index_as_highway_env_does():
    env = gym.make("rl_driving/highway-v0")
    env.reset(seed=0)
    a = env.unwrapped.action_type
    assert a.actions == {0: "LANE_LEFT", 1: "IDLE", 2: "LANE_RIGHT", 3: "FASTER", 4: "SLOWER"}
    assert a.actions_indexes["IDLE"] == 1 and a.space() == env.action_space
    assert a.target_speeds.tolist() == [20.0, 25.0, 30.0]
    config = {"action": {"type": "DiscreteMetaAction", "lateral": False}}
    env = gym.make("rl_driving/highway-v0", config=config)
    env.reset(seed=0)
    a = env.unwrapped.action_type
    assert a.actions_indexes == {"SLOWER": 0, "IDLE": 1, "FASTER": 2} and not a.lateral
    env.step(a.actions_indexes["FASTER"])
    assert env.unwrapped.vehicle.target_speed == 30.0
