"""Perceive once per step: the detector's state, computed by one wrapper, read by the others.

:class:`Perceive` sits directly on a world: after every reset and step it runs the detector on
the observation and puts the :class:`~cdi_plan.model.State` into ``info[PERCEPT]``. The wrappers
above it (the ``β`` test, ``T_k``'s recorder, the reward machine) read it with :func:`percept`
instead of running the detector again on the same observation. :func:`quantise` is how a
detector turns a measured float into an exact fluent value on a grid.
"""

from __future__ import annotations

from collections.abc import Mapping
from fractions import Fraction
from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np

from cdi_plan.model import Number, State
from cdi_rl.envs.executors import SymbolicDetector

__all__ = ["PERCEPT", "Perceive", "percept", "quantise"]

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


def quantise(value: float, grid: Fraction | None) -> Number:
    """Return ``value`` as an exact number: the nearest multiple of ``grid``, or exactly.

    Ties round to the even multiple (as :func:`round` does). A whole result is an ``int``.
    Integer arithmetic only: several times faster than :class:`~fractions.Fraction` operators.
    """
    n, d = float(value).as_integer_ratio()  # exact, in lowest terms
    if grid is None:
        return n if d == 1 else Fraction(n, d)
    p, q = grid.numerator, grid.denominator
    cells, rem = divmod(n * q, d * p)  # value / grid = n q / (d p), rounded half to even
    if 2 * rem > d * p or (2 * rem == d * p and cells % 2):
        cells += 1
    top = cells * p
    return top // q if top % q == 0 else Fraction(top, q)
