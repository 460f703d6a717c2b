"""What a CDI run tells the outside while it learns: evaluation rows and a progress line.

:func:`~cdi_rl.cdi.discover.discover` reports to an :class:`Observer`; it writes nothing itself.
:class:`ProgressLine` draws a one-line live display on a text stream (a terminal's stderr),
:class:`LiveCurve` keeps an ``eval.csv`` up to date, :class:`TransitionLog` writes ``T_k`` as
JSON lines, :class:`Observers` joins several.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Protocol

from cdi_plan.io.transitions import transition_to_json
from cdi_plan.model import Transition
from cdi_rl.learning.eval_log import write_rows
from cdi_rl.learning.progress import StepBar

__all__ = ["LiveCurve", "Observer", "Observers", "Progress", "ProgressLine", "TransitionLog"]

EvalRow = Mapping[str, float | str]
"""One evaluation of a CDI run (the columns of :data:`~cdi_rl.learning.eval_log.ADAPT_FIELDS`)."""


@dataclass(frozen=True, slots=True)
class Progress:
    """Where a CDI run stands.

    :ivar steps: env steps so far (training, pokes and repair tests).
    :ivar total: the budget.
    :ivar rate: env steps per second of wall time.
    :ivar success: the last evaluation's success rate.
    :ivar operators: the operators of ``sigma_im``.
    :ivar plan: the imagined plan, as text.
    """

    steps: int
    total: int
    rate: float
    success: float
    operators: int
    plan: str


class Observer(Protocol):
    """Receives a CDI run's evaluations and progress."""

    def evaluated(self, rows: Sequence[EvalRow]) -> None:
        """Take every evaluation row so far (the last is new)."""
        ...

    def progress(self, status: Progress) -> None:
        """Take the run's progress (at most every half second, and at the end)."""
        ...

    def recorded(self, transitions: Sequence[Transition]) -> None:
        """Take the symbolic transitions the run experienced (``T_k``), once, at its end."""
        ...

    def close(self) -> None:
        """End the run's report."""
        ...


class ProgressLine:
    """Draw :class:`Progress` as one line on ``stream``, redrawn in place (for a terminal)."""

    def __init__(self, stream: IO[str]) -> None:
        self.stream = stream
        self._bar: StepBar | None = None

    def evaluated(self, rows: Sequence[EvalRow]) -> None:
        """Ignore rows (the line shows the last success rate)."""

    def progress(self, status: Progress) -> None:
        """Redraw the line."""
        if self._bar is None:
            self._bar = StepBar(self.stream, status.total)
        extra = f"ops {status.operators} | plan {status.plan}"
        self._bar.draw(status.steps, status.rate, status.success, extra)

    def recorded(self, transitions: Sequence[Transition]) -> None:
        """Ignore the transitions."""

    def close(self) -> None:
        """End the line."""
        if self._bar is not None:
            self._bar.close()


class LiveCurve:
    """Rewrite ``eval.csv`` at every evaluation (the live curve of a run)."""

    def __init__(self, path: Path) -> None:
        self.path = path

    def evaluated(self, rows: Sequence[EvalRow]) -> None:
        """Write every row so far."""
        write_rows(self.path, rows)

    def progress(self, status: Progress) -> None:
        """Ignore progress."""

    def recorded(self, transitions: Sequence[Transition]) -> None:
        """Ignore the transitions."""

    def close(self) -> None:
        """Nothing to close (the file is written whole each time)."""


class TransitionLog:
    """Write the run's symbolic transitions to a JSON-lines file (``cdi-learn-ops`` reads it)."""

    def __init__(self, path: Path) -> None:
        self.path = path

    def evaluated(self, rows: Sequence[EvalRow]) -> None:
        """Ignore rows."""

    def progress(self, status: Progress) -> None:
        """Ignore progress."""

    def recorded(self, transitions: Sequence[Transition]) -> None:
        """Write the transitions, one JSON object a line."""
        with self.path.open("w", encoding="utf-8") as f:
            for t in transitions:
                f.write(transition_to_json(t) + "\n")

    def close(self) -> None:
        """Nothing to close (the file is written whole)."""


class Observers:
    """Forward to several observers, in order."""

    def __init__(self, *observers: Observer) -> None:
        self.observers = observers

    def evaluated(self, rows: Sequence[EvalRow]) -> None:
        """Forward the rows."""
        for o in self.observers:
            o.evaluated(rows)

    def progress(self, status: Progress) -> None:
        """Forward the progress."""
        for o in self.observers:
            o.progress(status)

    def recorded(self, transitions: Sequence[Transition]) -> None:
        """Forward the transitions."""
        for o in self.observers:
            o.recorded(transitions)

    def close(self) -> None:
        """Close every observer."""
        for o in self.observers:
            o.close()
