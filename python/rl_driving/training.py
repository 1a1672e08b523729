"""``rl_driving.train``: one seed of a highway experiment, trained as ``cargo xtask reproduce``.

The training is the Rust runner's own (same presets, same files in ``out``, the same per-seed
numbers as that seed inside a ``reproduce`` run), with the GIL released::

    summary = rl_driving.train("highway-ddqn", "results/ddqn-seed3", seed=3, steps=20_000)
    summary["metrics"]["eval"]["mean_return"]

``on_report`` is called from the training thread with a dict at each checkpoint (every
``checkpoint_every`` steps, at an episode end; ``highway-best`` checkpoints after every
imitation round instead), and after each validation in runs without checkpoints
(``checkpoint_every=0``):

- ``step``: training steps (labels, for ``highway-best``) so far;
- ``episodes``: training episodes finished so far;
- ``episode_return_mean`` and ``episode_crash_rate``: over the episodes since the last report
  (``None`` if there were none);
- ``validation_return``: the latest validation score since the last report, or ``None``;
- ``checkpoint``: the folder of the checkpoint just written, or ``None``. It stays as it is
  until the callback returns; copy it to keep it.

An exception raised by ``on_report`` (or a Ctrl-C) stops the training and is raised again by
``train``; the checkpoints already written stay, and ``resume=True`` continues from the last.
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable, Mapping
from typing import Any

from rl_driving import _json, _native


def experiments() -> tuple[str, ...]:
    """The experiments :func:`train` runs: the runner's highway runs, as it lists them."""
    return tuple(_native.experiments())


def _changes(name: str, changes: Mapping[str, Any] | None) -> str:
    """``{"key": value}`` as the JSON object the runner reads its changes from."""
    if changes is None:
        return "{}"
    if not isinstance(changes, Mapping):
        raise TypeError(f"{name} must be a dict of key: value, got {type(changes).__name__}")
    for key in changes:
        if not isinstance(key, str):
            raise ValueError(f"{name}: {key!r} is not a config key (a config key is a string)")
    return _json.dumps(dict(changes))


def _count(name: str, value: Any) -> int:
    # The type only: the runner checks each count's range once, and names it.
    if isinstance(value, bool) or not isinstance(value, int):
        raise TypeError(f"{name} must be an int, got {type(value).__name__}")
    if value < 0:
        raise ValueError(f"{name} must be a non-negative int, got {value}")
    return value


def train(
    experiment: str,
    out: str | os.PathLike[str],
    *,
    seed: int = 0,
    steps: int | None = None,
    set: Mapping[str, Any] | None = None,
    env_set: Mapping[str, Any] | None = None,
    resume: bool = False,
    on_report: Callable[[dict[str, Any]], Any] | None = None,
    checkpoint_every: int = 10_000,
    eval_episodes: int | None = None,
    threads: int = 1,
) -> dict[str, Any]:
    """Trains and evaluates one seed of ``experiment`` into the run folder ``out``.

    Args:
        experiment: one of :func:`experiments`.
        out: the run folder (created; another run writing in it is refused).
        seed: the training seed; episodes, network and evaluation derive from it as in
            ``reproduce --seed``.
        steps: training steps instead of the experiment's.
        set: changes to the agent's preset, as ``--set`` (``{"learning_rate": 1e-4}``).
        env_set: changes to the training env's config, as ``--env-set``
            (``{"lanes_count": 3}``); reward keys change training only.
        resume: continue from the checkpoint in ``out`` (one of this same run, or refused).
        on_report: called with a report dict as training goes (see the module's doc).
        checkpoint_every: steps between checkpoints, at an episode end; 0 for none
            (``highway-best`` checkpoints after every round unless it is 0).
        eval_episodes: evaluation episodes instead of the experiment's (100; 300 for
            ``highway-best``).
        threads: threads to train and evaluate on; the results do not depend on it.

    Returns:
        The run's ``summary.json`` as a dict: ``metrics`` holds the seed's numbers; its
        ``checks`` are the experiment's thresholds, which are meant for all its seeds.

    Raises:
        ValueError: an unknown experiment, config key or value, or an option the run
            cannot honour.
        RuntimeError: another run is writing in ``out``, or its checkpoint is of another run.
        OSError: a file could not be read or written.

    """
    text = _call(
        experiment,
        out,
        seed=seed,
        steps=steps,
        set=set,
        env_set=env_set,
        resume=resume,
        on_report=on_report,
        checkpoint_every=checkpoint_every,
        eval_episodes=eval_episodes,
        threads=threads,
        dry_run=False,
    )
    return json.loads(text)


def check_options(experiment: str, **options: Any) -> None:
    """Raises what ``train(experiment, out, **options)`` would raise, without training.

    ``options`` are :func:`train`'s keyword arguments; those not given take its defaults.
    """
    _call(experiment, "unused", **{**train.__kwdefaults__, **options}, dry_run=True)


def _call(
    experiment: str,
    out: str | os.PathLike[str],
    *,
    seed: int,
    steps: int | None,
    set: Mapping[str, Any] | None,
    env_set: Mapping[str, Any] | None,
    resume: bool,
    on_report: Callable[[dict[str, Any]], Any] | None,
    checkpoint_every: int,
    eval_episodes: int | None,
    threads: int,
    dry_run: bool,
) -> str:
    if on_report is not None and not callable(on_report):
        raise TypeError("on_report must be callable")
    return _native.train_highway(
        experiment,
        os.fspath(out),
        _count("seed", seed),
        None if steps is None else _count("steps", steps),
        _changes("set", set),
        _changes("env_set", env_set),
        bool(resume),
        _count("checkpoint_every", checkpoint_every),
        None if eval_episodes is None else _count("eval_episodes", eval_episodes),
        _count("threads", threads),
        on_report,
        dry_run,
    )
