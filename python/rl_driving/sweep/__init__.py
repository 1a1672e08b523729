r"""``python -m rl_driving.sweep``: settings x seeds of a highway experiment, on Ray Tune.

Each (setting, seed) is one Tune trial on one CPU, which runs :func:`rl_driving.train` (the
Rust trainer, the GIL released) and reports to Tune at every checkpoint the trainer writes,
with that checkpoint. A trial that is restarted (``max_failures``, or the sweep brought back
with ``restore``) copies its last Tune checkpoint back into its run folder and resumes,
which ends with exactly the result of an uninterrupted trial. At the end the sweep writes,
in its folder:

- ``table.md``: one row per setting over its seeds (mean return and its standard error,
  crash rate, speed), and each setting against the first (Welch's t-test and a bootstrap
  interval on the difference of mean returns and of crash rates);
- ``curves.svg``: the training curves, mean over seeds with a band of one standard deviation;
- ``results.json``: every trial's numbers, the per-setting rows, the comparisons, timings.

Ray runs locally unless ``address`` is given, on the loopback address only, without its
dashboard and with usage statistics off. On a cluster (``ray start --head``, then
``ray start --address=HEAD:6379`` on every other node, or a KubeRay ``RayCluster``),
``address`` names it and ``storage_path`` must be a folder (or ``s3://``/``gs://`` URI) that
every node reaches.

Example::

    python -m rl_driving.sweep highway-dqn --grid 'set.double_q=[false, true]' \\
        --seeds 20 --steps 20000 --out results/sweeps/dqn-vs-ddqn-20k
"""

from rl_driving.sweep.cli import main, spec_from_args
from rl_driving.sweep.report import WALL_CLOCK_COLUMNS, mean_curves, table_markdown, write_outputs
from rl_driving.sweep.run import SweepResult, run_sweep
from rl_driving.sweep.spec import SPEC_FILE, Setting, SweepSpec, grid, load_spec
from rl_driving.sweep.statistics import (
    BOOTSTRAP_RESAMPLES,
    BOOTSTRAP_SEED,
    bootstrap_interval,
    compare_settings,
    regularized_beta,
    setting_rows,
    student_t_two_sided,
    welch,
)
from rl_driving.sweep.trial import RESULT_KEYS, SimulatedInterruption, final_metrics

__all__ = [
    "BOOTSTRAP_RESAMPLES",
    "BOOTSTRAP_SEED",
    "RESULT_KEYS",
    "SPEC_FILE",
    "WALL_CLOCK_COLUMNS",
    "Setting",
    "SimulatedInterruption",
    "SweepResult",
    "SweepSpec",
    "bootstrap_interval",
    "compare_settings",
    "final_metrics",
    "grid",
    "load_spec",
    "main",
    "mean_curves",
    "regularized_beta",
    "run_sweep",
    "setting_rows",
    "spec_from_args",
    "student_t_two_sided",
    "table_markdown",
    "welch",
    "write_outputs",
]
