"""The symbolic experience ``T_k`` of a learner, and the waypoints it offers a dense potential.

:class:`Experience` is a Gymnasium wrapper that watches the detector's boolean facts: each time
they change it closes a *segment*, an unlabelled :class:`~cdi_plan.model.Transition` from the
state where the previous segment ended (with the steps taken as ``cost``, as
:class:`~cdi_rl.envs.TransitionRecorder` writes them), and notes where the agent was when it
entered the new state (*entries*). Episodes are handed over whole: :meth:`Experience.pop`
returns the episodes finished since the last call (a vectorised env resets before a callback
sees the end of an episode, so the wrapper keeps them).

:class:`Waypoints` turns entries into the waypoints of a plan's checkpoints: for a checkpoint
(atoms added and deleted by a plan step), the mean position of the entries into states where
it holds from states where it did not, in the *frame* where those entries are the most tightly
clustered (the world's frames: in pick-and-place the gripper's position, or its offset to the
can, since reaching a can that moves is a point in the can's frame). A checkpoint never entered
has no waypoint (NaN).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np

from cdi_plan.model import Atom, State, Transition
from cdi_rl.envs.perception import percept
from cdi_rl.envs.world import Frame

__all__ = ["Entry", "Episode", "Experience", "Waypoints"]

TIE = 1e-3
"""Spreads (m) closer than this are a tie."""


@dataclass(frozen=True, slots=True)
class Entry:
    """The agent entered ``facts`` from ``previous`` with observation ``obs``."""

    previous: frozenset[Atom]
    facts: frozenset[Atom]
    obs: np.ndarray = field(repr=False, compare=False)


@dataclass(frozen=True, slots=True)
class Episode:
    """One finished episode: its segments, the states it passed through, the steps each took.

    :ivar transitions: the segments, in order.
    :ivar states: the boolean states at the segment boundaries (the first is the start).
    :ivar times: the step at which each of ``states`` was entered.
    :ivar steps: the episode's length.
    """

    transitions: tuple[Transition, ...]
    states: tuple[frozenset[Atom], ...]
    times: tuple[int, ...]
    steps: int


class Experience(gym.Wrapper[Any, Any, Any, Any]):
    """Record segments and entries of the wrapped env (see the module docstring).

    :param env: the env (observations in the layout ``frames`` index), with a
        :class:`~cdi_rl.envs.perception.Perceive` below (only the facts it saw are used).
    :param max_entries: entries kept (the oldest are dropped beyond it).
    :param episode_prefix: episode ids of the transitions are this prefix and a counter.
    """

    def __init__(
        self,
        env: gym.Env[Any, Any],
        *,
        max_entries: int = 20_000,
        episode_prefix: str = "",
    ) -> None:
        super().__init__(env)
        self.max_entries = max_entries
        self.prefix = episode_prefix
        self.entries: list[Entry] = []
        self.episodes = 0
        self._finished: list[Episode] = []
        self._open: tuple[list[Transition], list[frozenset[Atom]], list[int]] | None = None
        self._facts: frozenset[Atom] = frozenset()
        self._t = 0
        self._since = 0
        self.watch: Callable[[frozenset[Atom]], None] | None = None
        """Called with the new facts each time they change within an episode."""

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Any, dict[str, Any]]:
        """Close the current episode and start another."""
        self._close()
        obs, info = self.env.reset(seed=seed, options=options)
        self._facts = percept(info).facts
        self._open = ([], [self._facts], [0])
        self._t = self._since = 0
        return obs, info

    def step(self, action: Any) -> tuple[Any, SupportsFloat, bool, bool, dict[str, Any]]:
        """Step; close a segment when the facts change."""
        obs, reward, terminated, truncated, info = self.env.step(action)
        self._t += 1
        self._since += 1
        facts = percept(info).facts
        if facts != self._facts and self._open is not None:
            transitions, states, times = self._open
            transitions.append(
                Transition(
                    State(self._facts),
                    State(facts),
                    cost=self._since,
                    episode=f"{self.prefix}{self.episodes}",
                )
            )
            states.append(facts)
            times.append(self._t)
            self.entries.append(Entry(self._facts, facts, np.asarray(obs, dtype=np.float64)))
            if len(self.entries) > self.max_entries:
                del self.entries[: len(self.entries) - self.max_entries]
            self._facts, self._since = facts, 0
            if self.watch is not None:
                self.watch(facts)
        return obs, reward, terminated, truncated, info

    def _close(self) -> None:
        if self._open is None:
            return
        transitions, states, times = self._open
        self._finished.append(Episode(tuple(transitions), tuple(states), tuple(times), self._t))
        self._open = None
        self.episodes += 1

    def pop(self, *, close: bool = False) -> list[Episode]:
        """Return the episodes finished since the last call (``close``: the current one too)."""
        if close:
            self._close()
        out, self._finished = self._finished, []
        return out


@dataclass(slots=True)
class Waypoints:
    """Waypoints of checkpoints from entries (see the module docstring).

    :param frames: frame name -> observation entries (all of the same length); the first is
        the default frame.
    :param objects: frame name -> the objects whose position it measures.
    """

    frames: Mapping[str, tuple[int, ...]]
    objects: Mapping[str, frozenset[str]]

    @classmethod
    def of(cls, frames: Sequence[Frame]) -> Waypoints:
        """Return the waypoints of a world's frames (:attr:`cdi_rl.envs.world.World.frames`)."""
        return cls({f.name: f.columns for f in frames}, {f.name: f.objects for f in frames})

    @staticmethod
    def hits(
        entries: Sequence[Entry], add: frozenset[Atom], delete: frozenset[Atom]
    ) -> np.ndarray | None:
        """Return the observations of the entries into the checkpoint (``None``: none)."""

        def holds(facts: frozenset[Atom]) -> bool:
            return add <= facts and not (delete & facts)

        found = [e.obs for e in entries if holds(e.facts) and not holds(e.previous)]
        return np.vstack(found) if found else None

    def waypoint(
        self, entries: Sequence[Entry], add: frozenset[Atom], delete: frozenset[Atom]
    ) -> tuple[str, np.ndarray] | None:
        """Return ``(frame, point)`` of the checkpoint that adds ``add`` and deletes ``delete``.

        ``None`` when no entry reached it.
        """
        obs = self.hits(entries, add, delete)
        if obs is None:
            return None
        return self._tightest(obs, add, delete)

    def _tightest(
        self, obs: np.ndarray, add: frozenset[Atom], delete: frozenset[Atom]
    ) -> tuple[str, np.ndarray] | None:
        first = min(add) if add else (min(delete) if delete else None)
        about = frozenset(first.args) if first is not None else frozenset()
        scored: list[tuple[float, bool, int, str, np.ndarray]] = []
        for i, (name, cols) in enumerate(self.frames.items()):
            pts = obs[:, list(cols)]
            if not np.any(pts):
                continue  # e.g. the can's frame in the dark
            centre = pts.mean(axis=0)
            spread = float(np.linalg.norm(pts - centre, axis=1).mean())
            fits = bool(self.objects.get(name)) and self.objects[name] <= about
            scored.append((spread, fits, i, name, centre))
        if not scored:
            return None
        least = min(s[0] for s in scored)
        ties = [s for s in scored if s[0] <= least + TIE]
        best = min(ties, key=lambda s: (not s[1], s[0], s[2]))
        return best[3], best[4]

    def for_steps(
        self,
        entries: Sequence[Entry],
        steps: Iterable[tuple[frozenset[Atom], frozenset[Atom]]],
        origin: np.ndarray,
        min_leg: float = 0.05,
    ) -> tuple[np.ndarray, np.ndarray, tuple[tuple[int, ...], ...]]:
        """Return points, leg lengths and frame columns for a plan's checkpoints, in order.

        A checkpoint without a waypoint gets a NaN point and a leg of 1. A leg's length is the
        distance, in the waypoint's frame, from where the agent was when it reached the previous
        checkpoint (the mean of those entries; ``origin``, the start observation, for the first)
        to the waypoint, at least ``min_leg``.
        """
        names = list(self.frames)
        default = self.frames[names[0]]
        points, legs, cols = [], [], []
        before = np.asarray(origin, dtype=np.float64)[None, :]
        for add, delete in steps:
            obs = self.hits(entries, add, delete)
            found = None if obs is None else self._tightest(obs, add, delete)
            if found is None or obs is None:
                points.append(np.full(len(default), np.nan))
                legs.append(1.0)
                cols.append(tuple(default))
                continue
            name, point = found
            frame = list(self.frames[name])
            start = before[:, frame].mean(axis=0)
            points.append(point)
            legs.append(max(float(np.linalg.norm(point - start)), min_leg))
            cols.append(tuple(frame))
            before = obs
        return np.array(points, dtype=np.float64), np.array(legs), tuple(cols)
