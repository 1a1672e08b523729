"""Native vector envs: N envs stepped in Rust, in parallel, one call per vector step.

``gymnasium.make_vec(id, num_envs=N, vectorization_mode="vector_entry_point", ...)`` builds
them. They follow Gymnasium 1.x's ``VectorEnv``: batched arrays, an ``info`` dict of arrays
with ``_key`` masks (the structure ``SyncVectorEnv`` builds from the single envs' infos),
``autoreset_mode`` ``NEXT_STEP`` (default), ``SAME_STEP`` (``final_obs`` and ``final_info`` in
``info``) or ``DISABLED`` (reset with ``options={"reset_mask": mask}``), and env ``i`` seeded
from ``seed + i``. Every array returned is new: keeping one is safe.
"""

from __future__ import annotations

import copy
import json
from collections.abc import Sequence
from typing import Any

import numpy as np
from gymnasium import spaces
from gymnasium.error import ResetNeeded
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from rl_driving import _native, scenarios
from rl_driving._json import dumps
from rl_driving.highway import HighwayEnv, HighwayFastEnv, _space

# The reward terms of highway-env's `info["rewards"]`, in the order the native module gives.
_TERMS = ("collision_reward", "right_lane_reward", "high_speed_reward", "on_road_reward")


def _mode(autoreset_mode: AutoresetMode | str) -> AutoresetMode:
    try:
        return AutoresetMode(autoreset_mode)
    except ValueError:
        allowed = ", ".join(m.value for m in AutoresetMode)
        raise ValueError(f"unknown autoreset_mode {autoreset_mode!r}; allowed: {allowed}") from None


def _seeds(seed: int | Sequence[int | None] | None, n: int) -> list[int | None]:
    """Gymnasium's vector seeding: ``seed + i`` for env ``i``, or one seed per env."""
    if seed is None:
        return [None] * n
    if isinstance(seed, (int, np.integer)):
        seeds: list[int | None] = [int(seed) + i for i in range(n)]
    else:
        seeds = [None if s is None else int(s) for s in seed]
        if len(seeds) != n:
            raise ValueError(f"expected one seed per env ({n}), got {len(seeds)}")
    for s in seeds:
        if s is not None and not 0 <= s < 2**64:
            raise ValueError(f"invalid seed {s}: a seed is an integer in [0, 2^64)")
    return seeds


def _actions(actions: Any, n: int) -> np.ndarray:
    a = np.asarray(actions)
    if a.dtype.kind not in "iub":
        raise TypeError(f"actions must be integers, got an array of {a.dtype}")
    if a.shape != (n,):
        raise ValueError(f"expected one action per env, shape ({n},), got shape {a.shape}")
    return np.ascontiguousarray(a, dtype=np.int64)


def _reset_options(options: dict[str, Any] | None, n: int) -> np.ndarray | None:
    options = dict(options or {})
    mask = options.pop("reset_mask", None)
    if options:
        raise ValueError(f"unknown reset options {sorted(options)}; allowed: reset_mask")
    if mask is None:
        return None
    mask = np.asarray(mask)
    if mask.dtype != np.bool_ or mask.shape != (n,):
        raise ValueError(
            f"reset_mask must be a bool array of shape ({n},), got {mask.dtype} {mask.shape}"
        )
    return mask


def _masked(values: dict[str, np.ndarray], mask: np.ndarray) -> dict[str, Any]:
    """An info dict of arrays, each key with its own ``_key`` mask, as ``VectorEnv._add_info``."""
    out: dict[str, Any] = {}
    for key, value in values.items():
        out[key] = value
        out[f"_{key}"] = mask.copy()
    return out


def _highway_info(parts: tuple[Any, ...], mask: np.ndarray) -> dict[str, Any]:
    speed, crashed, action, has_action, terms = parts
    info = _masked({"speed": speed, "crashed": crashed}, mask)
    has_action = has_action & mask
    if has_action.any():
        info["action"] = action
        info["_action"] = has_action
    rewards = dict(zip(_TERMS, terms, strict=True))
    info["rewards"] = _masked(rewards, mask)
    info["_rewards"] = mask.copy()
    return info


def _row(obs: Any, i: int) -> Any:
    """Env ``i``'s observation of a batch (a tuple of batches for a TupleObservation)."""
    if isinstance(obs, tuple):
        return tuple(_row(part, i) for part in obs)
    return obs[i]


