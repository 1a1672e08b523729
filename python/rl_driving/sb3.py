"""Stable-Baselines3's ``VecEnv`` over the native vector envs (needs ``stable-baselines3``).

SB3 does not take Gymnasium vector envs: it has its own ``VecEnv``. :class:`VecEnv` runs a
native vector env in ``SAME_STEP`` autoreset mode and speaks SB3's interface, so that
``VecMonitor``, ``VecNormalize`` and every SB3 algorithm take it::

    from stable_baselines3 import DQN
    from rl_driving.sb3 import VecEnv

    env = VecEnv("rl_driving/highway-fast-v0", n_envs=8, config={"lanes_count": 4})
    model = DQN("MlpPolicy", env).learn(10_000)

Only this module imports Stable-Baselines3; ``import rl_driving`` does not.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode

try:
    from stable_baselines3.common.vec_env.base_vec_env import VecEnv as _SB3VecEnv
except ImportError as e:  # pragma: no cover - exercised only without SB3
    raise ImportError(
        "rl_driving.sb3 needs Stable-Baselines3: pip install stable-baselines3"
    ) from e

__all__ = ["VecEnv"]


def _columns(info: dict[str, Any]) -> dict[str, Any]:
    """The batched info as Python lists (one conversion per key per step), masks kept."""
    out: dict[str, Any] = {}
    for key, value in info.items():
        if key in ("final_obs", "_final_obs", "final_info", "_final_info"):
            continue
        if isinstance(value, dict):
            out[key] = _columns(value)
        elif key.startswith("_"):
            out[key] = value
        else:
            out[key] = value.tolist() if isinstance(value, np.ndarray) else value
    return out


def _env_info(columns: dict[str, Any], i: int) -> dict[str, Any]:
    """Env ``i``'s info dict, the keys its ``_key`` mask marks."""
    out: dict[str, Any] = {}
    for key, value in columns.items():
        if key.startswith("_"):
            continue
        mask = columns.get(f"_{key}")
        if mask is not None and not mask[i]:
            continue
        out[key] = _env_info(value, i) if isinstance(value, dict) else value[i]
    return out


class VecEnv(_SB3VecEnv):
    """SB3's ``VecEnv`` over a native vector env: ``n_envs`` envs stepped in Rust.

    ``env`` is an env id with a native vector env (``rl_driving/highway-v0``,
    ``rl_driving/highway-fast-v0``, ``rl_driving/CartPole-v1``); ``env_kwargs`` go to it (a
    highway-env ``config`` dict, ``num_threads``, ``max_episode_steps``...). As SB3's
    ``DummyVecEnv``: ``reset()`` returns the observations (the infos in ``reset_infos``);
    ``step_wait()`` returns ``(obs, rewards, dones, infos)``, each info the env's own, with
    ``TimeLimit.truncated`` and, for the envs that reset, ``terminal_observation``.
    """

    def __init__(self, env: str = "rl_driving/highway-fast-v0", n_envs: int = 1, **env_kwargs: Any):
        self.venv = gym.make_vec(
            env,
            num_envs=n_envs,
            vectorization_mode="vector_entry_point",
            autoreset_mode=AutoresetMode.SAME_STEP,
            **env_kwargs,
        )
        self._actions: np.ndarray | None = None
        super().__init__(
            n_envs, self.venv.unwrapped.single_observation_space, self.venv.single_action_space
        )

    def _indices(self, indices: int | Iterable[int] | None) -> list[int]:
        if indices is None:
            return list(range(self.num_envs))
        if isinstance(indices, int):
            return [indices]
        return list(indices)

    def reset(self) -> np.ndarray:
        """Reset every env with the seeds and options set since the last reset."""
        options = self._options[0]
        if any(o != options for o in self._options):
            raise ValueError("the envs are reset together: set the same options for every env")
        obs, info = self.venv.reset(seed=list(self._seeds), options=options or None)
        columns = _columns(info)
        self.reset_infos = [_env_info(columns, i) for i in range(self.num_envs)]
        self._reset_seeds()
        self._reset_options()
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        """Keep the actions for :meth:`step_wait` (the step itself is one native call)."""
        self._actions = np.asarray(actions).reshape(self.num_envs)

    def step_wait(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[dict[str, Any]]]:
        """Step every env; the envs whose episode ended are reset within the step."""
        if self._actions is None:
            raise RuntimeError("step_wait() called without step_async()")
        obs, rewards, terminated, truncated, info = self.venv.step(self._actions)
        self._actions = None
        dones = terminated | truncated
        columns = _columns(info)
        infos = [_env_info(columns, i) for i in range(self.num_envs)]
        if dones.any():
            final = _columns(info["final_info"])
            for i in np.flatnonzero(dones):
                self.reset_infos[i] = infos[i]
                infos[i] = _env_info(final, i)
                infos[i]["terminal_observation"] = info["final_obs"][i]
        time_limit = (truncated & ~terminated).tolist()
        for i in range(self.num_envs):
            infos[i]["TimeLimit.truncated"] = time_limit[i]
        return obs, rewards.astype(np.float32), dones, infos

    def close(self) -> None:
        """Close the native vector env."""
        self.venv.close()

    def get_attr(self, attr_name: str, indices: int | Iterable[int] | None = None) -> list[Any]:
        """An attribute of each env (``config``, ``render_mode``, the spaces, ``time``...)."""
        values = self.venv.unwrapped.get_attr(attr_name)
        return [values[i] for i in self._indices(indices)]

    def set_attr(
        self, attr_name: str, value: Any, indices: int | Iterable[int] | None = None
    ) -> None:
        """Set an attribute on every env (the envs share one ``config``)."""
        if sorted(self._indices(indices)) != list(range(self.num_envs)):
            raise ValueError("the envs share one configuration: set it on every env")
        self.venv.unwrapped.set_attr(attr_name, value)

    def env_method(
        self,
        method_name: str,
        *method_args: Any,
        indices: int | Iterable[int] | None = None,
        **method_kwargs: Any,
    ) -> list[Any]:
        """Call a method of the envs (``render``, ``configure``) and return each env's result."""
        results = self.venv.unwrapped.call(method_name, *method_args, **method_kwargs)
        return [results[i] for i in self._indices(indices)]

    def env_is_wrapped(
        self, wrapper_class: type[gym.Wrapper], indices: int | Iterable[int] | None = None
    ) -> list[bool]:
        """The native envs are never wrapped by Gymnasium wrappers."""
        return [False for _ in self._indices(indices)]

    def get_images(self) -> list[np.ndarray | None]:
        """Every env's frame, with ``render_mode="rgb_array"``."""
        frames = self.venv.render()
        return [None] * self.num_envs if frames is None else list(frames)
