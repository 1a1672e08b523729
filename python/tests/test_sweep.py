"""rl_driving.sweep on a local Ray with 2 CPUs: results, restore, tables and statistics."""

import json
import math
import os
import stat
import subprocess
import sys

import numpy as np
import pytest

import rl_driving
from rl_driving import sweep

# CI installs Ray and sets RL_DRIVING_REQUIRE_RAY, so that there a missing Ray fails
# instead of skipping these tests.
if os.environ.get("RL_DRIVING_REQUIRE_RAY"):
    import ray
else:
    ray = pytest.importorskip("ray")

# 2 settings x 2 seeds of a run too short to learn, which still updates the network and
# writes three checkpoints; the settings give different results.
SPEC = sweep.SweepSpec(
    experiment="highway-ddqn",
    settings=tuple(
        sweep.Setting({"learning_starts": 100}, {"lanes_count": lanes}) for lanes in (3, 4)
    ),
    seeds=(0, 1),
    steps=300,
    eval_episodes=2,
    checkpoint_every=100,
)


@pytest.fixture(scope="module")
def local_ray():
    os.environ["RAY_USAGE_STATS_ENABLED"] = "0"
    os.environ.setdefault("RAY_ACCEL_ENV_VAR_OVERRIDE_ON_ZERO", "0")
    ray.init(num_cpus=2, _node_ip_address="127.0.0.1", include_dashboard=False, log_to_driver=False)
    yield
    ray.shutdown()


@pytest.fixture(scope="module")
def whole(local_ray, tmp_path_factory):
    """The sweep, uninterrupted."""
    return sweep.run_sweep(SPEC, tmp_path_factory.mktemp("sweeps") / "whole")


def per_trial(result):
    return {
        (t["setting"], t["seed"]): {k: t["metrics"][k] for k in sweep.RESULT_KEYS}
        for t in result.trials
    }


def without_wall_clock_columns(markdown):
    """The text with every table column named in ``sweep.WALL_CLOCK_COLUMNS`` removed."""
    lines, dropped, header = [], 0, None
    for line in markdown.splitlines():
        if not line.startswith("|"):
            header = None
            lines.append(line)
            continue
        cells = line.strip("|").split("|")
        if header is None:
            header = {i for i, c in enumerate(cells) if c.strip() in sweep.WALL_CLOCK_COLUMNS}
            dropped += len(header)
        lines.append("|" + "|".join(c for i, c in enumerate(cells) if i not in header) + "|")
    # Were the columns renamed, this would compare them and flake again: fail instead.
    assert dropped == len(sweep.WALL_CLOCK_COLUMNS), markdown
    return "\n".join(lines)


def test_wall_clock_columns_are_dropped_and_nothing_else():
    table = "a\n\n| x | train s | y |\n| --- | --- | --- |\n| 1 | 0.2 | 3 |\n\n| p | q |\n| 5 | 6 |"
    assert without_wall_clock_columns(table) == (
        "a\n\n| x | y |\n| --- | --- |\n| 1 | 3 |\n\n| p | q |\n| 5 | 6 |"
    )


def test_the_final_metrics_read_only_paths_the_runner_s_summary_has():
    # A summary that holds the runner's metric paths and nothing else (every leaf an empty
    # list): a path final_metrics reads that the runner's metrics lack is a KeyError here.
    paths = rl_driving._native.highway_metric_paths()
    metrics = {}
    for path in sorted(paths):
        *parents, last = path.split(".")
        node = metrics
        for key in parents:
            node = node[key]
        node[last] = {} if any(p.startswith(f"{path}.") for p in paths) else []
    final = sweep.final_metrics({"metrics": metrics, "wall_seconds": 1.0})
    assert set(sweep.RESULT_KEYS) <= set(final)
    # And a path the runner lacks fails so.
    del metrics["eval_shielded"]["crash_rate"]
    with pytest.raises(KeyError, match="crash_rate"):
        sweep.final_metrics({"metrics": metrics, "wall_seconds": 1.0})


def test_files_are_written_whole_and_synced_with_their_folder(tmp_path, monkeypatch):
    from rl_driving.sweep import report

    synced = []
    fsync = os.fsync

    def recording_fsync(fd):
        synced.append(stat.S_ISDIR(os.fstat(fd).st_mode))
        fsync(fd)

    monkeypatch.setattr(os, "fsync", recording_fsync)
    path = tmp_path / "table.md"
    report.write_atomic(path, "old\n")
    report.write_atomic(path, "new\n")
    assert path.read_text() == "new\n"
    # The file, then its folder (the rename), each time.
    assert synced == [False, True, False, True]
    # A write that fails leaves the old file and no temporary one.
    with pytest.raises(UnicodeEncodeError):
        report.write_atomic(path, "half \ud800")
    assert path.read_text() == "new\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["table.md"]


