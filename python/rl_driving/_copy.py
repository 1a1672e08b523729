"""Copies of the envs: an exact ``copy.deepcopy``, and pickles of the constructor arguments."""

from __future__ import annotations

import copy
from typing import Any

import gymnasium as gym


class Copyable(gym.Env):
    """Exact ``copy.deepcopy``; pickling keeps the constructor arguments (``EzPickle``).

    A deep copy carries the native core's whole state (the scene, the generator, the time),
    as planners copy an env. A pickle carries what ``__init__`` took, as Gymnasium's
    ``EzPickle`` envs do: unpickled, the env needs a reset.
    """

    _init_kwargs: dict[str, Any]
    """The arguments that rebuild this env with ``type(self)(**kwargs)``."""

    def __deepcopy__(self, memo: dict[int, Any]) -> Any:
        clone = type(self).__new__(type(self))
        memo[id(self)] = clone
        for key, value in self.__dict__.items():
            setattr(clone, key, copy.deepcopy(value, memo))
        return clone

    def __getstate__(self) -> dict[str, Any]:
        return dict(self._init_kwargs)

    def __setstate__(self, state: dict[str, Any]) -> None:
        type(self).__init__(self, **state)
