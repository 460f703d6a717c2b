"""``cdi-eval-ops``: syntactic scores (classical and numeric) and the solving ratio of a domain.

The syntactic part is :func:`cdi_plan.evaluate.evaluate_files`; the solving part is
:func:`cdi_plan.planning.solving.solve_check` on every problem file of a folder. See
``docs/evaluation.md``.
"""

from __future__ import annotations

import json
import re
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import click

from cdi_plan.cli.common import BAD_INPUT, fail, reporting_errors
from cdi_plan.evaluate import ALL_CATEGORIES, EvaluationReport, evaluate_files
from cdi_plan.exceptions import InputError

if TYPE_CHECKING:
    from cdi_plan.planning.solving import SolvingReport

__all__ = ["STATUSES", "main", "solving_counts"]

STATUSES = ("valid", "invalid", "unsolvable", "timeout", "error")
"""The solving outcomes counted, in the order printed (``error``: the learned domain or the
problem could not be read with it, or the planner failed)."""

_LABELS = {
    "pos_pre": "pre+",
    "neg_pre": "pre-",
    "add": "add",
    "del": "del",
    "num_pre": "num-pre",
    "num_eff": "num-eff",
}
_DOMAIN_FILE = re.compile(r"\(\s*define\s*\(\s*domain\b", re.IGNORECASE)


@click.command(context_settings={"help_option_names": ["-h", "--help"]})
@click.argument("learned", type=str)
@click.argument("true", type=str)
@click.option(
    "--problems",
    "problems_dir",
    required=True,
    metavar="DIR",
    help="Folder of test problems (every *.pddl in it that is not a domain file).",
)
@click.option("--json", "as_json", is_flag=True, help="Print the full report as JSON.")
@click.option(
    "--timeout",
    type=click.FloatRange(min=0, min_open=True),
    default=60.0,
    show_default=True,
    help="Seconds per planner call.",
)
@click.option(
    "--planner",
    default="enhsp",
    show_default=True,
    help="unified-planning one-shot engine (enhsp for numeric domains, fast-downward, ...).",
)
@click.option("-v", "--verbose", is_flag=True, help="List the missing and extra parts.")
def main(
    learned: str,
    true: str,
    problems_dir: str,
    as_json: bool,
    timeout: float,
    planner: str,
    verbose: bool,
) -> None:
    """Score LEARNED against TRUE: precision/recall per operator, then the solving ratio.

    Every problem in DIR is planned with LEARNED and the plan validated in TRUE. Bad input exits
    with status 2 and one line 'FILE:LINE: what is wrong'.
    """
    with reporting_errors():
        problems = problem_files(problems_dir)
        syntactic = evaluate_files(learned, true)
        try:
            solving = _solve(learned, true, problems, planner, timeout)
        except ImportError as e:
            fail(str(e), BAD_INPUT)
            return
    if as_json:
        data = {"syntactic": syntactic.to_json(), "solving": _solving_json(solving)}
        click.echo(json.dumps(data, indent=2))
    else:
        click.echo(_table(syntactic, verbose))
        click.echo()
        click.echo(_solving_table(solving))


def problem_files(folder: str) -> list[Path]:
    """Return the problem files of ``folder``: its ``*.pddl`` files that define no domain.

    :raises InputError: the folder is missing or holds no problem file.
    """
    root = Path(folder)
    if not root.is_dir():
        raise InputError("no such folder", folder)
    found = []
    for path in sorted(root.glob("*.pddl")):
        try:
            head = path.read_text(encoding="utf-8")[:4096]
        except (OSError, UnicodeDecodeError):
            raise InputError("cannot read the file as UTF-8 text", str(path)) from None
        if not _DOMAIN_FILE.search(head):
            found.append(path)
    if not found:
        raise InputError("no problem files (*.pddl) in this folder", folder)
    return found


def _solve(
    learned: str, true: str, problems: Sequence[Path], planner: str, timeout: float
) -> SolvingReport:
    try:
        from cdi_plan.planning.solving import solve_check
    except ImportError as e:
        raise ImportError(
            "the solving check needs unified-planning and up-enhsp: pip install 'cdi[planner]'"
        ) from e
    return solve_check(learned, true, problems, engine=planner, timeout=timeout)


def solving_counts(report: SolvingReport) -> dict[str, int]:
    """Return how many problems ended in each of :data:`STATUSES`."""
    return {str(k): v for k, v in report.counts().items()}


def _solving_json(report: SolvingReport) -> dict[str, Any]:
    return report.to_json()


def _table(report: EvaluationReport, verbose: bool) -> str:
    cells = "  ".join(f"{_LABELS[c] + ' P/R':>12}" for c in ALL_CATEGORIES)
    rows = [f"{'operator':<24} {'P':>5} {'R':>5}  {cells}"]
    for op in report.operators:
        total = op.score()
        cells = "  ".join(_pr(op.score(c).precision, op.score(c).recall) for c in ALL_CATEGORIES)
        name = op.name if op.learned is not None else f"{op.name} (missing)"
        rows.append(f"{name:<24} {total.precision:>5.2f} {total.recall:>5.2f}  {cells}")
        if verbose:
            rows += [f"    - {_LABELS[c]} {t}" for c, t in (*op.missing, *op.numeric_missing)]
            rows += [f"    + {_LABELS[c]} {t}" for c, t in (*op.extra, *op.numeric_extra)]
    cells = "  ".join(
        _pr(report.macro_precision(c), report.macro_recall(c)) for c in ALL_CATEGORIES
    )
    rows.append(f"{'mean':<24} {report.precision:>5.2f} {report.recall:>5.2f}  {cells}")
    if report.extra_operators:
        rows.append("not in the true domain (not scored): " + ", ".join(report.extra_operators))
    return "\n".join(row.rstrip() for row in rows)


def _pr(precision: float, recall: float) -> str:
    return f"{precision:>6.2f}/{recall:<5.2f}"


def _solving_table(report: SolvingReport) -> str:
    counts = solving_counts(report)
    rows = [f"{'problem':<28} {'status':<10} {'s':>6}  message"]
    for r in report.results:
        line = f"{Path(r.problem).name:<28} {r.status:<10} {r.seconds:>6.1f}  {r.message}"
        rows.append(line.rstrip())
    summary = ", ".join(f"{counts[s]} {s}" for s in STATUSES)
    rows.append(f"solving ratio {report.valid}/{report.problems} with {report.engine} ({summary})")
    return "\n".join(rows)


if __name__ == "__main__":
    main()
