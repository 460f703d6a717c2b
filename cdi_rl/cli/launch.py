"""The console scripts' entry points of cdi_rl: import the command, then run it.

As :mod:`cdi_plan.cli.launch`: a Ctrl-C while a command is imported (torch and SB3 take seconds)
gives the commands' one-line message and exit status 130, not the interpreter's traceback.
"""

from __future__ import annotations

from cdi_plan.cli.launch import launch

__all__ = ["adapt", "experiment", "rm", "train", "world"]


def world() -> None:
    """``cdi-world``."""
    launch("cdi-world", "cdi_rl.cli.world")


def rm() -> None:
    """``cdi-rm``."""
    launch("cdi-rm", "cdi_rl.cli.rm")


def train() -> None:
    """``cdi-train``."""
    launch("cdi-train", "cdi_rl.cli.train")


def adapt() -> None:
    """``cdi-adapt``."""
    launch("cdi-adapt", "cdi_rl.cli.adapt")


def experiment() -> None:
    """``cdi-experiment``."""
    launch("cdi-experiment", "cdi_rl.cli.experiment")
