"""highway-env's other scenarios through Gymnasium: registered ids, spaces and configs as
highway-env's, recorded highway-env episodes replayed to its numbers, and bad input refused."""

import copy
import json
import pickle
import warnings

import gymnasium as gym
import numpy as np
import pytest
from conftest import GOLDEN
from gymnasium.utils.env_checker import check_env

import rl_driving

SCENARIO_IDS = [
    "exit-v0",
    "exit-v1",
    "merge-v0",
    "merge-v1",
    "merge-generic-v0",
    "merge-generic-v1",
    "roundabout-v0",
    "roundabout-v1",
    "roundabout-generic-v0",
    "roundabout-generic-v1",
    "two-way-v0",
    "u-turn-v0",
    "u-turn-v1",
]
# highway-env 1.12.1's observation shapes and action counts of the default configs.
SHAPES = {
    "exit-v0": (15, 7),
    "exit-v1": (15, 7),
    "merge-v0": (5, 5),
    "merge-v1": (5, 5),
    "merge-generic-v0": (5, 5),
    "merge-generic-v1": (5, 5),
    "roundabout-v0": (5, 5),
    "roundabout-v1": (5, 5),
    "roundabout-generic-v0": (5, 5),
    "roundabout-generic-v1": (5, 5),
    "two-way-v0": (3, 3, 5),
    "u-turn-v0": (3, 3, 16),
    "u-turn-v1": (3, 3, 16),
}


def test_the_native_module_and_the_package_know_the_same_ids():
    # The intersection's ids are tested in test_intersection.py.
    assert rl_driving._native.scenario_ids() == [
        *SCENARIO_IDS,
        "intersection-v0",
        "intersection-v2",
        "intersection-multi-agent-v0",
        "intersection-multi-agent-v1",
        "intersection-multi-agent-v2",
    ]
    registered = [name for name, _, _ in rl_driving.scenarios.SCENARIOS]
    assert registered == rl_driving._native.scenario_ids()


@pytest.mark.parametrize("name", SCENARIO_IDS)
def test_each_id_is_registered_with_highway_envs_spaces_and_passes_the_checker(name):
    env = gym.make(f"rl_driving/{name}")
    assert env.observation_space.shape == SHAPES[name]
    assert env.observation_space.dtype == np.float32
    assert env.action_space == gym.spaces.Discrete(5)
    expected_limit = 15 if name == "two-way-v0" else None
    assert gym.spec(f"rl_driving/{name}").max_episode_steps == expected_limit
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*infinity.*")
        check_env(env.unwrapped, skip_render_check=True)


@pytest.mark.parametrize("name", SCENARIO_IDS)
def test_same_seed_same_episode_and_copies_are_exact(name):
    def run(env, seed):
        obs, info = env.reset(seed=seed)
        out = [obs]
        for t in range(8):
            obs, _reward, terminated, truncated, info = env.step([1, 3, 4][t % 3])
            out.append(obs)
            if terminated or truncated:
                break
        return out, info

    a, info_a = run(gym.make(f"rl_driving/{name}"), 3)
    b, info_b = run(gym.make(f"rl_driving/{name}"), 3)
    assert all(np.array_equal(x, y, equal_nan=True) for x, y in zip(a, b, strict=True))
    assert info_a == info_b
    expected = {"speed", "crashed", "action", "rewards"}
    # exit-v0's step adds whether the ego is taking the exit.
    assert set(info_a) == (expected | {"is_success"} if name.startswith("exit") else expected)
    env = gym.make(f"rl_driving/{name}").unwrapped
    env.reset(seed=5)
    clone = copy.deepcopy(env)
    for _ in range(3):
        x, y = env.step(1), clone.step(1)
        assert np.array_equal(x[0], y[0], equal_nan=True) and x[1:] == y[1:]
    restored = pickle.loads(pickle.dumps(env))
    assert restored.config == env.config


def test_the_config_keys_and_defaults_are_highway_envs():
    merge = gym.make("rl_driving/merge-v0").unwrapped.config
    assert merge["merging_speed_reward"] == -0.5 and merge["lane_change_reward"] == -0.05
    assert merge["high_speed_reward"] == 0.2 and merge["simulation_frequency"] == 15
    roundabout = gym.make("rl_driving/roundabout-v0").unwrapped.config
    assert roundabout["action"]["target_speeds"] == [0, 8, 16]
    assert roundabout["observation"]["absolute"] is True
    assert roundabout["duration"] == 11 and roundabout["incoming_vehicle_destination"] is None
    two_way = gym.make("rl_driving/two-way-v0").unwrapped.config
    assert two_way["observation"] == {"type": "TimeToCollision", "horizon": 5}
    assert two_way["left_lane_constraint"] == 1
    exit_ = gym.make("rl_driving/exit-v0").unwrapped.config
    assert exit_["observation"]["type"] == "ExitObservation" and exit_["lanes_count"] == 6
    assert exit_["goal_reward"] == 1 and exit_["simulation_frequency"] == 5
    u_turn = gym.make("rl_driving/u-turn-v0").unwrapped.config
    assert u_turn["reward_speed_range"] == [8, 24] and u_turn["screen_width"] == 789
    assert gym.make("rl_driving/merge-v1").unwrapped.config["neighbour_vehicles_connected_lanes"]


