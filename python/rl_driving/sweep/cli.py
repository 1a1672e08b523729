"""The command line of ``python -m rl_driving.sweep``.

A sweep from its options (or the one a folder holds, to restore it), run on Ray Tune; its
table printed.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from typing import Any

from rl_driving.sweep.report import table_markdown
from rl_driving.sweep.run import run_sweep
from rl_driving.sweep.spec import Setting, SweepSpec, grid, load_spec
from rl_driving.training import experiments


def _parse_grid(items: Sequence[str]) -> dict[str, list[Any]]:
    axes: dict[str, list[Any]] = {}
    for item in items:
        key, sep, raw = item.partition("=")
        try:
            values = json.loads(raw) if sep else None
        except json.JSONDecodeError:
            values = None
        if not isinstance(values, list):
            raise ValueError(f"--grid {item}: expected KEY=[v1, v2, ...], a JSON list")
        axes[key.strip()] = values
    return axes


def _parse_changes(option: str, items: Sequence[str]) -> dict[str, Any]:
    changes = {}
    for item in items:
        key, sep, raw = item.partition("=")
        if not sep or not key.strip():
            raise ValueError(f"{option} {item}: expected key=value")
        try:
            changes[key.strip()] = json.loads(raw)
        except json.JSONDecodeError:
            changes[key.strip()] = raw.strip()
    return changes


def spec_from_args(args: argparse.Namespace) -> SweepSpec:
    """The sweep the command line asks for."""
    if args.grid and args.setting:
        raise ValueError("give either --grid or --setting, not both")
    settings = (
        grid(_parse_grid(args.grid))
        if args.grid
        else [Setting.from_json(json.loads(s)) for s in args.setting] or [Setting()]
    )
    fixed_agent = _parse_changes("--set", args.set)
    fixed_env = _parse_changes("--env-set", args.env_set)
    settings = [Setting({**fixed_agent, **s.set}, {**fixed_env, **s.env_set}) for s in settings]
    return SweepSpec(
        experiment=args.experiment,
        settings=tuple(settings),
        seeds=tuple(range(args.first_seed, args.first_seed + args.seeds)),
        steps=args.steps,
        eval_episodes=args.eval_episodes,
        checkpoint_every=args.checkpoint_every,
    )


def main(argv: Sequence[str] | None = None) -> int:
    """The command line: runs (or restores) a sweep and prints its table."""
    parser = argparse.ArgumentParser(
        prog="python -m rl_driving.sweep",
        description="Settings x seeds of a highway experiment on Ray Tune, one trial per CPU.",
    )
    parser.add_argument("experiment", nargs="?", help=f"one of: {', '.join(experiments())}")
    parser.add_argument("--out", required=True, help="the sweep folder")
    parser.add_argument(
        "--grid",
        action="append",
        default=[],
        metavar="KEY=[V1,...]",
        help="an axis of a grid: set.<key> or env.<key> and a JSON list; repeatable",
    )
    parser.add_argument(
        "--setting",
        action="append",
        default=[],
        metavar="JSON",
        help='one setting, {"set": {...}, "env_set": {...}}; repeatable (instead of --grid)',
    )
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    parser.add_argument("--env-set", action="append", default=[], metavar="KEY=VALUE")
    parser.add_argument("--seeds", type=int, default=3, help="seeds per setting (default 3)")
    parser.add_argument("--first-seed", type=int, default=0)
    parser.add_argument("--steps", type=int, help="training steps instead of the experiment's")
    parser.add_argument("--eval-episodes", type=int)
    parser.add_argument("--checkpoint-every", type=int, default=10_000)
    parser.add_argument("--cpus", type=int, help="CPUs of the local Ray (default: all)")
    parser.add_argument("--address", help="an existing Ray cluster's address")
    parser.add_argument(
        "--storage-path", help="where Tune keeps its state; shared by the cluster's nodes"
    )
    parser.add_argument("--max-failures", type=int, default=2)
    parser.add_argument("--keep", type=int, default=2, help="checkpoints kept per trial")
    parser.add_argument(
        "--restore", action="store_true", help="continue the interrupted sweep in --out"
    )
    parser.add_argument("--verbose", action="store_true")
    args = parser.parse_args(argv)
    try:
        if args.restore:
            spec = load_spec(args.out)
        elif args.experiment is None:
            parser.error("the experiment is required (unless --restore)")
        else:
            spec = spec_from_args(args)
        result = run_sweep(
            spec,
            args.out,
            address=args.address,
            storage_path=args.storage_path,
            cpus=args.cpus,
            max_failures=args.max_failures,
            num_to_keep=args.keep,
            restore=args.restore,
            verbose=args.verbose,
        )
    except (ValueError, TypeError, FileExistsError, FileNotFoundError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    print(table_markdown(result))
    t = result.timings
    print(
        f"Ray started in {t['ray_start_seconds']:.1f} s; the sweep ran {t['fit_seconds']:.1f} s "
        f"on {t['cpus']:.0f} CPUs for {t['trial_run_seconds_total']:.1f} s of trial runs "
        f"({t['trial_steps_total'] / t['fit_seconds']:.0f} training steps/s); per trial, "
        f"{t['trial_overhead_seconds_mean']:.2f} s outside its run and "
        f"{t['trial_report_seconds_mean']:.2f} s of reports inside it. Results in {result.out}"
    )
    return 1 if result.failed else 0
