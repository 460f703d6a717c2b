"""``cdi-plan``: solve a PDDL problem and print the plan, its cost and (``--json``) its states.

Exit status: 0 plan found, 1 no plan (unsolvable), 3 timeout, 2 bad input, missing planner or
Java, or an engine crash, 130 interrupted; every failure prints one line ``cdi-plan: ...`` on
standard error (:mod:`cdi_plan.cli.common`).

The program (:func:`run`, also ``python -m cdi_plan.cli.plan``) starts ENHSP on the files from
a first reading of the command line before it imports click, the PDDL reader or anything else
(:func:`~cdi_plan.planning.early.start_from_argv`), so that the JVM's start-up overlaps with
them. :data:`main` is the click command itself (:mod:`cdi_plan.cli.plan_command`), imported on
first use.
"""

from __future__ import annotations

import contextlib
import signal
import sys
from collections.abc import Iterator
from types import FrameType
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from cdi_plan.cli.plan_command import main

__all__ = ["main", "run"]


def run() -> None:
    """Run ``cdi-plan`` on ``sys.argv``; exit with its status.

    Ctrl-C or ``SIGTERM`` while the early JVM runs and the rest is imported stops the JVM and
    gives the one line and exit status of :mod:`cdi_plan.cli.common` (130, 143), as later.
    """
    from cdi_plan.planning.early import EarlyRun, start_from_argv

    early: EarlyRun | None = None
    try:
        with _terminate_raises():
            early = start_from_argv(sys.argv[1:])
            from cdi_plan.cli.plan_command import main as command
    except (KeyboardInterrupt, _Terminated) as e:
        if early is not None:
            early.cancel()
        stopped = isinstance(e, KeyboardInterrupt)
        sys.stderr.write(f"cdi-plan: {'interrupted' if stopped else 'terminated'}\n")
        sys.exit(130 if stopped else 143)
    try:
        command.main(obj=early)
    finally:
        if early is not None:
            early.cancel()


class _Terminated(BaseException):
    """``SIGTERM`` before the click command takes over."""


@contextlib.contextmanager
def _terminate_raises() -> Iterator[None]:
    def handler(signum: int, frame: FrameType | None) -> None:
        raise _Terminated()

    previous = signal.signal(signal.SIGTERM, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def __getattr__(name: str) -> Any:
    """Import the click command :data:`main` when it is first asked for."""
    if name != "main":
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    from cdi_plan.cli.plan_command import main

    return main


if __name__ == "__main__":  # pragma: no cover
    run()
