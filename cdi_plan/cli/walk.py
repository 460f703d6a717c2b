"""``cdi-walk``: write random-walk transitions of PDDL problems as JSON lines.

Exit status: 0 the transitions are written; 2 bad input (a missing or invalid PDDL file, a
problem that does not fit the domain, a feature the simulator lacks, an output that cannot be
written or is an input); 130 interrupted. The files are checked as every cdi command checks
PDDL (:mod:`cdi_plan.io.pddl_read`) before unified-planning is imported and simulates them.
"""

from __future__ import annotations

import sys
from collections.abc import Iterable
from dataclasses import replace
from typing import TextIO

import click

from cdi_plan.cli.common import Failure, check_outputs, command, progress, progress_option

__all__ = ["main"]


@command(
    "cdi-walk",
    exit_status="0 the transitions are written; 2 bad input (a missing or invalid PDDL "
    "file, a problem that does not fit the domain, an output that cannot be written; an "
    "existing output is kept); 130 interrupted.",
)
@click.argument("domain", metavar="DOMAIN.pddl")
@click.argument("problem", metavar="PROBLEM.pddl")
@click.option(
    "-n",
    "--transitions",
    "n",
    type=click.IntRange(min=0),
    default=1000,
    help="Number of transitions to write.",
)
@click.option("--seed", type=int, default=0, help="Seed of the random walk (any integer).")
@click.option(
    "--problem",
    "more_problems",
    multiple=True,
    metavar="PROBLEM.pddl",
    help="Another problem of the same domain; episodes cycle through all problems. Repeatable.",
)
@click.option(
    "-o",
    "--output",
    default="-",
    metavar="FILE.jsonl",
    help="Output file ('-': standard output); written atomically.",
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
    help="Reset to the initial state after this many steps (and at dead ends).",
)
@progress_option
def main(
    domain: str,
    problem: str,
    n: int,
    seed: int,
    more_problems: tuple[str, ...],
    output: str,
    no_action: bool,
    episode_length: int,
    no_progress: bool,
) -> None:
    """Write N random-walk transitions of PROBLEM.pddl (a problem of DOMAIN.pddl) as JSON lines.

    The format is described in docs/transitions.md.
    """
    problems = [problem, *more_problems]
    check_outputs({"-o/--output": output}, [domain, *problems])
    from cdi_plan.io.pddl_read import read_pddl_domain, read_pddl_problem

    parsed = read_pddl_domain(domain)
    for path in problems:
        read_pddl_problem(path, parsed)
    try:
        from cdi_plan.io.transitions import transition_to_json
        from cdi_plan.planning.walk import random_walk
    except ImportError as err:
        raise Failure(
            f"cdi-walk needs unified-planning: pip install 'cdi[planner]' ({err})"
        ) from None
    records = random_walk(domain, problems, n, seed=seed, episode_length=episode_length)
    shown = progress(records, enabled=not no_progress, total=n, unit="step", desc="walking")
    lines = (
        transition_to_json(
            replace(r.transition, action=None) if no_action else r.transition, r.objects
        )
        + "\n"
        for r in shown
    )
    count = _write(lines, output)
    if output != "-":
        click.echo(f"cdi-walk: wrote {count} transitions to {output}", err=True)


def _write(lines: Iterable[str], output: str) -> int:
    """Write ``lines`` to ``output`` (atomically for a file); return how many were written."""
    from cdi_plan.io.files import atomic_output

    if output == "-":
        return _copy(lines, sys.stdout)
    with atomic_output(output) as f:
        return _copy(lines, f)


def _copy(lines: Iterable[str], out: TextIO) -> int:
    count = 0
    for line in lines:
        out.write(line)
        count += 1
    return count


if __name__ == "__main__":
    main()
