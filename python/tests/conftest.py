"""Shared helpers of the tests: the golden files, deep comparison of infos, a saved agent."""

from pathlib import Path
from typing import Any

import numpy as np
import pytest

import rl_driving  # registers the envs; trains the saved agent below

GOLDEN = Path(__file__).resolve().parents[2] / "data" / "golden"

KINEMATICS_15 = {
    "type": "Kinematics",
    "vehicles_count": 15,
    "see_behind": True,
    "features": ["presence", "x", "y", "vx", "vy", "cos_h", "sin_h"],
}
EGO_ATTENTION = {
    "EgoAttention": {
        "features": 7,
        "embedding_layers": [16, 8],
        "heads": 2,
        "presence_feature": 0,
    }
}


@pytest.fixture(scope="session")
def attention_agent(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A briefly trained DQN agent with the ego-attention encoder, saved by the runner."""
    out = tmp_path_factory.mktemp("attention")
    rl_driving.train(
        "highway-dqn",
        out,
        steps=300,
        set={"encoder": EGO_ATTENTION, "hidden_layers": [8], "learning_starts": 100},
        env_set={"observation": KINEMATICS_15},
        checkpoint_every=0,
        eval_episodes=1,
    )
    return out / "model_seed0"


HIGHWAY_IDS = ["rl_driving/highway-v0", "rl_driving/highway-fast-v0"]
ALL_IDS = [*HIGHWAY_IDS, "rl_driving/Taxi-v3", "rl_driving/Taxi-v4", "rl_driving/CartPole-v1"]


def assert_same(a: Any, b: Any, path: str = "") -> None:
    """Equal structure, keys, dtypes and values, recursively (arrays bit for bit)."""
    if isinstance(a, dict):
        assert isinstance(b, dict), f"{path}: dict vs {type(b).__name__}"
        assert set(a) == set(b), f"{path}: keys {sorted(a)} vs {sorted(b)}"
        for k in a:
            assert_same(a[k], b[k], f"{path}.{k}")
    elif isinstance(a, (tuple, list)):
        assert type(a) is type(b) and len(a) == len(b), f"{path}: {a!r} vs {b!r}"
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            assert_same(x, y, f"{path}[{i}]")
    elif isinstance(a, np.ndarray):
        assert isinstance(b, np.ndarray), f"{path}: array vs {type(b).__name__}"
        assert a.dtype == b.dtype, f"{path}: dtype {a.dtype} vs {b.dtype}"
        assert a.shape == b.shape, f"{path}: shape {a.shape} vs {b.shape}"
        if a.dtype == object:
            for i, (x, y) in enumerate(zip(a, b, strict=True)):
                assert_same(x, y, f"{path}[{i}]")
        else:
            np.testing.assert_array_equal(a, b, err_msg=path)
    elif a is None:
        assert b is None, f"{path}: None vs {b!r}"
    else:
        assert type(a) is type(b) or (np.isscalar(a) and np.isscalar(b)), (
            f"{path}: {type(a).__name__} vs {type(b).__name__}"
        )
        assert a == b, f"{path}: {a!r} vs {b!r}"


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(12345)
