"""Taxi and CartPole as Gymnasium envs, with Gymnasium 1.4's arguments, spaces and infos."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from rl_driving import _native
from rl_driving._copy import Copyable

# CartPole-v1's bounds (gymnasium/envs/classic_control/cartpole.py): the observation space is
# twice the termination thresholds in x and theta, unbounded in the velocities.
_X_THRESHOLD = 2.4
_THETA_THRESHOLD = 12 * 2 * np.pi / 360


class TaxiEnv(Copyable):
    """Gymnasium's Taxi: ``Taxi-v3`` (deterministic) or ``Taxi-v4`` with its two options.

    Observations are state indices in ``Discrete(500)``, actions ``Discrete(6)``; ``info`` has
    ``prob`` and ``action_mask`` (``int8``). ``render_mode="ansi"`` renders text.
    """

    metadata = {"render_modes": ["ansi"], "render_fps": 4}  # noqa: RUF012

    def __init__(
        self,
        render_mode: str | None = None,
        is_rainy: bool = False,
        fickle_passenger: bool = False,
    ):
        if render_mode not in (None, "ansi"):
            raise ValueError(f"render_mode {render_mode!r} is not supported; allowed: None, 'ansi'")
        self._init_kwargs = {
            "render_mode": render_mode,
            "is_rainy": is_rainy,
            "fickle_passenger": fickle_passenger,
        }
        self.render_mode = render_mode
        self._core = _native.TaxiCore(bool(is_rainy), bool(fickle_passenger))
        self.observation_space = spaces.Discrete(500)
        self.action_space = spaces.Discrete(6)
        self._seeded = False

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[int, dict[str, Any]]:
        """A new episode from one of the 300 starting states."""
        super().reset(seed=seed)
        if seed is None and not self._seeded:
            seed = int(self.np_random.integers(2**63))
        self._seeded = True
        return self._core.reset(seed)

    def step(self, action: Any) -> tuple[int, float, bool, bool, dict[str, Any]]:
        """One move, pickup or dropoff."""
        return self._core.step(action)

    def render(self) -> str | None:
        """The map as ANSI text."""
        if self.render_mode is None:
            gym.logger.warn("render() was called without a render_mode; use render_mode='ansi'")
            return None
        return self._core.render()

    @property
    def s(self) -> int | None:
        """The current state, as Gymnasium's ``env.unwrapped.s``."""
        return self._core.state()


class CartPoleEnv(Copyable):
    """Gymnasium's CartPole-v1 (float64 physics, float32 observations, Euler integration)."""

    metadata = {"render_modes": [], "render_fps": 50}  # noqa: RUF012

    def __init__(
        self,
        render_mode: str | None = None,
        sutton_barto_reward: bool = False,
        kinematics_integrator: str = "euler",
    ):
        if render_mode is not None:
            raise ValueError(
                f"render_mode {render_mode!r} is not supported; CartPole renders nothing"
            )
        self._init_kwargs = {
            "render_mode": render_mode,
            "sutton_barto_reward": sutton_barto_reward,
            "kinematics_integrator": kinematics_integrator,
        }
        self.render_mode = render_mode
        self._core = _native.CartPoleCore(bool(sutton_barto_reward), kinematics_integrator)
        high = np.array(
            [_X_THRESHOLD * 2, np.inf, _THETA_THRESHOLD * 2, np.inf],
            dtype=np.float32,
        )
        self.observation_space = spaces.Box(-high, high, dtype=np.float32)
        self.action_space = spaces.Discrete(2)
        self._seeded = False

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """A new episode, the state uniform in ``[low, high)`` (options, default +-0.05)."""
        super().reset(seed=seed)
        options = dict(options or {})
        low = float(options.pop("low", -0.05))
        high = float(options.pop("high", 0.05))
        if options:
            raise ValueError(f"unknown reset options {sorted(options)}; allowed: low, high")
        if seed is None and not self._seeded:
            seed = int(self.np_random.integers(2**63))
        self._seeded = True
        return self._core.reset(seed, low, high), {}

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """Push the cart left (0) or right (1) for 0.02 s."""
        obs, reward, terminated, truncated = self._core.step(action)
        return obs, reward, terminated, truncated, {}

    @property
    def state(self) -> np.ndarray | None:
        """The float64 state ``(x, x_dot, theta, theta_dot)``."""
        s = self._core.state()
        return None if s is None else np.array(s)
