"""highway-env's intersection through Gymnasium: the ids, spaces, config and ``info`` as
highway-env's, recorded highway-env episodes replayed on their draws to its numbers, and
bad input refused."""

import copy
import json
import pickle
import warnings

import gymnasium as gym
import numpy as np
import pytest
from conftest import GOLDEN
from gymnasium.utils.env_checker import check_env

IDS = ["intersection-v0", "intersection-v2"]


def _episodes():
    return sorted(GOLDEN.glob("intersection_*.json"))


@pytest.mark.parametrize("name", IDS)
def test_each_id_has_highway_envs_spaces_config_and_passes_the_checker(name):
    env = gym.make(f"rl_driving/{name}")
    assert env.observation_space.shape == (15, 7)
    assert env.observation_space.dtype == np.float32
    assert env.action_space == gym.spaces.Discrete(3)
    assert gym.spec(f"rl_driving/{name}").max_episode_steps is None
    config = env.unwrapped.config
    assert config["duration"] == 13 and config["destination"] == "o1"
    assert config["spawn_probability"] == 0.6 and config["initial_vehicle_count"] == 10
    assert config["collision_reward"] == -5 and config["reward_speed_range"] == [7.0, 9.0]
    assert config["action"]["target_speeds"] == [0, 4.5, 9]
    assert config["observation"]["absolute"] is True
    assert config["observation"]["flatten"] is False
    assert config["observation"]["features"] == ["presence", "x", "y", "vx", "vy", "cos_h", "sin_h"]
    assert config["scaling"] == pytest.approx(5.5 * 1.3) and config["screen_width"] == 600
    assert config["neighbour_vehicles_connected_lanes"] is (name == "intersection-v2")
    assert env.unwrapped.action_type.actions == {0: "SLOWER", 1: "IDLE", 2: "FASTER"}
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*infinity.*")
        check_env(env.unwrapped, skip_render_check=True)


@pytest.mark.parametrize("name", IDS)
def test_same_seed_same_episode_copies_are_exact_and_info_has_the_agents(name):
    def run(env, seed):
        obs, info = env.reset(seed=seed)
        assert info["agents_rewards"] == (info["rewards"]["high_speed_reward"],)
        out = [obs]
        for t in range(13):
            obs, reward, terminated, truncated, info = env.step([2, 1, 0][t % 3])
            assert info["agents_rewards"] == (reward,)
            out.append(obs)
            if terminated or truncated:
                assert info["agents_terminated"] == (terminated,) or truncated
                break
        return out, info

    a, info_a = run(gym.make(f"rl_driving/{name}"), 3)
    b, info_b = run(gym.make(f"rl_driving/{name}"), 3)
    assert all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))
    assert info_a == info_b
    assert set(info_a) == {
        "speed",
        "crashed",
        "action",
        "rewards",
        "agents_rewards",
        "agents_terminated",
    }
    assert set(info_a["rewards"]) == {
        "collision_reward",
        "high_speed_reward",
        "arrived_reward",
        "on_road_reward",
    }
    env = gym.make(f"rl_driving/{name}").unwrapped
    env.reset(seed=5)
    clone = copy.deepcopy(env)
    # The clone carries the generator: the same vehicles enter.
    for _ in range(4):
        x, y = env.step(1), clone.step(1)
        assert np.array_equal(x[0], y[0]) and x[1:] == y[1:]
        assert len(env.road.vehicles) == len(clone.road.vehicles)
    restored = pickle.loads(pickle.dumps(env))
    assert restored.config == env.config


def test_several_controlled_vehicles_have_an_entry_each_in_info():
    env = gym.make("rl_driving/intersection-v0", config={"controlled_vehicles": 2})
    _, info = env.reset(seed=1)
    assert len(info["agents_rewards"]) == 2 and len(info["agents_terminated"]) == 2
    _, reward, _, _, info = env.step(1)
    assert reward == pytest.approx(sum(info["agents_rewards"]) / 2)
    assert len(env.unwrapped.controlled_vehicles) == 2


def test_the_native_vector_env_refuses_several_controlled_vehicles():
    with pytest.raises(ValueError, match=r"vector env.*controlled_vehicles"):
        gym.make_vec(
            "rl_driving/intersection-v0",
            num_envs=2,
            vectorization_mode="vector_entry_point",
            config={"controlled_vehicles": 2},
        )
    envs = gym.make_vec(
        "rl_driving/intersection-v0", num_envs=2, vectorization_mode="vector_entry_point"
    )
    obs, info = envs.reset(seed=0)
    assert obs.shape == (2, 15, 7) and info["speed"].shape == (2,)
    envs.step(np.ones(2, dtype=np.int64))
    envs.close()


def test_bad_keys_and_values_are_refused_naming_them():
    with pytest.raises(ValueError, match=r"destination.*o9.*allowed"):
        gym.make("rl_driving/intersection-v0", config={"destination": "o9"})
    with pytest.raises(ValueError, match="spawn_probability"):
        gym.make("rl_driving/intersection-v0", config={"spawn_probability": -0.1})
    with pytest.raises(ValueError, match="limit is 256"):
        gym.make("rl_driving/intersection-v0", config={"duration": 1000})
    with pytest.raises(ValueError, match=r"lanes_count.*allowed.*spawn_probability"):
        gym.make("rl_driving/intersection-v0", config={"lanes_count": 3})
    env = gym.make("rl_driving/intersection-v0")
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"Discrete\(3\)"):
        env.unwrapped.step(3)


