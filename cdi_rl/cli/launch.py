"""The console scripts' entry points of cdi_rl: import the command, then run it.

As :mod:`cdi_plan.cli.launch`: a Ctrl-C while a command is imported (torch and SB3 take seconds)
gives the commands' one-line message and exit status 130, not the interpreter's traceback.
"""

from __future__ import annotations

from cdi_plan.cli.launch import starting

__all__ = ["adapt", "experiment", "rm", "train", "world"]


def world() -> None:
    """``cdi-world``."""
    with starting("cdi-world"):
        from cdi_rl.cli.world import main
    main()


def rm() -> None:
    """``cdi-rm``."""
    with starting("cdi-rm"):
        from cdi_rl.cli.rm import main
    main()


def train() -> None:
    """``cdi-train``."""
    with starting("cdi-train"):
        from cdi_rl.cli.train import main
    main()


def adapt() -> None:
    """``cdi-adapt``."""
    with starting("cdi-adapt"):
        from cdi_rl.cli.adapt import main
    main()


def experiment() -> None:
    """``cdi-experiment``."""
    with starting("cdi-experiment"):
        from cdi_rl.cli.experiment import main
    main()