def test_a_sweep_finishes_and_its_trials_equal_the_runs_started_one_by_one(whole, tmp_path):
    assert not whole.failed and len(whole.trials) == 4
    got = per_trial(whole)
    for i, setting in enumerate(SPEC.settings):
        for seed in SPEC.seeds:
            summary = rl_driving.train(
                SPEC.experiment,
                tmp_path / f"s{i}-{seed}",
                seed=seed,
                steps=SPEC.steps,
                set=setting.set,
                env_set=setting.env_set,
                checkpoint_every=SPEC.checkpoint_every,
                eval_episodes=SPEC.eval_episodes,
            )
            alone = sweep.final_metrics(summary)
            assert got[(i, seed)] == {k: alone[k] for k in sweep.RESULT_KEYS}, (i, seed)
    # The settings are different runs.
    assert got[(0, 0)]["curve"] != got[(1, 0)]["curve"]


def test_the_sweep_writes_its_table_figure_and_results(whole):
    table = (whole.out / "table.md").read_text()
    for setting in SPEC.settings:
        assert f"| {setting.label} | 2 |" in table
    assert "Welch t" in table
    svg = (whole.out / "curves.svg").read_text()
    assert svg.startswith("<svg") and svg.count("<polyline") >= 2
    saved = json.loads((whole.out / "results.json").read_text())
    assert saved["spec"] == SPEC.to_json()
    assert len(saved["trials"]) == 4 and len(saved["settings"]) == 2
    row = saved["settings"][0]
    returns = [t["metrics"]["eval_return"] for t in whole.trials if t["setting"] == 0]
    assert row["eval_return"] == pytest.approx(np.mean(returns))
    assert row["eval_return_se"] == pytest.approx(np.std(returns, ddof=1) / math.sqrt(2))
    # Tune kept only the last checkpoints of each trial.
    trial_dirs = [d for d in (whole.out / "tune").iterdir() if d.name.startswith("setting")]
    assert len(trial_dirs) == 4
    for d in trial_dirs:
        assert len(list(d.glob("checkpoint_*"))) == 2, d
        # The run folder reached the trial's folder, without the checkpoints Tune holds.
        assert (d / "run" / "summary.json").exists(), d
        assert not (d / "run" / "checkpoints").exists(), d


def test_a_sweep_interrupted_and_restored_ends_with_the_uninterrupted_results(whole, tmp_path):
    out = tmp_path / "cut"
    cut = sweep.run_sweep(SPEC, out, max_failures=0, fail_after_reports=1)
    # Every trial stopped after its first report, on a checkpoint, before its end.
    assert len(cut.failed) == 4
    assert all("interrupted after 1 reports" in t["error"] for t in cut.failed)
    with pytest.raises(FileExistsError):
        sweep.run_sweep(SPEC, out)
    restored = sweep.run_sweep(SPEC, out, restore=True)
    assert not restored.failed
    assert per_trial(restored) == per_trial(whole)
    # The tables agree but for the wall-clock columns (training seconds), which differ
    # from run to run.
    restored_table = without_wall_clock_columns((out / "table.md").read_text())
    whole_table = without_wall_clock_columns((whole.out / "table.md").read_text())
    assert restored_table == whole_table.replace(str(whole.out), str(out))


def test_a_failing_trial_is_restarted_from_its_checkpoint_to_the_same_result(whole, tmp_path):
    spec = sweep.SweepSpec(**{**SPEC.__dict__, "settings": SPEC.settings[:1]})
    retried = sweep.run_sweep(spec, tmp_path / "retried", max_failures=1, fail_after_reports=2)
    assert not retried.failed
    want = {k: v for k, v in per_trial(whole).items() if k[0] == 0}
    assert per_trial(retried) == want


def test_restoring_needs_the_same_sweep(whole, tmp_path):
    other = sweep.SweepSpec(**{**SPEC.__dict__, "seeds": (5, 6)})
    with pytest.raises(ValueError, match="another sweep"):
        sweep.run_sweep(other, whole.out, restore=True)
    with pytest.raises(FileNotFoundError, match="no sweep to restore"):
        sweep.run_sweep(SPEC, tmp_path / "none", restore=True)


@pytest.mark.parametrize(
    ("changes", "options", "match"),
    [
        ({"settings": (sweep.Setting({"learning_rat": 1e-4}),)}, {}, "unknown config key"),
        ({"settings": (sweep.Setting({}, {"lanes_count": 0}),)}, {}, "lanes_count"),
        ({"settings": (sweep.Setting({"batch_size": "many"}),)}, {}, "wrong type"),
        ({"eval_episodes": 0}, {}, "eval_episodes"),
        ({"checkpoint_every": -1}, {}, "checkpoint_every"),
        ({}, {"cpus": 0}, "cpus must be at least 1"),
        ({}, {"max_failures": -1}, "max_failures"),
        ({}, {"num_to_keep": 0}, "num_to_keep"),
    ],
)
def test_a_bad_option_is_refused_before_any_trial_starts(tmp_path, changes, options, match):
    spec = sweep.SweepSpec(**{**SPEC.__dict__, **changes})
    with pytest.raises(ValueError, match=match):
        sweep.run_sweep(spec, tmp_path / "s", **options)
    assert not (tmp_path / "s").exists()


