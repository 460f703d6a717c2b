"""The console scripts' entry points: import the command, then run it.

A Ctrl-C while Python imports a command (click, the parsers, the learner: up to a second or two
on a loaded machine) would print the interpreter's traceback. Each entry point here imports its
command inside :func:`starting`, which turns that interruption into the commands' one-line
message and exit status 130. Nothing has been read or written by then.
"""

from __future__ import annotations

import importlib
import sys
from collections.abc import Iterator
from contextlib import contextmanager

__all__ = ["evaluate", "launch", "learn_ops", "plan", "starting", "walk"]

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


def launch(name: str, module: str, entry: str = "main") -> None:
    """Import ``module`` (a Ctrl-C meanwhile is :func:`starting`'s) and run its ``entry``."""
    with starting(name):
        command = getattr(importlib.import_module(module), entry)
    command()


def learn_ops() -> None:
    """``cdi-learn-ops``."""
    launch("cdi-learn-ops", "cdi_plan.cli.learn_ops")


def walk() -> None:
    """``cdi-walk``."""
    launch("cdi-walk", "cdi_plan.cli.walk")


def evaluate() -> None:
    """``cdi-eval``."""
    launch("cdi-eval", "cdi_plan.cli.evaluate")


def plan() -> None:
    """``cdi-plan``."""
    launch("cdi-plan", "cdi_plan.cli.plan", "run")
