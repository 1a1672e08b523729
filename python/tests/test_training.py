"""rl_driving.train: one seed of the runner's highway training, its reports and its errors."""

import _thread
import json
import shutil
import signal
import threading

import pytest

import rl_driving

# A run too short to learn, but long enough to update the network and write checkpoints.
SHORT = {
    "steps": 300,
    "set": {"learning_starts": 100},
    "checkpoint_every": 100,
    "eval_episodes": 2,
}


def _paths(value, prefix=""):
    """Every dotted path into the dicts of ``value``, as the runner addresses its metrics."""
    for key, member in value.items():
        yield prefix + key
        if isinstance(member, dict):
            yield from _paths(member, f"{prefix}{key}.")


def test_a_run_writes_the_runner_s_files_and_reports_at_each_checkpoint(tmp_path):
    reports = []
    summary = rl_driving.train(
        "highway-ddqn", tmp_path / "run", seed=2, on_report=reports.append, **SHORT
    )
    assert summary["experiment"] == "highway-ddqn"
    m = summary["metrics"]
    assert m["seeds"] == [2] and m["train_steps"] == 300
    assert m["eval"]["episodes"] == 2
    for name in ("config.json", "metrics.jsonl", "summary.json", "model_seed2/model.safetensors"):
        assert (tmp_path / "run" / name).exists(), name
    assert json.loads((tmp_path / "run" / "summary.json").read_text()) == summary
    # The runner's list of its metrics' paths holds every path of the summary's metrics.
    assert set(_paths(m)) <= set(rl_driving._native.highway_metric_paths())
    # A checkpoint at the first episode end after every 100 steps, and at the end.
    steps = [r["step"] for r in reports]
    assert steps == sorted(steps) and steps[-1] == 300 and len(steps) >= 3
    assert all(r["checkpoint"] is not None for r in reports)
    assert reports[-1]["episodes"] == m["train_episodes"]
    assert all(r["validation_return"] is None for r in reports)
    lines = (tmp_path / "run" / "metrics.jsonl").read_text().splitlines()
    first = [json.loads(line) for line in lines if json.loads(line)["step"] <= steps[0]]
    assert reports[0]["episode_return_mean"] == pytest.approx(
        sum(e["return"] for e in first) / len(first)
    )


def test_an_exception_in_on_report_stops_the_run_and_resume_ends_as_an_uninterrupted_run(
    tmp_path,
):
    whole = rl_driving.train("highway-ddqn", tmp_path / "whole", seed=1, **SHORT)

    class Stop(Exception):
        pass

    def stop_at_the_second(report):
        if report["step"] > 100:
            raise Stop(report["step"])

    with pytest.raises(Stop):
        rl_driving.train(
            "highway-ddqn", tmp_path / "cut", seed=1, on_report=stop_at_the_second, **SHORT
        )
    assert not (tmp_path / "cut" / "summary.json").exists()
    # The checkpoint the raising report announced is kept, and the run resumes from it.
    resumed = rl_driving.train("highway-ddqn", tmp_path / "cut", seed=1, resume=True, **SHORT)
    assert resumed["metrics"]["eval"] == whole["metrics"]["eval"]
    assert resumed["metrics"]["mean_curve"] == whole["metrics"]["mean_curve"]
    model = "model_seed1/model.safetensors"
    assert (tmp_path / "cut" / model).read_bytes() == (tmp_path / "whole" / model).read_bytes()


# highway-best too short to learn: 2 rounds of 40 labels from a cheap teacher.
BEST_SHORT = {
    "steps": 80,
    "set": {"rounds": 2, "teacher_budget": 10, "updates_per_round": 10},
    "eval_episodes": 1,
}


def test_highway_best_reports_each_round_s_checkpoint_and_resumes_from_it(tmp_path):
    reports = []
    whole = rl_driving.train(
        "highway-best", tmp_path / "whole", seed=2, on_report=reports.append, **BEST_SHORT
    )
    # One report per round, each with its validation and the checkpoint written after it.
    assert len(reports) == 2
    assert all(r["validation_return"] is not None and r["checkpoint"] for r in reports)

    def stop_after_the_first(report):
        raise KeyError(report["step"])

    with pytest.raises(KeyError):
        rl_driving.train(
            "highway-best", tmp_path / "cut", seed=2, on_report=stop_after_the_first, **BEST_SHORT
        )
    resumed = rl_driving.train("highway-best", tmp_path / "cut", seed=2, resume=True, **BEST_SHORT)
    assert resumed["metrics"]["validations"] == whole["metrics"]["validations"]
    assert resumed["metrics"]["eval"] == whole["metrics"]["eval"]
    model = "model_seed2/model.safetensors"
    assert (tmp_path / "cut" / model).read_bytes() == (tmp_path / "whole" / model).read_bytes()


