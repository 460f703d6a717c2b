"""``cdi-learn-ops``: learn a lifted PDDL domain from a transitions JSONL file."""

from __future__ import annotations

import json
import os
import sys
from collections.abc import Iterator
from typing import IO

import click

from cdi_plan.cli.common import open_input, reporting_errors
from cdi_plan.exceptions import InputError
from cdi_plan.io.files import write_text_atomic
from cdi_plan.io.pddl_names import NameMap
from cdi_plan.io.pddl_write import domain_to_text
from cdi_plan.io.transitions import iter_records
from cdi_plan.learn import LearnerConfig, OperatorLearner

_PROGRESS_MIN_BYTES = 1 << 20


@click.command(context_settings={"help_option_names": ["-h", "--help"]})
@click.argument("transitions", metavar="TRANSITIONS.jsonl")
@click.option(
    "-o", "--output", metavar="DOMAIN.pddl", help="Write the domain here (default: stdout)."
)
@click.option(
    "--mode",
    type=click.Choice(["auto", "labelled", "effects"]),
    default="auto",
    show_default=True,
    help="labelled: one operator per action; effects: one per distinct effect (no actions "
    "needed); auto: labelled where a line names its action.",
)
@click.option("--report", metavar="REPORT.json", help="Write per-operator statistics here.")
@click.option(
    "--negative-preconditions", is_flag=True, help="Also learn atoms false in every pre-state."
)
@click.option(
    "--numeric-preconditions",
    type=click.Choice(["general", "safe"]),
    default="general",
    show_default=True,
    help="general: numeric bounds the data shows matter (relational where they fit); safe: "
    "every box and pairwise bound of the observed pre-states.",
)
@click.option(
    "--min-evidence",
    type=click.FloatRange(min=0),
    default=3.0,
    show_default=True,
    help="Evidence needed to keep a numeric bound in general mode (see docs/learning.md).",
)
@click.option("--domain-name", default="learned", show_default=True, help="The domain's name.")
def main(
    transitions: str,
    output: str | None,
    mode: str,
    report: str | None,
    negative_preconditions: bool,
    numeric_preconditions: str,
    min_evidence: float,
    domain_name: str,
) -> None:
    """Learn a lifted PDDL domain from TRANSITIONS.jsonl ('-' reads standard input)."""
    config = LearnerConfig(
        mode,  # type: ignore[arg-type]
        negative_preconditions,
        domain_name,
        numeric_preconditions,  # type: ignore[arg-type]
        min_evidence,
    )
    with reporting_errors():
        learner = OperatorLearner(config)
        path = "<stdin>" if transitions == "-" else transitions
        with open_input(transitions) as stream:
            count = 0
            for record in iter_records(_lines(stream), path):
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
        if report is not None:
            write_text_atomic(report, json.dumps(summary, indent=2) + "\n")
        if output is None:
            click.echo(text, nl=False)
        else:
            write_text_atomic(output, text)
            ops = len(summary["operators"])
            click.echo(f"{output}: {ops} operator(s) from {count} transition(s)", err=True)


def _lines(stream: IO[str]) -> Iterator[str]:
    """Yield the lines of ``stream``, with a progress bar on a terminal for large files."""
    try:
        size = os.fstat(stream.fileno()).st_size
    except (OSError, ValueError, AttributeError):
        size = 0
    if not sys.stderr.isatty() or size < _PROGRESS_MIN_BYTES:
        yield from stream
        return
    with click.progressbar(length=size, label="learning", file=sys.stderr) as bar:
        for line in stream:
            yield line
            bar.update(len(line))


if __name__ == "__main__":
    main()
