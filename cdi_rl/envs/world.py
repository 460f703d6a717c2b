"""The ``World`` seam: everything Algorithms 1 and 2 need to know about a robot's world.

The hybrid agent (Algorithm 1) and Curiosity-Driven Imagination (Algorithm 2) hold no constant
of any one task: they ask a :class:`World` for its environments, its detector, its known domain
and task, its scripted executors, the types of the objects its detector reports, the frames in
which waypoints are measured, and the exploratory pokes worth trying from a failure state.
:func:`cdi_rl.envs.registry.register_world` makes a world available by name (``cdi-adapt
--world NAME``); ``docs/worlds.md`` shows a complete one.

Numpy, Gymnasium and :mod:`cdi_plan` only.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import gymnasium as gym
import numpy as np

from cdi_plan.domain import Domain
from cdi_plan.model import Atom
from cdi_plan.problem import Problem
from cdi_rl.envs.executors import Executor, SnapshotEnv, SymbolicDetector

__all__ = ["Frame", "Poke", "SnapshotEnv", "SymbolicDetector", "World"]


@dataclass(frozen=True, slots=True)
class Frame:
    """A frame in which a checkpoint's waypoint may be measured.

    :ivar name: e.g. ``gripper`` or ``can-gripper``.
    :ivar columns: the observation entries of the position in this frame.
    :ivar objects: the objects whose position it measures (a tie between frames goes to the one
        about the checkpoint's first changed atom).
    """

    name: str
    columns: tuple[int, ...]
    objects: frozenset[str]


class Poke(Protocol):
    """A short scripted exploration episode from the failure state (a *landmark poke*).

    Called with each observation it returns the next action; :attr:`done` turns true once it
    has nothing more to try (the episode then ends early).
    """

    @property
    def done(self) -> bool:
        """Return whether the poke has finished."""
        ...

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        """Return the next action."""
        ...


@runtime_checkable
class World(Protocol):
    """A robot's world as the hybrid agent and CDI see it.

    Implementations are cheap to build; the environments they make are independent copies.
    """

    @property
    def name(self) -> str:
        """Return the world's registry name (``tabletop``, ``robosuite``, ...)."""
        ...

    @property
    def novelty(self) -> str:
        """Return the novelty (``+``-joined names, ``base`` for none) the world was made with."""
        ...

    @property
    def known_domain(self) -> Domain:
        """Return the agent's known domain ``sigma`` (before any novelty)."""
        ...

    @property
    def task(self) -> Problem:
        """Return the task as stated: its objects, believed initial state and goal."""
        ...

    @property
    def object_types(self) -> Mapping[str, str]:
        """Return the type of every object the detector may report."""
        ...

    @property
    def frames(self) -> Sequence[Frame]:
        """Return the waypoint frames of the observation (the first is the default)."""
        ...

    def make_env(self, novelty: str | None = None) -> gym.Env[np.ndarray, np.ndarray]:
        """Return a fresh environment (unwrapped, no time limit) with ``novelty``.

        ``None`` takes the world's own novelty; ``"base"`` is the world without any. The
        environment is a :class:`~cdi_rl.envs.executors.SnapshotEnv`: ``reset(options=
        {"snapshot": s})`` starts an episode in a state its ``snapshot()`` returned.
        """
        ...

    def detector(self, *, fluents: bool = False) -> SymbolicDetector:
        """Return the detector; ``fluents`` adds the numeric fluents to the facts."""
        ...

    def executor(self, action: Atom) -> Executor | None:
        """Return the scripted executor of a ground action of the known domain (``None``: none).

        One executor may serve every grounding of an operator, or each grounding its own.
        """
        ...

    def pokes(self, obs: np.ndarray) -> Sequence[Poke]:
        """Return the exploratory pokes worth trying from ``obs`` (none is fine)."""
        ...
