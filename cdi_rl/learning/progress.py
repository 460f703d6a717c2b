"""A one-line progress display of a learning run on a text stream (a terminal's stderr).

Both ``cdi-train`` (:class:`~cdi_rl.learning.callbacks.ProgressCallback`) and ``cdi-adapt``
(:class:`~cdi_rl.cdi.observe.ProgressLine`) draw with :class:`StepBar`: a bar, the steps, the
rate, the last evaluation's success rate and, for CDI, the imagined plan.
"""

from __future__ import annotations

from typing import IO

__all__ = ["StepBar"]

WIDTH = 160
"""Characters of a line (longer text is cut)."""


class StepBar:
    """Redraw one line on ``stream``: ``[####....] 1200/5000 steps 85 steps/s success 0.40``.

    :param stream: where to draw.
    :param total: the steps at the end of the run.
    :param bar: the bar's width in characters.
    """

    def __init__(self, stream: IO[str], total: int, bar: int = 30) -> None:
        self.stream, self.total, self.bar = stream, total, bar

    def draw(self, steps: int, rate: float, success: float | None, extra: str = "") -> None:
        """Redraw the line (``success`` ``None``: no evaluation yet)."""
        done = min(steps, self.total)
        filled = int(self.bar * done / max(self.total, 1))
        shown = "-" if success is None else f"{success:.2f}"
        text = (
            f"\r[{'#' * filled}{'.' * (self.bar - filled)}] {done}/{self.total} steps "
            f"{rate:6.1f} steps/s  success {shown}"
        )
        if extra:
            text += f" | {extra}"
        self.stream.write(text[:WIDTH].ljust(WIDTH))
        self.stream.flush()

    def close(self) -> None:
        """End the line."""
        self.stream.write("\n")
        self.stream.flush()