def test_a_cluster_sweep_needs_a_shared_storage_path(tmp_path):
    with pytest.raises(ValueError, match="--storage-path"):
        sweep.run_sweep(SPEC, tmp_path / "s", address="127.0.0.1:6379")


def test_a_grid_is_every_combination_and_bad_axes_are_refused():
    settings = sweep.grid({"set.double_q": [False, True], "env.lanes_count": [3, 4, 5]})
    assert len(settings) == 6
    assert settings[1] == sweep.Setting({"double_q": False}, {"lanes_count": 4})
    assert settings[1].label == "double_q=false, env.lanes_count=4"
    assert sweep.Setting().label == "preset"
    with pytest.raises(ValueError, match=r"set\.<key> or env\.<key>"):
        sweep.grid({"double_q": [True]})
    with pytest.raises(ValueError, match="non-empty list"):
        sweep.grid({"set.double_q": []})
    with pytest.raises(ValueError, match="non-empty list"):
        sweep.grid({"set.exploration": "greedy"})


@pytest.mark.parametrize(
    ("changes", "match"),
    [
        ({"experiment": "cartpole"}, "unknown experiment 'cartpole'"),
        ({"seeds": ()}, "distinct seeds"),
        ({"seeds": (1, 1)}, "distinct seeds"),
        ({"settings": ()}, "at least one setting"),
        ({"steps": 0}, "steps must be at least 1"),
        ({"settings": (sweep.Setting(), sweep.Setting())}, "repeat"),
    ],
)
def test_a_bad_spec_is_refused(changes, match):
    with pytest.raises(ValueError, match=match):
        sweep.SweepSpec(**{**SPEC.__dict__, **changes})


def test_the_command_line_refuses_bad_options_with_the_reason(tmp_path, capsys):
    out = str(tmp_path / "s")
    assert sweep.main(["highway-ddqn", "--out", out, "--grid", "set.double_q=true"]) == 2
    assert "expected KEY=[v1, v2, ...]" in capsys.readouterr().err
    assert sweep.main(["highway-fast", "--out", out]) == 2
    assert "the known ones are" in capsys.readouterr().err
    code = sweep.main(["highway-ddqn", "--out", out, "--grid", "set.a=[1]", "--setting", "{}"])
    assert code == 2
    assert "either --grid or --setting" in capsys.readouterr().err
    assert sweep.main(["highway-ddqn", "--out", out, "--grid", "set.learning_rat=[1e-4]"]) == 2
    assert "unknown config key `learning_rat`" in capsys.readouterr().err
    assert sweep.main(["--restore", "--out", out]) == 2
    assert "no sweep to restore" in capsys.readouterr().err
    assert not (tmp_path / "s").exists()


def test_python_dash_m_runs_the_command_line(tmp_path):
    run = [sys.executable, "-m", "rl_driving.sweep"]
    # Wide enough that argparse does not wrap the list of experiments.
    wide = {**os.environ, "COLUMNS": "200"}
    shown = subprocess.run([*run, "--help"], capture_output=True, text=True, check=True, env=wide)
    assert shown.stdout.startswith("usage: python -m rl_driving.sweep")
    assert "one of: highway-dqn, highway-ddqn, highway-reward, highway-best" in shown.stdout
    refused = subprocess.run(
        [*run, "highway-fast", "--out", str(tmp_path / "s")], capture_output=True, text=True
    )
    assert refused.returncode == 2
    assert "unknown experiment 'highway-fast'; the known ones are" in refused.stderr
    assert not (tmp_path / "s").exists()


def test_the_t_distribution_matches_its_tables():
    # Two-sided critical values of Student's t (any statistics table): P(|T| >= t) = alpha.
    for t, df, alpha in [(2.228, 10, 0.05), (12.706, 1, 0.05), (2.576, 1e6, 0.01), (1.0, 2, None)]:
        p = sweep.student_t_two_sided(t, df)
        if alpha is None:
            # df = 2 has a closed form: P(|T| >= t) = 1 - t / sqrt(2 + t^2).
            alpha = 1 - t / math.sqrt(2 + t * t)
        assert p == pytest.approx(alpha, abs=2e-4), (t, df)
    assert sweep.student_t_two_sided(0.0, 5) == pytest.approx(1.0)


def test_welch_and_the_bootstrap_on_a_known_example():
    a, b = [1.0, 2.0, 3.0, 4.0], [3.0, 5.0, 7.0]
    w = sweep.welch(a, b)
    # mean difference 2.5; variances of the means 1.6667/4 and 4/3; Welch's df by hand.
    va, vb = (5 / 3) / 4, 4 / 3
    assert w["difference"] == pytest.approx(2.5)
    assert w["t"] == pytest.approx(2.5 / math.sqrt(va + vb))
    assert w["df"] == pytest.approx((va + vb) ** 2 / (va**2 / 3 + vb**2 / 2))
    assert 0.05 < w["p"] < 0.2
    low, high = sweep.bootstrap_interval(a, b)
    assert low < 2.5 < high
    assert (low, high) == sweep.bootstrap_interval(a, b)  # seeded
    assert sweep.bootstrap_interval(a, b, level=0.5)[0] > low