def test_bad_keys_and_values_are_refused_naming_them():
    with pytest.raises(ValueError, match=r"lanes_count.*allowed.*merging_speed_reward"):
        gym.make("rl_driving/merge-v0", config={"lanes_count": 3})
    with pytest.raises(ValueError, match="after_merge_length"):
        gym.make("rl_driving/merge-generic-v0", config={"after_merge_length": 50})
    with pytest.raises(ValueError, match="roundabout_radius"):
        gym.make("rl_driving/roundabout-generic-v0", config={"roundabout_radius": 0})
    with pytest.raises(ValueError, match="incoming_vehicle_destination"):
        gym.make("rl_driving/roundabout-v0", config={"incoming_vehicle_destination": 7})
    with pytest.raises(ValueError, match="Kinematics"):
        gym.make("rl_driving/u-turn-v0", config={"observation": {"type": "OccupancyGrid"}})
    env = gym.make("rl_driving/two-way-v0")
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"Discrete\(5\)"):
        env.unwrapped.step(5)
    with pytest.raises(ValueError, match="render_mode"):
        rl_driving.scenarios.MergeEnv(render_mode="human")
    # A config given at reset is checked and applied, as highway-env's configure.
    env.reset(options={"config": {"observation": {"type": "Kinematics"}}})
    assert env.observation_space.shape == (5, 5)


def _golden_files():
    return sorted(GOLDEN.glob("scenario_*.json"))


@pytest.mark.parametrize("path", _golden_files(), ids=lambda p: p.stem)
def test_recorded_highway_env_episodes_replay_to_its_numbers(path):
    doc = json.loads(path.read_text())
    env = gym.make(f"rl_driving/{doc['env_id']}").unwrapped
    obs, _ = env.reset(options={"scene": doc})

    def same(expected, got):
        want = np.array(expected, dtype=np.float64)
        np.testing.assert_allclose(got.astype(np.float64), want, atol=1e-6, rtol=1e-9)

    same(
        [[np.nan if x is None else x for x in row] for row in _rows(doc["initial_obs"])],
        obs.reshape(-1, obs.shape[-1]),
    )
    for step in doc["steps"]:
        obs, reward, terminated, truncated, info = env.step(step["action"])
        rows = [[np.nan if x is None else x for x in row] for row in _rows(step["obs"])]
        same(rows, obs.reshape(-1, obs.shape[-1]))
        assert reward == pytest.approx(step["reward"], abs=1e-6, rel=1e-9)
        assert (terminated, truncated) == (step["terminated"], step["truncated"])
        assert info["crashed"] == step["crashed"]
        assert info.get("is_success") == step.get("is_success")
        assert info["speed"] == pytest.approx(step["speed"], abs=1e-6, rel=1e-9)
        for name, value in step["rewards"].items():
            assert info["rewards"][name] == pytest.approx(value, abs=1e-6, rel=1e-9), name


def _rows(nested):
    """The innermost rows of a nested observation list."""
    if nested and isinstance(nested[0], list) and nested[0] and isinstance(nested[0][0], list):
        return [row for part in nested for row in _rows(part)]
    return nested


def test_the_replays_cover_every_scenario():
    ids = {json.loads(p.read_text())["env_id"] for p in _golden_files()}
    assert ids == set(SCENARIO_IDS)


@pytest.mark.parametrize("name", SCENARIO_IDS)
def test_the_action_type_and_the_available_actions_are_highway_envs(name):
    env = gym.make(f"rl_driving/{name}").unwrapped
    env.reset(seed=2)
    at = env.action_type
    assert at.actions == {0: "LANE_LEFT", 1: "IDLE", 2: "LANE_RIGHT", 3: "FASTER", 4: "SLOWER"}
    assert at.actions_indexes["FASTER"] == 3
    assert list(at.target_speeds) == env.config["action"].get("target_speeds", [20, 25, 30])
    available = env.get_available_actions()
    assert 1 in available and set(available) <= set(range(5))
    assert available == sorted(available, key=[1, 0, 2, 3, 4].index)