def test_the_gil_is_released_while_training(tmp_path):
    ticks = []
    done = threading.Event()
    at_reports = []

    def tick():
        while not done.is_set():
            ticks.append(1)
            done.wait(0.001)

    thread = threading.Thread(target=tick)
    thread.start()
    try:
        rl_driving.train(
            "highway-ddqn",
            tmp_path / "run",
            seed=0,
            on_report=lambda report: at_reports.append(len(ticks)),
            **{**SHORT, "steps": 1500, "eval_episodes": 5},
        )
    finally:
        done.set()
        thread.join()
    # Between the first report and the last the other thread ran many times, not only when
    # a report's callback handed it the GIL: a count of its runs against the reports, which
    # the machine's load slows alike, and no time.
    assert len(at_reports) >= 10
    ran = at_reports[-1] - at_reports[0]
    assert ran > 2 * (len(at_reports) - 1), (ran, len(at_reports))


def test_ctrl_c_stops_the_training_soon_and_raises_keyboard_interrupt(tmp_path):
    # 200,000 steps would take half a minute or more; Ctrl-C (as the main thread receives
    # it) after a moment stops the run at its next episode end.
    # Python's own handler, whatever an earlier test (Ray's) left installed.
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    timer = threading.Timer(0.5, _thread.interrupt_main)
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            rl_driving.train("highway-dqn", tmp_path / "run", steps=200_000, eval_episodes=2)
    finally:
        timer.cancel()
        signal.signal(signal.SIGINT, previous)
    # Stopped before its end, however long the machine took to get there: a run that did
    # not see the signal would finish and write its summary.
    assert not (tmp_path / "run" / "summary.json").exists()


def test_a_resumed_run_refuses_a_checkpoint_of_another_run(tmp_path):
    rl_driving.train("highway-ddqn", tmp_path / "run", seed=0, **SHORT)
    (tmp_path / "run" / "summary.json").unlink()
    with pytest.raises(RuntimeError, match="another run"):
        rl_driving.train(
            "highway-ddqn", tmp_path / "run", seed=0, resume=True, **SHORT | {"steps": 400}
        )
    shutil.rmtree(tmp_path / "run")


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"experiment": "highway-fast"}, ValueError, "known ones are: highway-dqn, highway-ddqn"),
        ({"set": {"learning_rat": 1e-4}}, ValueError, "unknown config key `learning_rat`"),
        ({"set": {"batch_size": "many"}}, ValueError, "wrong type"),
        ({"env_set": {"lanes_count": 0}}, ValueError, "lanes_count"),
        ({"env_set": {"lane_count": 3}}, ValueError, "lane_count"),
        ({"steps": 0}, ValueError, "steps = 0: allowed: at least 1"),
        ({"seed": -1}, ValueError, "seed must be a non-negative int"),
        ({"threads": -1}, ValueError, "threads must be a non-negative int"),
        ({"seed": 1.5}, TypeError, "seed must be an int"),
        ({"eval_episodes": 0}, ValueError, "eval_episodes"),
        ({"threads": 0}, ValueError, "threads"),
        ({"set": [("learning_rate", 1e-4)]}, TypeError, "set must be a dict"),
        ({"set": {"learning_rate": float("nan")}}, ValueError, "finite"),
        ({"on_report": 3}, TypeError, "on_report must be callable"),
        (
            {"experiment": "highway-best", "set": {"teacher_share": 1.5}},
            ValueError,
            "teacher_share",
        ),
    ],
)
def test_bad_input_is_an_exception_naming_what_is_wrong(tmp_path, kwargs, error, match):
    args = {"experiment": "highway-ddqn", "out": tmp_path / "run", **SHORT, **kwargs}
    with pytest.raises(error, match=match):
        rl_driving.train(args.pop("experiment"), args.pop("out"), **args)
    # Refused before anything is written.
    assert not (tmp_path / "run").exists()


def test_the_list_of_experiments_is_the_runner_s_and_each_one_trains(tmp_path):
    experiments = rl_driving.training.experiments()
    assert experiments == ("highway-dqn", "highway-ddqn", "highway-reward", "highway-best")
    with pytest.raises(ValueError, match="known ones are") as e:
        rl_driving.train("nope", tmp_path / "run")
    assert tuple(str(e.value).split("known ones are: ")[1].split(", ")) == experiments
    for experiment in experiments:
        rl_driving.training.check_options(experiment, checkpoint_every=0)
    assert not (tmp_path / "run").exists()


def test_changes_cross_as_one_json_object_and_bad_keys_are_named(tmp_path):
    from rl_driving import _native

    # Values of every JSON type arrive as they are: numbers, booleans, lists, objects.
    _native.train_highway(
        "highway-ddqn",
        str(tmp_path / "run"),
        0,
        set_json='{"learning_rate": 0.0001, "double_q": false, "hidden_layers": [64, 64]}',
        env_set_json='{"lanes_count": 3, "observation": {"type": "Kinematics"}}',
        dry_run=True,
    )
    for changes, match in [
        ({"a=b": 1}, "set: `a=b` is not a config key"),
        ({1: 2}, "1 is not a config key"),
        ({"": 2}, "unknown config key ``"),
    ]:
        with pytest.raises(ValueError, match=match):
            rl_driving.training.check_options("highway-ddqn", set=changes)
    with pytest.raises(ValueError, match="env_set must be a JSON object"):
        _native.train_highway("highway-ddqn", str(tmp_path / "run"), 0, env_set_json="[1]")
    assert not (tmp_path / "run").exists()
