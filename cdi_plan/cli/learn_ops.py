"""``cdi-learn-ops``: learn a lifted PDDL domain from a transitions JSONL file.

Exit status: 0 the domain is written; 2 bad input (a malformed line, an unreadable file, an
output that cannot be written or is the input); 130 interrupted. Outputs are written atomically
and only once everything is learned: on any failure an existing output is left as it was.
"""

from __future__ import annotations

import json
import os
from collections.abc import Iterator
from typing import IO

import click

from cdi_plan.cli.common import (
    FiniteFloat,
    check_outputs,
    command,
    open_input,
    progress_bar,
    progress_option,
    write_output,
)
from cdi_plan.exceptions import InputError

__all__ = ["main"]


@command(
    "cdi-learn-ops",
    exit_status="0 the domain is written; 2 bad input (the line and what is wrong are "
    "printed; an existing output is kept); 130 interrupted.",
)
@click.argument("transitions", metavar="TRANSITIONS.jsonl")
@click.option(
    "-o",
    "--output",
    default="-",
    metavar="DOMAIN.pddl",
    help="Write the domain here ('-': standard output).",
)
@click.option(
    "--mode",
    type=click.Choice(["auto", "labelled", "effects"]),
    default="auto",
    help="labelled: one operator per action; effects: one per distinct effect (no actions "
    "needed); auto: labelled where a line names its action.",
)
@click.option(
    "--report",
    metavar="REPORT.json",
    help="Write per-operator statistics here ('-': standard output).",
)
@click.option(
    "--negative-preconditions", is_flag=True, help="Also learn atoms false in every pre-state."
)
@click.option(
    "--negative-guards/--no-negative-guards",
    default=True,
    show_default=True,
    help="Learn the negative preconditions the data shows matter (see docs/learning.md).",
)
@click.option(
    "--numeric-preconditions",
    type=click.Choice(["general", "safe"]),
    default="general",
    help="general: numeric bounds the data shows matter (relational where they fit); safe: "
    "every box and pairwise bound of the observed pre-states.",
)
@click.option(
    "--min-evidence",
    type=FiniteFloat(0, 1e9),
    default=3.0,
    help="Evidence needed to keep a numeric bound in general mode (see docs/learning.md).",
)
@click.option(
    "--unseen-bounds",
    type=click.Choice(["auto", "hull", "open"]),
    default="auto",
    show_default=True,
    help="Bounds the data never hit: auto keeps consumed resources non-negative and caps what "
    "an operator can raise forever; hull caps every such fluent at the farthest value seen; "
    "open adds none (see docs/learning.md).",
)
@click.option(
    "--constants/--no-constants",
    default=True,
    show_default=True,
    help="Let preconditions name objects every training problem has (domain constants).",
)
@click.option(
    "--inequalities/--no-inequalities",
    default=True,
    show_default=True,
    help="Labelled mode: require (not (= ?a ?b)) of two parameters never seen naming one "
    "object, unless the other preconditions already keep them apart (see docs/learning.md).",
)
@click.option(
    "--implied/--no-implied",
    default=True,
    show_default=True,
    help="Labelled mode: leave out a one-argument precondition the others imply in every "
    "sampled state (see docs/learning.md).",
)
@click.option(
    "--split-kinds/--no-split-kinds",
    default=True,
    show_default=True,
    help="Effects mode: one operator per kind of objects an effect was seen with (trucks and "
    "airplanes that move alike).",
)
@click.option(
    "--context-depth",
    type=click.IntRange(min=0),
    default=2,
    show_default=True,
    help="Effects mode: look for context parameters up to this many atoms away (0: none).",
)
@click.option("--domain-name", default="learned", show_default=True, help="The domain's name.")
@progress_option
def main(
    transitions: str,
    output: str,
    mode: str,
    report: str | None,
    negative_preconditions: bool,
    negative_guards: bool,
    numeric_preconditions: str,
    min_evidence: float,
    unseen_bounds: str,
    constants: bool,
    inequalities: bool,
    implied: bool,
    split_kinds: bool,
    context_depth: int,
    domain_name: str,
    no_progress: bool,
) -> None:
    """Learn a lifted PDDL domain from TRANSITIONS.jsonl ('-' reads standard input).

    The format is described in docs/transitions.md; every problem in a line stops the command
    with one line 'cdi-learn-ops: FILE:LINE[:COLUMN]: what is wrong'.
    """
    check_outputs({"-o/--output": output, "--report": report}, [transitions])
    from cdi_plan.io.pddl_names import NameMap
    from cdi_plan.io.pddl_write import domain_to_text
    from cdi_plan.io.transitions import iter_records
    from cdi_plan.learn import LearnerConfig, OperatorLearner

    config = LearnerConfig(
        mode,  # type: ignore[arg-type]
        negative_preconditions,
        domain_name,
        numeric_preconditions,  # type: ignore[arg-type]
        min_evidence,
        context_depth=context_depth,
        constants=constants,
        unseen_bounds=unseen_bounds,  # type: ignore[arg-type]
        negative_guards=negative_guards,
        split_kinds=split_kinds,
        inequalities=inequalities,
        implied=implied,
    )
    learner = OperatorLearner(config)
    path = "<stdin>" if transitions == "-" else transitions
    count = 0
    with open_input(transitions) as stream:
        for record in iter_records(_lines(stream, not no_progress), path):
            count += 1
            try:
                learner.declare_objects(record.objects)
                learner.add(record.transition)
            except InputError as e:
                raise e.located(path, record.line) from None
    if count == 0:
        raise InputError("the file holds no transitions (one JSON object per line)", path, 1)
    names = NameMap()
    text = domain_to_text(learner.domain(), names)
    summary = learner.report().to_json()
    summary["renamed"] = names.renamed()
    write_output(output, text)
    if report is not None:
        write_output(report, json.dumps(summary, indent=2) + "\n")
    if output != "-":
        ops = len(summary["operators"])
        click.echo(
            f"cdi-learn-ops: {output}: {ops} operator(s) from {count} transition(s)", err=True
        )


def _lines(stream: IO[bytes], show: bool) -> Iterator[bytes]:
    """Yield the lines of ``stream``, counting their bytes on a progress bar for a file."""
    try:
        size = os.fstat(stream.fileno()).st_size
    except (OSError, ValueError, AttributeError):  # io.UnsupportedOperation is both
        size = 0
    with progress_bar(
        enabled=show and size > 0, total=size, unit="B", unit_scale=True, desc="learning"
    ) as update:
        for line in stream:
            yield line
            update(len(line))


if __name__ == "__main__":
    main()
