"""What a sweep runs: its settings and its spec, as ``sweep.json`` holds it."""

from __future__ import annotations

import itertools
import json
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from rl_driving.training import check_options, experiments

# What a sweep folder records of the sweep, so that `restore` needs only the folder.
SPEC_FILE = "sweep.json"


@dataclass(frozen=True)
class Setting:
    """One setting of a sweep: changes to the experiment's agent preset and env config."""

    set: Mapping[str, Any] = field(default_factory=dict)
    env_set: Mapping[str, Any] = field(default_factory=dict)

    @property
    def label(self) -> str:
        """``key=value`` of every change (env keys as ``env.key``), or ``preset``."""
        parts = [f"{k}={json.dumps(v)}" for k, v in self.set.items()]
        parts += [f"env.{k}={json.dumps(v)}" for k, v in self.env_set.items()]
        return ", ".join(parts) or "preset"

    def to_json(self) -> dict[str, Any]:
        """The setting as a JSON object (``{"set": ..., "env_set": ...}``)."""
        return {"set": dict(self.set), "env_set": dict(self.env_set)}

    @staticmethod
    def from_json(value: Any) -> Setting:
        """A setting from ``{"set": {...}, "env_set": {...}}`` (either key optional)."""
        if not isinstance(value, Mapping) or not set(value) <= {"set", "env_set"}:
            raise ValueError(f'a setting is {{"set": {{...}}, "env_set": {{...}}}}, got {value!r}')
        for key in ("set", "env_set"):
            if not isinstance(value.get(key, {}), Mapping):
                raise ValueError(f"a setting's {key!r} must be a dict, got {value[key]!r}")
        return Setting(dict(value.get("set", {})), dict(value.get("env_set", {})))


def grid(axes: Mapping[str, Sequence[Any]]) -> list[Setting]:
    """Every combination of the values of ``axes``.

    Each key is ``set.<key>`` (the agent's preset) or ``env.<key>`` (the env config), e.g.
    ``grid({"set.double_q": [False, True], "env.lanes_count": [3, 4]})``: four settings.
    """
    names = list(axes)
    for name in names:
        kind, _, key = name.partition(".")
        if kind not in ("set", "env") or not key:
            raise ValueError(f"grid key {name!r}: expected set.<key> or env.<key>")
        values = axes[name]
        if isinstance(values, str | bytes) or not isinstance(values, Sequence) or not values:
            raise ValueError(f"grid key {name!r}: expected a non-empty list of values")
    settings = []
    for combo in itertools.product(*(axes[n] for n in names)):
        agent = {n[4:]: v for n, v in zip(names, combo, strict=True) if n.startswith("set.")}
        env = {n[4:]: v for n, v in zip(names, combo, strict=True) if n.startswith("env.")}
        settings.append(Setting(agent, env))
    return settings


@dataclass(frozen=True)
class SweepSpec:
    """What a sweep runs: the experiment, its settings, seeds and run options."""

    experiment: str
    settings: tuple[Setting, ...]
    seeds: tuple[int, ...]
    steps: int | None = None
    eval_episodes: int | None = None
    checkpoint_every: int = 10_000

    def __post_init__(self) -> None:
        known = experiments()
        if self.experiment not in known:
            raise ValueError(
                f"unknown experiment {self.experiment!r}; the known ones are: {', '.join(known)}"
            )
        if not self.settings:
            raise ValueError("a sweep needs at least one setting")
        if not self.seeds or len(set(self.seeds)) != len(self.seeds):
            raise ValueError(f"a sweep needs distinct seeds, got {list(self.seeds)}")
        if self.steps is not None and self.steps < 1:
            raise ValueError(f"steps must be at least 1, got {self.steps}")
        labels = [s.label for s in self.settings]
        if len(set(labels)) != len(labels):
            raise ValueError(f"the settings repeat one another: {labels}")

    def check(self) -> None:
        """Raises what a trial would raise for a bad option, before any trial starts.

        An unknown ``set`` or ``env_set`` key, a value out of range or of the wrong type.
        """
        for setting in self.settings:
            try:
                check_options(
                    self.experiment,
                    seed=self.seeds[0],
                    steps=self.steps,
                    set=setting.set,
                    env_set=setting.env_set,
                    checkpoint_every=self.checkpoint_every,
                    eval_episodes=self.eval_episodes,
                )
            except (TypeError, ValueError) as e:
                raise ValueError(f"setting {setting.label}: {e}") from None

    def to_json(self) -> dict[str, Any]:
        """The spec as written in ``sweep.json``."""
        return {
            "experiment": self.experiment,
            "settings": [s.to_json() for s in self.settings],
            "seeds": list(self.seeds),
            "steps": self.steps,
            "eval_episodes": self.eval_episodes,
            "checkpoint_every": self.checkpoint_every,
        }

    @staticmethod
    def from_json(value: Mapping[str, Any]) -> SweepSpec:
        """The spec ``sweep.json`` holds."""
        return SweepSpec(
            experiment=value["experiment"],
            settings=tuple(Setting.from_json(s) for s in value["settings"]),
            seeds=tuple(value["seeds"]),
            steps=value["steps"],
            eval_episodes=value["eval_episodes"],
            checkpoint_every=value["checkpoint_every"],
        )

    def trials(self) -> list[dict[str, Any]]:
        """One trial config per (setting, seed), settings outermost."""
        return [
            {"setting": i, "seed": seed, **s.to_json()}
            for i, s in enumerate(self.settings)
            for seed in self.seeds
        ]


def load_spec(out: str | os.PathLike[str]) -> SweepSpec:
    """The spec of the sweep in the folder ``out`` (to restore it)."""
    path = Path(out) / SPEC_FILE
    if not path.exists():
        raise FileNotFoundError(f"{path} does not exist: there is no sweep to restore")
    return SweepSpec.from_json(json.loads(path.read_text()))
