"""Config dicts to JSON for the native module, numpy scalars and arrays included."""

import json
from typing import Any

import numpy as np


def _plain(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    raise TypeError(
        f"config values must be JSON-like (numbers, strings, lists, dicts, None), "
        f"got {type(value).__name__}: {value!r}"
    )


def dumps(value: Any) -> str:
    """The JSON text of a config dict; a value JSON cannot hold is a ``TypeError``."""
    try:
        return json.dumps(value, default=_plain, allow_nan=False)
    except ValueError as e:
        raise ValueError(f"config values must be finite numbers: {e}") from None
