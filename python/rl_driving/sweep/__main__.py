"""``python -m rl_driving.sweep``: the sweep's command line (:func:`rl_driving.sweep.main`)."""

import sys

from rl_driving.sweep.cli import main

sys.exit(main())
