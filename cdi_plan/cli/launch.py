"""The console scripts' entry points: import the command, then run it.

A Ctrl-C while Python imports a command (click, the parsers, the learner: up to a second or two
on a loaded machine) would print the interpreter's traceback. Each entry point here imports its
command inside :func:`starting`, which turns that interruption into the commands' one-line
message and exit status 130. Nothing has been read or written by then.
"""

from __future__ import annotations

import sys
from collections.abc import Iterator
from contextlib import contextmanager

__all__ = ["evaluate", "learn_ops", "plan", "starting", "walk"]

INTERRUPTED = 130
"""Exit status after Ctrl-C (128 + SIGINT), as every command."""


@contextmanager
def starting(name: str) -> Iterator[None]:
    """Turn a Ctrl-C while ``name`` is imported into one line on stderr and exit 130."""
    try:
        yield
    except KeyboardInterrupt:
        sys.stderr.write(f"{name}: interrupted while starting; nothing was read or written\n")
        raise SystemExit(INTERRUPTED) from None


def learn_ops() -> None:
    """``cdi-learn-ops``."""
    with starting("cdi-learn-ops"):
        from cdi_plan.cli.learn_ops import main
    main()


def walk() -> None:
    """``cdi-walk``."""
    with starting("cdi-walk"):
        from cdi_plan.cli.walk import main
    main()


def evaluate() -> None:
    """``cdi-eval``."""
    with starting("cdi-eval"):
        from cdi_plan.cli.evaluate import main
    main()


def plan() -> None:
    """``cdi-plan``."""
    with starting("cdi-plan"):
        from cdi_plan.cli.plan import run
    run()
