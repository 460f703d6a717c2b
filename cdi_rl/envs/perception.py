"""Perceive once per step: the detector's state, computed by one wrapper, read by the others.

:class:`Perceive` sits directly on a world: after every reset and step it runs the detector on
the observation and puts the :class:`~cdi_plan.model.State` into ``info[PERCEPT]``. The wrappers
above it (the ``β`` test, ``T_k``'s recorder, the reward machine) read it with :func:`percept`
instead of running the detector again on the same observation.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np

from cdi_plan.model import State
from cdi_rl.envs.executors import SymbolicDetector

__all__ = ["PERCEPT", "Perceive", "percept"]

PERCEPT = "percept"
"""The ``info`` key of the symbolic state :class:`Perceive` saw."""


class Perceive(gym.Wrapper[np.ndarray, np.ndarray, np.ndarray, np.ndarray]):
    """Put the detector's state of every observation into ``info[PERCEPT]``.

    :param env: the world.
    :param detector: observation -> symbolic state.
    """

    def __init__(self, env: gym.Env[np.ndarray, np.ndarray], detector: SymbolicDetector) -> None:
        super().__init__(env)
        self.detector = detector

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Reset and perceive."""
        obs, info = self.env.reset(seed=seed, options=options)
        return obs, {**info, PERCEPT: self.detector(obs)}

    def step(
        self, action: np.ndarray
    ) -> tuple[np.ndarray, SupportsFloat, bool, bool, dict[str, Any]]:
        """Step and perceive."""
        obs, reward, terminated, truncated, info = self.env.step(action)
        return obs, reward, terminated, truncated, {**info, PERCEPT: self.detector(obs)}


def percept(info: Mapping[str, Any]) -> State:
    """Return the state :class:`Perceive` put into a step's ``info``.

    :raises KeyError: no :class:`Perceive` wraps the world below.
    """
    state = info.get(PERCEPT)
    if not isinstance(state, State):
        raise KeyError(f"info has no {PERCEPT!r}: wrap the world in Perceive(env, detector)")
    return state