def test_the_available_actions_follow_the_ego():
    # merge-v0's ego starts on the right lane of two at 30 m/s, the top speed: it may go
    # left, not right (the ramp is forbidden), and only slow down.
    env = gym.make("rl_driving/merge-v0").unwrapped
    env.reset(seed=0)
    assert env.get_available_actions() == [1, 0, 4]


def _closest_lane(network, position, heading):
    """highway-env's ``get_closest_lane_index`` on the views' geometry."""
    best, index = None, None
    for start, roads in network.graph.items():
        for end, lanes in roads.items():
            for i, lane in enumerate(lanes):
                s, _ = lane.local_coordinates(position)
                d = lane.distance(position) + abs(lane.local_angle(heading, s))
                if best is None or d < best:
                    best, index = d, (start, end, i)
    return index


@pytest.mark.parametrize("name", SCENARIO_IDS)
def test_the_scene_views_show_every_vehicle_on_the_lane_the_views_geometry_finds(name):
    env = gym.make(f"rl_driving/{name}").unwrapped
    env.reset(seed=4)
    for _ in range(3):
        env.step(1)
    road = env.road
    assert env.vehicle.kind == "MDPVehicle" and env.controlled_vehicles[0].kind == "MDPVehicle"
    assert env.vehicle.speed == pytest.approx(env.unwrapped._core.info()["speed"])
    kinds = {type(lane).__name__ for lane in road.network.lanes_list()}
    assert kinds <= {"LaneView", "SineLaneView", "CircularLaneView"}
    for v in road.vehicles:
        lane = road.network.get_lane(v.lane_index)
        # The lane the simulation put it on is the one the views' own geometry finds.
        assert _closest_lane(road.network, v.position, v.heading) == v.lane_index, v
        assert lane.on_lane(v.position) == v.on_road
        if v.route is not None:
            assert all(len(step) == 3 for step in v.route)
    with pytest.raises(AttributeError, match="read-only"):
        env.vehicle.speed = 3.0


def test_the_views_of_each_lane_kind_are_highway_envs_formulas():
    env = gym.make("rl_driving/roundabout-v0").unwrapped
    env.reset(seed=0)
    lanes = {type(lane).__name__: lane for lane in env.road.network.lanes_list()}
    ring = lanes["CircularLaneView"]
    for s, r in [(0.0, 0.0), (ring.length / 2, 1.5), (ring.length, -1.0)]:
        back = ring.local_coordinates(ring.position(s, r))
        assert back == pytest.approx((s, r), abs=1e-9)
    assert ring.end == pytest.approx(ring.position(ring.length, 0))
    sine = lanes["SineLaneView"]
    s = sine.length / 3
    p = sine.position(s, 0.5)
    assert sine.local_coordinates(p) == pytest.approx((s, 0.5), abs=1e-9)
    # The heading is the centre line's slope.
    ahead = sine.position(s + 1e-6, 0) - sine.position(s, 0)
    assert sine.heading_at(s) == pytest.approx(np.arctan2(ahead[1], ahead[0]), abs=1e-5)


def test_merge_s_ramp_end_is_an_object_of_the_road():
    env = gym.make("rl_driving/merge-v0").unwrapped
    env.reset(seed=0)
    (obstacle,) = env.road.objects
    assert obstacle.kind == "Obstacle" and obstacle.lane_index == ("b", "c", 2)
    assert not obstacle.crashed


@pytest.mark.parametrize("name", SCENARIO_IDS)
def test_rgb_array_frames_show_the_road_and_the_ego_where_the_config_centres_it(name):
    env = gym.make(f"rl_driving/{name}", render_mode="rgb_array")
    env.reset(seed=2)
    config = env.unwrapped.config
    frame = env.render()
    assert frame.shape == (config["screen_height"], config["screen_width"], 3)
    assert frame.dtype == np.uint8
    x = int(config["centering_position"][0] * config["screen_width"])
    y = int(config["centering_position"][1] * config["screen_height"])
    assert tuple(frame[y, x]) == (50, 200, 0)  # highway-env's EGO_COLOR
    assert (frame == 255).all(axis=2).any()  # lane markings
    env.step(1)
    assert not np.array_equal(env.render(), frame) or env.unwrapped.vehicle.speed == 0
    copy.deepcopy(env.unwrapped).render()


def test_a_scenario_without_render_mode_renders_nothing_and_a_bad_mode_is_refused():
    env = gym.make("rl_driving/merge-v0")
    env.reset(seed=0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        assert env.unwrapped.render() is None
    with pytest.raises(ValueError, match="rgb_array"):
        rl_driving.scenarios.MergeEnv(render_mode="ansi")
