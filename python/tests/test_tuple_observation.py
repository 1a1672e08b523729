"""The TupleObservation: several observations of one state, as a gymnasium ``Tuple``."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium import spaces

KINEMATICS = {"type": "Kinematics"}
GRAYSCALE = {
    "type": "GrayscaleObservation",
    "observation_shape": (64, 32),
    "stack_size": 2,
    "weights": [0.2989, 0.5870, 0.1140],
}
TTC = {"type": "TimeToCollision", "horizon": 5}


def tuple_of(*parts):
    return {"type": "TupleObservation", "observation_configs": list(parts)}


@pytest.mark.parametrize(
    ("env_id", "parts"),
    [
        ("rl_driving/highway-fast-v0", [KINEMATICS, GRAYSCALE, TTC]),
        ("rl_driving/roundabout-v0", [KINEMATICS, GRAYSCALE]),
        ("rl_driving/u-turn-v0", [TTC, KINEMATICS]),
    ],
)
def test_each_part_is_what_the_part_alone_observes(env_id, parts):
    whole = gym.make(env_id, config={"observation": tuple_of(*parts)})
    alone = [gym.make(env_id, config={"observation": p}) for p in parts]
    assert whole.observation_space == spaces.Tuple([e.observation_space for e in alone])
    obs, _ = whole.reset(seed=4)
    expected = [e.reset(seed=4)[0] for e in alone]
    for _ in range(3):
        assert isinstance(obs, tuple) and len(obs) == len(parts)
        assert whole.observation_space.contains(obs)
        for got, want in zip(obs, expected, strict=True):
            assert got.dtype == want.dtype and got.shape == want.shape
            np.testing.assert_array_equal(got, want)
        obs, *_ = whole.step(1)
        expected = [e.step(1)[0] for e in alone]


def test_tuples_nest_and_bad_parts_name_their_keys():
    env = gym.make(
        "rl_driving/merge-v0",
        config={"observation": tuple_of(tuple_of(KINEMATICS), TTC)},
    )
    assert isinstance(env.observation_space[0], spaces.Tuple)
    obs, _ = env.reset(seed=0)
    assert isinstance(obs[0], tuple) and obs[0][0].shape == (5, 5)
    with pytest.raises(ValueError, match="observation_configs"):
        gym.make("rl_driving/highway-v0", config={"observation": tuple_of()})
    with pytest.raises(ValueError, match="vehicles_count"):
        gym.make(
            "rl_driving/merge-v0",
            config={"observation": tuple_of({"type": "Kinematics", "vehicles_count": 0})},
        )


def test_the_native_vector_env_returns_a_tuple_of_batches():
    envs = gym.make_vec(
        "rl_driving/highway-fast-v0",
        num_envs=3,
        vectorization_mode="vector_entry_point",
        config={"observation": tuple_of(KINEMATICS, GRAYSCALE)},
        autoreset_mode=gym.vector.AutoresetMode.SAME_STEP,
    )
    obs, _ = envs.reset(seed=1)
    assert isinstance(obs, tuple)
    assert obs[0].shape == (3, 5, 5) and obs[0].dtype == np.float32
    assert obs[1].shape == (3, 2, 64, 32) and obs[1].dtype == np.uint8
    assert envs.observation_space.contains(obs)
    single = gym.make("rl_driving/highway-fast-v0", config={"observation": KINEMATICS})
    np.testing.assert_array_equal(obs[0][1], single.reset(seed=2)[0])
    ended = False
    for _ in range(60):
        obs, _, _, _, info = envs.step(np.array([1, 3, 4]))
        if "final_obs" in info:
            i = int(np.flatnonzero(info["_final_obs"])[0])
            final = info["final_obs"][i]
            assert isinstance(final, tuple) and final[1].shape == (2, 64, 32)
            ended = True
            break
    assert ended, "an episode ended within 60 steps"
    envs.close()
