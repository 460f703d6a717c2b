"""A one-line progress display of a learning run on a text stream (a terminal's stderr).

Both ``cdi-train`` (:class:`~cdi_rl.learning.callbacks.ProgressCallback`) and ``cdi-adapt``
(:class:`~cdi_rl.cdi.observe.ProgressLine`) draw with :class:`StepBar`: a bar, the steps, the
rate, the last evaluation's success rate and, for CDI, the imagined plan. The commands give it
standard error only when it is a terminal and ``--no-progress`` is not given
(:func:`cdi_rl.cli.options.progress_stream`); the line is cut to the terminal's width, so that
it is redrawn in place.
"""

from __future__ import annotations

import os
from typing import IO

__all__ = ["StepBar", "line_width"]

WIDTH = 160
"""Characters of a line at most (longer text is cut)."""


def line_width(stream: IO[str]) -> int:
    """Return the characters a redrawn line on ``stream`` may hold.

    The width of the terminal ``stream`` is, less one (a line that wraps cannot be redrawn in
    place), and at most :data:`WIDTH`; :data:`WIDTH` when ``stream`` is no terminal.
    """
    try:
        columns = os.get_terminal_size(stream.fileno()).columns
    except (AttributeError, OSError, ValueError):  # not a terminal, or no file descriptor
        return WIDTH
    return max(20, min(WIDTH, columns - 1))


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
        width = line_width(self.stream)
        self.stream.write(text[: width + 1].ljust(width + 1))
        self.stream.flush()

    def close(self) -> None:
        """End the line."""
        self.stream.write("\n")
        self.stream.flush()
