"""``cdi-walk``: write random-walk transitions of PDDL problems as JSON lines."""

from __future__ import annotations

import os
import sys
import tempfile
from collections.abc import Iterable
from dataclasses import replace
from pathlib import Path
from typing import TextIO

import click

from cdi_plan.exceptions import InputError

__all__ = ["main"]


@click.command(context_settings={"help_option_names": ["-h", "--help"]})
@click.argument("domain", type=str)
@click.argument("problem", type=str)
@click.option(
    "-n",
    "--transitions",
    "n",
    type=click.IntRange(min=0),
    default=1000,
    show_default=True,
    help="Number of transitions to write.",
)
@click.option("--seed", type=int, default=0, show_default=True, help="Seed of the random walk.")
@click.option(
    "--problem",
    "more_problems",
    type=str,
    multiple=True,
    metavar="PROBLEM",
    help="Another problem of the same domain; episodes cycle through all problems. Repeatable.",
)
@click.option(
    "-o",
    "--output",
    type=str,
    default="-",
    show_default=True,
    help="Output file ('-' for standard output); written atomically.",
)
@click.option(
    "--no-action",
    is_flag=True,
    help='Leave out the "action" key (unlabelled exploration data).',
)
@click.option(
    "--episode-length",
    type=click.IntRange(min=1),
    default=50,
    show_default=True,
    help="Reset to the initial state after this many steps (and at dead ends).",
)
def main(
    domain: str,
    problem: str,
    n: int,
    seed: int,
    more_problems: tuple[str, ...],
    output: str,
    no_action: bool,
    episode_length: int,
) -> None:
    """Write N random-walk transitions of PROBLEM (a PDDL problem of DOMAIN) as JSON lines.

    The format is described in docs/transitions.md. Bad input exits with status 2 and one line
    'FILE:LINE: what is wrong'.
    """
    try:
        for path in (domain, problem, *more_problems):
            _check_file(path)
        from cdi_plan.io.transitions import transition_to_json
        from cdi_plan.planning.walk import random_walk

        records = random_walk(
            domain, [problem, *more_problems], n, seed=seed, episode_length=episode_length
        )
        lines = (
            transition_to_json(
                replace(r.transition, action=None) if no_action else r.transition, r.objects
            )
            + "\n"
            for r in records
        )
        count = _write(lines, output)
    except InputError as err:
        click.echo(str(err), err=True)
        sys.exit(2)
    except ImportError as err:
        click.echo(f"cdi-walk needs unified-planning: pip install 'cdi[planner]' ({err})", err=True)
        sys.exit(2)
    if output != "-":
        click.echo(f"wrote {count} transitions to {output}", err=True)


def _check_file(path: str) -> None:
    """Fail early, before importing unified-planning, on a path that is not a file."""
    if not Path(path).is_file():
        reason = "is a directory, not a PDDL file" if Path(path).is_dir() else "no such file"
        raise InputError(reason, path)


def _write(lines: Iterable[str], output: str) -> int:
    """Write ``lines`` to ``output`` (atomically for a file); return how many were written."""
    if output == "-":
        return _copy(lines, sys.stdout)
    target = Path(output)
    if target.is_dir():
        raise InputError("is a directory", output)
    parent = target.parent if str(target.parent) else Path(".")
    if not parent.is_dir():
        raise InputError("the output folder does not exist", output)
    fd, tmp = tempfile.mkstemp(dir=parent, prefix=f".{target.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8", newline="\n") as f:
            count = _copy(lines, f)
        os.replace(tmp, target)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return count


def _copy(lines: Iterable[str], out: TextIO) -> int:
    count = 0
    for line in lines:
        out.write(line)
        count += 1
    return count
