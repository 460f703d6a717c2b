"""``cdi-eval``: score a learned PDDL domain against the true one (AMLGym's syntactic metrics)."""

from __future__ import annotations

import json
import sys

import click

from cdi_plan.evaluate import CATEGORIES, EvaluationReport, evaluate_files
from cdi_plan.exceptions import InputError

__all__ = ["main"]

_LABELS = {"pos_pre": "pre+", "neg_pre": "pre-", "add": "add", "del": "del"}


@click.command(context_settings={"help_option_names": ["-h", "--help"]})
@click.argument("learned", type=str)
@click.argument("true", type=str)
@click.option("--json", "as_json", is_flag=True, help="Print the full report as JSON.")
@click.option("-v", "--verbose", is_flag=True, help="List the missing and extra literals.")
def main(learned: str, true: str, as_json: bool, verbose: bool) -> None:
    """Print per-operator precision and recall of LEARNED against TRUE, and their means.

    Operators are matched by name (case-insensitive, - and _ equivalent), parameters by position.
    See docs/evaluation.md. Bad input exits with status 2 and one line 'FILE:LINE: what is wrong'.
    """
    try:
        report = evaluate_files(learned, true)
    except InputError as err:
        click.echo(str(err), err=True)
        sys.exit(2)
    if as_json:
        click.echo(json.dumps(report.to_json(), indent=2))
    else:
        click.echo(_table(report, verbose))


def _table(report: EvaluationReport, verbose: bool) -> str:
    head = f"{'operator':<24} {'P':>5} {'R':>5}  " + "  ".join(
        f"{_LABELS[c] + ' P/R':>11}" for c in CATEGORIES
    )
    rows = [head]
    for op in report.operators:
        total = op.score()
        cells = "  ".join(f"{s.precision:>5.2f}/{s.recall:<5.2f}" for s in op.scores)
        name = op.name if op.learned is not None else f"{op.name} (missing)"
        rows.append(f"{name:<24} {total.precision:>5.2f} {total.recall:>5.2f}  {cells}".rstrip())
        if verbose:
            rows += [f"    - {_LABELS[c]} {lit}" for c, lit in op.missing]
            rows += [f"    + {_LABELS[c]} {lit}" for c, lit in op.extra]
    cells = "  ".join(
        f"{report.macro_precision(c):>5.2f}/{report.macro_recall(c):<5.2f}" for c in CATEGORIES
    )
    rows.append(f"{'mean':<24} {report.precision:>5.2f} {report.recall:>5.2f}  {cells}".rstrip())
    if report.extra_operators:
        rows.append("not in the true domain (not scored): " + ", ".join(report.extra_operators))
    return "\n".join(rows)
