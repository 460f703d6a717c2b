"""Record the symbolic transitions an agent experiences as JSON lines (``docs/transitions.md``).

Unlabelled (the paper's exploration setting): one line each time the detector's boolean facts
change (or, with ``on="state"``, any fluent too), from the state where the previous segment ended,
with the steps taken as ``cost``. Labelled: between :meth:`TransitionRecorder.begin` and
:meth:`TransitionRecorder.end` the whole executor run is one line with its ``action`` and
``success``.
"""

from __future__ import annotations

import contextlib
import json
from collections.abc import Mapping
from pathlib import Path
from typing import IO, Any, Literal, SupportsFloat

import gymnasium as gym
import numpy as np

from cdi_plan.exceptions import InputError
from cdi_plan.io.files import atomic_output
from cdi_plan.io.transitions import number_text, state_to_json
from cdi_plan.model import Atom, State
from cdi_rl.envs.executors import SymbolicDetector

__all__ = ["TransitionRecorder", "number_text", "state_to_json"]


class TransitionRecorder(gym.Wrapper[np.ndarray, np.ndarray, np.ndarray, np.ndarray]):
    """Write symbolic transitions of the wrapped world to a JSON-lines sink.

    :param env: the world.
    :param sink: a path or an open text stream (left open on :meth:`close`). A path is
        replaced atomically when the recorder is closed: until then the lines go to a temporary
        file beside it, so that a crash leaves the earlier file as it was.
    :param detector: the world's detector (observation -> symbolic state).
    :param object_types: the PDDL type of each object the detector names (others: ``object``).
    :param on: ``"facts"``: a line when a boolean fact changes; ``"state"``: when anything does.
    :param episode_prefix: episode ids are this prefix and a counter of resets.
    :raises InputError: ``on`` is neither ``"facts"`` nor ``"state"``, or the path cannot be
        written (a folder, a FIFO, a device; its folder is missing).
    """

    def __init__(
        self,
        env: gym.Env[np.ndarray, np.ndarray],
        sink: str | Path | IO[str],
        detector: SymbolicDetector,
        *,
        object_types: Mapping[str, str] | None = None,
        on: Literal["facts", "state"] = "facts",
        episode_prefix: str = "",
    ) -> None:
        super().__init__(env)
        if on not in ("facts", "state"):
            raise InputError(f"on must be 'facts' or 'state', not {on!r}")
        self.detector = detector
        self._types = dict(object_types or {})
        self._file = contextlib.ExitStack()
        self._out: IO[str] = (
            self._file.enter_context(atomic_output(sink)) if isinstance(sink, (str, Path)) else sink
        )
        self._on = on
        self._prefix = episode_prefix
        self._episodes = -1
        self._state: State | None = None
        self._steps = 0
        self._label: tuple[Atom, State, int] | None = None
        self._objects_seen: set[str] = set()
        self.lines_written = 0

    @property
    def episode(self) -> str:
        """Return the id of the current episode."""
        return f"{self._prefix}{max(self._episodes, 0)}"

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Reset the world and start a new episode id."""
        obs, info = self.env.reset(seed=seed, options=options)
        self._episodes += 1
        self._state = self.detector(obs)
        self._steps = 0
        self._label = None
        self._objects_seen = set()
        return obs, info

    def step(
        self, action: np.ndarray
    ) -> tuple[np.ndarray, SupportsFloat, bool, bool, dict[str, Any]]:
        """Step the world; write a line if the symbolic state changed outside a labelled run."""
        if self._state is None:
            raise InputError("TransitionRecorder.step called before reset")
        obs, reward, terminated, truncated, info = self.env.step(action)
        state = self.detector(obs)
        self._steps += 1
        if self._label is None and self._changed(self._state, state):
            self._write(self._state, state, self._steps, None, True)
            self._state, self._steps = state, 0
        elif self._label is not None:
            self._state = state
        return obs, reward, terminated, truncated, info

    def begin(self, action: Atom) -> None:
        """Start a labelled run of ``action``: the next :meth:`end` writes it as one line."""
        if self._state is None:
            raise InputError("TransitionRecorder.begin called before reset")
        self._label = (action, self._state, self._steps)

    def end(self, success: bool = True) -> None:
        """Write the labelled run started by :meth:`begin` (skipped if it succeeded unchanged)."""
        if self._label is None or self._state is None:
            raise InputError("TransitionRecorder.end called without begin")
        action, start, steps0 = self._label
        cost = self._steps - steps0
        if not success or self._changed(start, self._state):
            self._write(start, self._state, cost, action, success)
        self._label = None
        self._steps = 0

    def close(self) -> None:
        """Put the file in place if the recorder writes to a path, then close the world."""
        self._file.close()
        super().close()

    def _changed(self, a: State, b: State) -> bool:
        return a.facts != b.facts if self._on == "facts" else a != b

    def _write(self, s: State, s2: State, cost: int, action: Atom | None, success: bool) -> None:
        extra: dict[str, Any] = {}
        if action is not None:
            extra["action"] = str(action)
        if cost > 0:
            extra["cost"] = cost
        extra["episode"] = self.episode
        if not success:
            extra["success"] = False
        names = s.objects() | s2.objects()
        if not names <= self._objects_seen:  # first line of an episode, or new objects seen
            extra["objects"] = {n: self._types.get(n, "object") for n in sorted(names)}
            self._objects_seen |= names
        rest = json.dumps(extra, separators=(",", ":"))[1:]
        head = f'{{"state":{state_to_json(s)},"next_state":{state_to_json(s2)},'
        self._out.write(head + rest + "\n")
        self.lines_written += 1