def _final_obs(ended: np.ndarray, final_obs: Any) -> np.ndarray:
    """``info["final_obs"]``: an object array, the final observation of each ended env."""
    out = np.full(len(ended), None, dtype=object)
    for i in np.flatnonzero(ended):
        out[i] = _row(final_obs, i)
    return out


class HighwayVectorEnv(VectorEnv):
    """N ``highway-v0`` envs stepped together in Rust, the GIL released, over a thread pool.

    ``config`` is a highway-env config dict, as for the single env; ``self.config`` is live
    (applied at the next reset). ``num_threads`` gives the vector env a pool of its own;
    by default it shares one pool of as many threads as cores (``RAYON_NUM_THREADS``).
    """

    metadata = {"render_modes": ["rgb_array"], "autoreset_mode": AutoresetMode.NEXT_STEP}  # noqa: RUF012
    SINGLE = HighwayEnv

    def __init__(
        self,
        num_envs: int = 1,
        config: dict[str, Any] | None = None,
        render_mode: str | None = None,
        max_episode_steps: int | None = None,
        autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
        num_threads: int | None = None,
    ):
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode {render_mode!r} is not supported; allowed: None, 'rgb_array'"
            )
        if not isinstance(num_envs, (int, np.integer)) or num_envs < 1:
            raise ValueError(f"num_envs must be a positive integer, got {num_envs!r}")
        self.num_envs = int(num_envs)
        self.render_mode = render_mode
        self.autoreset_mode = _mode(autoreset_mode)
        self.metadata = {**self.metadata, "autoreset_mode": self.autoreset_mode}
        self.config: dict[str, Any] = self.SINGLE.default_config()
        if config is not None:
            self.SINGLE._check_dict(config)
            self.config.update(config)
        self._core = self._make_core(
            dumps(self.config), self.autoreset_mode.value, num_threads, max_episode_steps
        )
        self._adopt_config()
        self._seeded = False
        self._ready = False

    def _make_core(
        self, config_json: str, mode: str, num_threads: int | None, steps: int | None
    ) -> Any:
        return _native.HighwayVecCore(self.num_envs, config_json, mode, num_threads, steps)

    def _check_config(self, config_json: str) -> None:
        self.SINGLE._new_core(config_json)  # raises ValueError naming a bad key

    @staticmethod
    def _info(parts: tuple[Any, ...], mask: np.ndarray) -> dict[str, Any]:
        return _highway_info(parts, mask)

    def _adopt_config(self) -> None:
        self.config = json.loads(self._core.config_json())
        self._applied = copy.deepcopy(self.config)
        self.single_observation_space = _space(self._core.single_observation_space())
        self.single_action_space = spaces.Discrete(self._core.action_count())
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)

    def configure(self, config: dict[str, Any]) -> None:
        """Update ``self.config`` (checked now, applied at the next reset)."""
        self.SINGLE._check_dict(config)
        merged = {**self.config, **config}
        self._check_config(dumps(merged))
        self.config.update(config)

    def reset(
        self,
        *,
        seed: int | Sequence[int | None] | None = None,
        options: dict[str, Any] | None = None,
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Reset every env (or those of ``options["reset_mask"]``); env ``i`` from ``seed + i``."""
        super().reset(seed=seed if isinstance(seed, (int, np.integer)) else None)
        mask = _reset_options(options, self.num_envs)
        if self.config != self._applied:
            if mask is not None and not mask.all():
                raise ValueError("a changed config needs a reset of every env, not a reset_mask")
            self._core.configure(dumps(self.config))
            self._adopt_config()
            self._ready = False
        seeds = _seeds(seed, self.num_envs)
        if not self._seeded:
            # Gymnasium's convention: an env first reset without a seed draws one at random.
            base = int(self.np_random.integers(2**62))
            seeds = [base + i if s is None else s for i, s in enumerate(seeds)]
        self._seeded = True
        obs, parts = self._core.reset(seeds, None if mask is None else mask.tolist())
        self._ready = True
        reset = np.ones(self.num_envs, dtype=np.bool_) if mask is None else mask
        return obs, self._info(parts, reset)

    def step(
        self, actions: Any
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """Step every env: fresh arrays of shape ``(num_envs, ...)`` and the batched info."""
        if not self._ready:
            raise ResetNeeded("Cannot call `step` before `reset` (or after the config changed).")
        a = _actions(actions, self.num_envs)
        obs, rewards, terminated, truncated, parts, final = self._core.step(a)
        info = self._info(parts, np.ones(self.num_envs, dtype=np.bool_))
        if final is not None:
            ended, final_obs, final_parts = final
            info["final_obs"] = _final_obs(ended, final_obs)
            info["_final_obs"] = ended.copy()
            info["final_info"] = self._info(final_parts, ended)
            info["_final_info"] = ended.copy()
        return obs, rewards, terminated, truncated, info

    def render(self) -> tuple[np.ndarray, ...] | None:
        """Every env's frame, ``(H, W, 3)`` ``uint8``, as ``SyncVectorEnv.render``."""
        if self.render_mode is None:
            return None
        return tuple(self._core.render(i) for i in range(self.num_envs))

    def get_attr(self, name: str) -> tuple[Any, ...]:
        """An attribute of each env (they share ``config``, ``render_mode`` and the spaces)."""
        single = {
            "config": lambda: self.config,
            "render_mode": lambda: self.render_mode,
            "observation_space": lambda: self.single_observation_space,
            "action_space": lambda: self.single_action_space,
            "metadata": lambda: self.SINGLE.metadata,
            "spec": lambda: self.spec,
        }
        if name == "time":
            return tuple(self._core.time(i) for i in range(self.num_envs))
        if name not in single:
            raise AttributeError(
                f"the envs have no attribute {name!r} here; available: time, " + ", ".join(single)
            )
        return tuple(single[name]() for _ in range(self.num_envs))

    def set_attr(self, name: str, values: Any) -> None:
        """Only ``config``, shared by every env: ``set_attr("config", dict)`` configures them."""
        if name != "config":
            raise AttributeError(f"only `config` can be set on the envs, not {name!r}")
        if isinstance(values, (list, tuple)):
            first = values[0]
            if any(v != first for v in values):
                raise ValueError("the envs share one config: give one dict, or equal ones")
            values = first
        self.configure(values)

    def call(self, name: str, *args: Any, **kwargs: Any) -> tuple[Any, ...]:
        """Call a method on every env: ``render``, ``configure``, or read an attribute."""
        if name == "render":
            return tuple(self._core.render(i) for i in range(self.num_envs))
        if name == "configure":
            self.configure(*args, **kwargs)
            return (None,) * self.num_envs
        return self.get_attr(name)


class HighwayFastVectorEnv(HighwayVectorEnv):
    """N ``highway-fast-v0`` envs (see :class:`HighwayVectorEnv`)."""

    SINGLE = HighwayFastEnv


def _scenario_info(parts: tuple[Any, ...], mask: np.ndarray) -> dict[str, Any]:
    speed, crashed, action, has_action, rewards, success, has_success, agents = parts
    info = _masked({"speed": speed, "crashed": crashed}, mask)
    has_action = has_action & mask
    if has_action.any():
        info["action"] = action
        info["_action"] = has_action
    info["rewards"] = _masked(dict(rewards), mask)
    info["_rewards"] = mask.copy()
    # exit's `is_success`, in the infos of its steps only.
    has_success = has_success & mask
    if has_success.any():
        info["is_success"] = success
        info["_is_success"] = has_success
    # The intersection's tuples, one per controlled vehicle: object arrays, as Gymnasium's
    # vector envs gather values that are not numbers.
    present = np.array([a is not None for a in agents]) & mask
    if present.any():
        for k, key in enumerate(("agents_rewards", "agents_terminated")):
            values = np.full(len(agents), None, dtype=object)
            for i in np.flatnonzero(present):
                values[i] = agents[i][k]
            info[key] = values
            info[f"_{key}"] = present.copy()
    return info


class ScenarioVectorEnv(HighwayVectorEnv):
    """N envs of one of highway-env's scenarios (``SINGLE`` names it), stepped in Rust.

    They are stepped as :class:`HighwayVectorEnv` steps highway-v0's; ``info`` carries the
    scenario's own reward terms and, for exit, ``is_success``.
    """

    SINGLE: type[scenarios.ScenarioEnv] = scenarios.ScenarioEnv

    def _make_core(
        self, config_json: str, mode: str, num_threads: int | None, steps: int | None
    ) -> Any:
        env_id = self.SINGLE.ENV_ID
        return _native.ScenarioVecCore(env_id, self.num_envs, config_json, mode, num_threads, steps)

    @staticmethod
    def _info(parts: tuple[Any, ...], mask: np.ndarray) -> dict[str, Any]:
        return _scenario_info(parts, mask)


# One vector env class per scenario id, named after its env's class (``MergeVectorEnv``
# for ``MergeEnv``), for the registry's ``vector_entry_point``.
for _name, _cls, _ in scenarios.SCENARIOS:
    _vector_name = _cls.removesuffix("Env") + "VectorEnv"
    globals()[_vector_name] = type(
        _vector_name,
        (ScenarioVectorEnv,),
        {
            "SINGLE": getattr(scenarios, _cls),
            "__doc__": f"N ``{_name}`` envs (see :class:`ScenarioVectorEnv`).",
            "__module__": __name__,
        },
    )


class CartPoleVectorEnv(VectorEnv):
    """N CartPole-v1 envs in one Rust loop (no info of their own, as Gymnasium's)."""

    metadata = {"render_modes": [], "autoreset_mode": AutoresetMode.NEXT_STEP}  # noqa: RUF012

    def __init__(
        self,
        num_envs: int = 1,
        max_episode_steps: int | None = 500,
        render_mode: str | None = None,
        sutton_barto_reward: bool = False,
        autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
        kinematics_integrator: str = "euler",
    ):
        if render_mode is not None:
            raise ValueError(
                f"render_mode {render_mode!r} is not supported; CartPole renders nothing"
            )
        if not isinstance(num_envs, (int, np.integer)) or num_envs < 1:
            raise ValueError(f"num_envs must be a positive integer, got {num_envs!r}")
        self.num_envs = int(num_envs)
        self.render_mode = None
        self.autoreset_mode = _mode(autoreset_mode)
        self.metadata = {**self.metadata, "autoreset_mode": self.autoreset_mode}
        self._core = _native.CartPoleVecCore(
            self.num_envs,
            max_episode_steps,
            self.autoreset_mode.value,
            bool(sutton_barto_reward),
            kinematics_integrator,
        )
        from rl_driving.classic import CartPoleEnv

        probe = CartPoleEnv()
        self.single_observation_space = probe.observation_space
        self.single_action_space = probe.action_space
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._seeded = False
        self._ready = False

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Reset every env, env ``i`` from ``seed + i``."""
        if options:
            raise ValueError(
                f"unknown reset options {sorted(options)}; the CartPole vector env takes none"
            )
        if seed is not None and not isinstance(seed, (int, np.integer)):
            seed = self._base_seed(list(seed))
        super().reset(seed=seed)
        if seed is None and not self._seeded:
            seed = int(self.np_random.integers(2**62))
        self._seeded = True
        self._ready = True
        return self._core.reset(seed), {}

    def get_attr(self, name: str) -> tuple[Any, ...]:
        """An attribute of each env: ``render_mode``, the spaces, ``metadata`` or ``spec``."""
        single = {
            "render_mode": None,
            "observation_space": self.single_observation_space,
            "action_space": self.single_action_space,
            "metadata": {"render_modes": [], "render_fps": 50},
            "spec": self.spec,
        }
        if name not in single:
            raise AttributeError(
                f"the envs have no attribute {name!r} here; available: " + ", ".join(single)
            )
        return (single[name],) * self.num_envs

    def _base_seed(self, seeds: list[int | None]) -> int | None:
        """One seed per env as the one seed the envs are seeded from (env ``i``: ``seed + i``)."""
        if len(seeds) != self.num_envs:
            raise ValueError(f"expected one seed per env ({self.num_envs}), got {len(seeds)}")
        if all(s is None for s in seeds):
            return None
        if any(s is None for s in seeds) or any(s != seeds[0] + i for i, s in enumerate(seeds)):
            raise ValueError("the CartPole vector env seeds env i with seed + i: give one seed")
        return int(seeds[0])

    def step(
        self, actions: Any
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """Step every env (0 pushes left, 1 right)."""
        if not self._ready:
            raise ResetNeeded("Cannot call `step` before `reset`.")
        a = _actions(actions, self.num_envs)
        obs, rewards, terminated, truncated, final = self._core.step(a)
        info: dict[str, Any] = {}
        if final is not None:
            ended, final_obs = final
            info["final_obs"] = _final_obs(ended, final_obs)
            info["_final_obs"] = ended.copy()
            info["final_info"] = {}
            info["_final_info"] = ended.copy()
        return obs, rewards, terminated, truncated, info
