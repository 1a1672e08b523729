import subprocess
import sys

import gymnasium as gym
import pytest
from conftest import ALL_IDS


@pytest.mark.parametrize("env_id", ALL_IDS)
def test_every_id_is_registered_in_the_package_namespace(env_id):
    spec = gym.spec(env_id)
    assert spec.namespace == "rl_driving"
    env = gym.make(env_id)
    env.reset(seed=0)
    env.close()


def test_step_limits_are_gymnasiums_and_highway_envs():
    assert gym.spec("rl_driving/CartPole-v1").max_episode_steps == 500
    assert gym.spec("rl_driving/Taxi-v3").max_episode_steps == 200
    assert gym.spec("rl_driving/Taxi-v4").max_episode_steps == 200
    # highway-env registers no step limit: the env truncates after `duration` seconds.
    assert gym.spec("rl_driving/highway-v0").max_episode_steps is None


def test_the_module_prefixed_id_works_without_an_import():
    code = (
        "import gymnasium as gym, sys\n"
        "assert 'rl_driving' not in sys.modules\n"
        "env = gym.make('rl_driving:rl_driving/highway-fast-v0')\n"
        "obs, info = env.reset(seed=3)\n"
        "print(obs.shape, info['speed'])\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "(5, 5) 25.0"


def test_spawned_async_workers_find_the_envs_through_the_prefixed_id():
    # `spawn` children start from a fresh interpreter, as SB3's SubprocVecEnv (forkserver):
    # the registration only reaches them through the module prefix.
    def make():
        return gym.make("rl_driving:rl_driving/highway-fast-v0")

    envs = gym.vector.AsyncVectorEnv([make, make], context="spawn")
    try:
        obs, _ = envs.reset(seed=5)
        assert obs.shape == (2, 5, 5)
        envs.step([1, 1])
        single = gym.make("rl_driving/highway-fast-v0")
        first, _ = single.reset(seed=5)
        assert (obs[0] == first).all()
    finally:
        envs.close()
