"""What the learning commands share on top of :mod:`cdi_plan.cli.common`, all of it cheap.

Options (seeds, step counts, the config file), the checks a command makes before it imports
torch, SB3 or unified-planning (world and novelty names, the run folder), and where the live
progress line goes.
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import IO, Any, TypeVar

import click
from click.core import ParameterSource

from cdi_plan.cli.common import Failure
from cdi_plan.io.toml import read_toml
from cdi_rl.configs import (
    MAX_SEED,
    TaskConfig,
    TrainConfig,
    config_from_dict,
    load_config,
)
from cdi_rl.envs import PickPlaceWorld, load_world, world_names
from cdi_rl.learning.run_folder import holds_run, is_empty

__all__ = [
    "SEED",
    "STEPS",
    "check_pickplace",
    "check_worlds",
    "config_option",
    "dependency_failure",
    "given",
    "nonempty",
    "progress_stream",
    "read_config",
    "refuse_earlier_run",
    "resumable",
]

F = TypeVar("F", bound=Callable[..., Any])

SEED = click.IntRange(0, MAX_SEED)
"""A seed: NumPy's (and so SB3's) range."""
STEPS = click.IntRange(min=1)
"""A positive number of env steps."""


def config_option(sections: str) -> Callable[[F], F]:
    """Return the ``--config FILE`` option (a TOML file with ``sections``)."""
    return click.option(
        "--config",
        "config_path",
        type=click.Path(dir_okay=False),
        default=None,
        help=f"TOML file with {sections} sections; options given here win over it.",
    )


def nonempty(ctx: click.Context, param: click.Parameter, value: str | None) -> str | None:
    """Refuse an empty name (``--out ''``), which would else pass for no option at all."""
    if value == "":
        raise click.BadParameter("an empty name is not a folder", ctx, param)
    return value


def given(**values: Any) -> dict[str, Any]:
    """Return those of ``values`` (the current command's options) given on the command line.

    An option left at its default (shown by ``--help``) gives way to the config file's value.
    """
    ctx = click.get_current_context()
    defaulted = (ParameterSource.DEFAULT, ParameterSource.DEFAULT_MAP, None)
    return {k: v for k, v in values.items() if ctx.get_parameter_source(k) not in defaulted}


def read_config(
    path: str | None, overrides: dict[str, Any], fallback: dict[str, Any] | None = None
) -> TrainConfig:
    """Return the configuration: the file's (if any) with ``overrides`` (the options given).

    :param fallback: top-level values for the keys neither an option nor the file sets (a
        command's own defaults, such as cdi-adapt's budget).
    :raises InputError: the file cannot be read, or a key or value is bad.
    """
    data = read_toml(path)[0] if path is not None else {}
    extra = {k: v for k, v in (fallback or {}).items() if k not in data and k not in overrides}
    if path is None:
        return config_from_dict({}, **overrides, **extra)
    return load_config(path, **overrides, **extra)


def check_worlds(world: str, novelties: Sequence[str]) -> None:
    """Check that ``world`` is registered and knows each novelty (cheap: no world is run).

    :raises InputError: an unknown world or novelty (the message lists the valid names).
    """
    for novelty in novelties:
        load_world(world, novelty)


def check_pickplace(task: TaskConfig) -> None:
    """Check a task ``cdi-train`` can learn: a novelty of a pick-and-place world.

    :raises Failure: another world, or no novelty (``base``: no operator fails).
    """
    check_worlds(task.world, [task.novelty])
    if not isinstance(load_world(task.world, task.novelty), PickPlaceWorld):
        known = [w for w in world_names() if isinstance(load_world(w), PickPlaceWorld)]
        raise Failure(
            f"--world {task.world}: cdi-train learns the pick-and-place task only (worlds "
            f"{', '.join(known)}); cdi-adapt runs in any world"
        )
    if task.novelty == "base":
        raise Failure("--novelty base breaks no operator: name the novelty whose operator to learn")


def refuse_earlier_run(out: Path, marks: Sequence[str], what: str) -> None:
    """Refuse a run folder that holds a run already (one of ``marks``, or a checkpoint).

    :param what: how to go on anyway, for the message (e.g. ``"pass --overwrite"``).
    :raises Failure: it does.
    """
    if out.exists() and not out.is_dir():
        raise Failure(f"{out}: is a file, not a folder: --out names the run folder")
    if holds_run(out, marks):
        raise Failure(f"{out}: the folder holds an earlier run: {what}, or choose another --out")


def resumable(out: Path) -> Path:
    """Return ``out/config.toml``, checking that ``out`` holds a run to resume.

    :raises Failure: ``out`` is missing, empty, or holds no run.
    """
    if is_empty(out):
        state = "does not exist" if not out.exists() else "is empty"
        raise Failure(f"{out}: the folder {state}: there is no run to resume (drop --resume)")
    config = out / "config.toml"
    if not out.is_dir() or not config.is_file():
        raise Failure(f"{out}: holds no run to resume (config.toml is missing)")
    return config


def dependency_failure(e: ImportError) -> Failure:
    """Return the exit-2 failure of a missing optional dependency (its message says what)."""
    return Failure(str(e) or f"a dependency is missing: {e.name}")


def progress_stream(no_progress: bool) -> IO[str] | None:
    """Return standard error for the live progress line, or ``None``.

    ``None`` with ``--no-progress`` or when standard error is not a terminal (a log file, a
    pipe, a test), as for every cdi command.
    """
    return None if no_progress or not sys.stderr.isatty() else sys.stderr