@pytest.mark.parametrize("path", _episodes(), ids=lambda p: p.stem)
def test_recorded_highway_env_episodes_replay_on_their_draws_to_its_numbers(path):
    doc = json.loads(path.read_text())
    # Through gymnasium.make's wrappers, MultiAgentWrapper where highway-env has it.
    env = gym.make(f"rl_driving/{doc['env_id']}")
    obs, info = env.reset(options={"scene": doc})

    def same(expected, got):
        got = np.concatenate([np.ravel(x) for x in got]) if isinstance(got, tuple) else got
        np.testing.assert_allclose(
            np.ravel(np.asarray(got, dtype=np.float64)),
            np.ravel(np.asarray(expected, dtype=np.float64)),
            atol=1e-6,
            rtol=1e-9,
        )

    same(doc["reset"]["obs"], obs)
    assert info["agents_terminated"] == tuple(doc["reset"]["info"]["agents_terminated"])
    for step in doc["steps"]:
        action = step["action"]
        obs, reward, terminated, truncated, info = env.step(
            tuple(action) if isinstance(action, list) else action
        )
        same(step["obs"], obs)
        if isinstance(step["reward"], list):
            same(step["reward"], reward)
            assert terminated == tuple(step["terminated"])
        else:
            assert reward == pytest.approx(step["reward"], abs=1e-6, rel=1e-9)
            assert terminated == step["terminated"]
        assert truncated == step["truncated"]
        want = step["info"]
        assert info["crashed"] == want["crashed"]
        assert info["speed"] == pytest.approx(want["speed"], abs=1e-6, rel=1e-9)
        same(want["agents_rewards"], info["agents_rewards"])
        assert info["agents_terminated"] == tuple(want["agents_terminated"])
        for name, value in want["rewards"].items():
            assert info["rewards"][name] == pytest.approx(value, abs=1e-6, rel=1e-9), name
        assert len(env.unwrapped.road.vehicles) == len(step["vehicles"])
    # Past the recording, a step is refused rather than made up.
    with pytest.raises(ValueError, match="left its recording"):
        env.step(env.action_space.sample())


MULTI = [
    "intersection-multi-agent-v0",
    "intersection-multi-agent-v1",
    "intersection-multi-agent-v2",
]


@pytest.mark.parametrize("name", MULTI)
def test_the_multi_agent_ids_have_tuple_spaces_and_each_vehicle_s_observation(name):
    env = gym.make(f"rl_driving/{name}")
    box = gym.spaces.Box(-np.inf, np.inf, (15, 7), np.float32)
    assert env.action_space == gym.spaces.Tuple([gym.spaces.Discrete(3)] * 2)
    assert env.observation_space == gym.spaces.Tuple([box, box])
    config = env.unwrapped.config
    assert config["action"]["type"] == "MultiAgentAction"
    assert config["action"]["action_config"]["type"] == "DiscreteMetaAction"
    assert config["observation"]["type"] == "MultiAgentObservation"
    assert config["controlled_vehicles"] == 2
    obs, info = env.reset(seed=3)
    assert isinstance(obs, tuple) and len(obs) == 2 and env.observation_space.contains(obs)
    obs, reward, terminated, truncated, info = env.step((2, 1))
    assert info["action"] == (2, 1)
    if name == "intersection-multi-agent-v0":
        assert isinstance(reward, float) and isinstance(terminated, bool)
        assert reward == pytest.approx(sum(info["agents_rewards"]) / 2)
    else:
        # MultiAgentWrapper: each vehicle's reward and end.
        assert reward == info["agents_rewards"] and terminated == info["agents_terminated"]
    assert isinstance(truncated, bool)
    # highway-env's product of each vehicle's available actions.
    available = env.unwrapped.get_available_actions()
    assert all(len(a) == 2 for a in available) and (1, 1) in available
    assert len(available) == len(set(available))
    # Each vehicle sees itself in its first row.
    for part, vehicle in zip(obs, env.unwrapped.controlled_vehicles, strict=True):
        assert part[0][0] == 1.0
        assert part[0][1] == pytest.approx(np.clip(vehicle.position[0] / 100, -1, 1), abs=1e-6)
    with pytest.raises(ValueError, match=r"Tuple\(Discrete\(3\), Discrete\(3\)\)"):
        env.unwrapped.step((1, 1, 1))
    # One vehicle per env there: ours refuses two; Gymnasium refuses the wrapper of -v1, -v2.
    with pytest.raises((ValueError, gym.error.Error), match="vector"):
        gym.make_vec(f"rl_driving/{name}", num_envs=2, vectorization_mode="vector_entry_point")


def test_the_replays_cover_every_id_and_a_replay_of_another_id_is_refused():
    docs = [json.loads(p.read_text()) for p in _episodes()]
    assert {d["env_id"] for d in docs} == set(IDS + MULTI)
    env = gym.make("rl_driving/intersection-v2").unwrapped
    v0 = next(d for d in docs if d["env_id"] == "intersection-v0")
    with pytest.raises(ValueError, match="intersection-v2"):
        env.reset(options={"scene": v0})


def test_rgb_array_frames_centre_the_ego():
    env = gym.make("rl_driving/intersection-v0", render_mode="rgb_array")
    env.reset(seed=2)
    frame = env.render()
    assert frame.shape == (600, 600, 3) and frame.dtype == np.uint8
    assert tuple(frame[360, 300]) == (50, 200, 0)  # highway-env's EGO_COLOR
