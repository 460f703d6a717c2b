"""``cdi-eval``: score a learned PDDL domain against the true one; with problems, solve them too.

The syntactic part is :func:`cdi_plan.evaluate.evaluate_files` (AMLGym's precision and recall,
extended to numeric preconditions and effects); with ``--problems``, the solving part is
:func:`cdi_plan.planning.solving.solve_check` on every problem given. See ``docs/evaluation.md``.

Exit status: 0 the report is printed; 1 every problem ended in ``error`` (the report is printed,
then one line); 2 bad input (a missing or invalid domain or problem, a folder without problems,
an engine or Java that is not installed); 130 interrupted.
"""

from __future__ import annotations

import json
import re
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import click

from cdi_plan.cli.common import (
    NO_RESULT,
    OK,
    Failure,
    Seconds,
    command,
    progress_bar,
    progress_option,
)
from cdi_plan.exceptions import InputError

if TYPE_CHECKING:
    from cdi_plan.evaluate import EvaluationReport
    from cdi_plan.planning.solving import ProblemResult, SolvingReport

__all__ = ["main", "problem_files"]

_LABELS = {
    "pos_pre": "pre+",
    "neg_pre": "pre-",
    "add": "add",
    "del": "del",
    "num_pre": "num-pre",
    "num_eff": "num-eff",
}
_DOMAIN_FILE = re.compile(r"\(\s*define\s*\(\s*domain\b", re.IGNORECASE)


@command(
    "cdi-eval",
    exit_status="0 the report is printed; 1 every problem ended in error (nothing could "
    "be planned); 2 bad input (a missing or invalid file, an engine or Java not installed); "
    "130 interrupted.",
)
@click.argument("learned", metavar="LEARNED.pddl")
@click.argument("true", metavar="TRUE.pddl")
@click.option(
    "--problems",
    "problem_paths",
    multiple=True,
    metavar="PATH",
    help="Also plan these problems (written for TRUE) with LEARNED and validate each plan in "
    "TRUE: a problem file, or a folder (its *.pddl that define no domain). Repeatable.",
)
@click.option(
    "--planner",
    default="enhsp",
    help="The unified-planning one-shot engine of the solving check (enhsp for numeric "
    "domains, fast-downward, pyperplan, ...).",
)
@click.option("--timeout", type=Seconds(), default=60.0, help="Seconds per planner call.")
@click.option("--json", "as_json", is_flag=True, help="Print the full report as JSON.")
@click.option("-v", "--verbose", is_flag=True, help="List the missing and extra parts.")
@progress_option
def main(
    learned: str,
    true: str,
    problem_paths: tuple[str, ...],
    planner: str,
    timeout: float,
    as_json: bool,
    verbose: bool,
    no_progress: bool,
) -> int:
    """Score LEARNED.pddl against TRUE.pddl: precision and recall per operator and category.

    With --problems, every problem is then planned with LEARNED and its plan validated in TRUE
    (the solving ratio). Operators are matched by name (case-insensitive, - and _ equivalent),
    parameters by position. See docs/evaluation.md.
    """
    problems = [p for path in problem_paths for p in problem_files(path)]
    from cdi_plan.evaluate import evaluate_files

    syntactic = evaluate_files(learned, true)
    solving = None
    if problems:
        with progress_bar(enabled=not no_progress, total=len(problems), desc="solving") as tick:
            solving = _solve(learned, true, problems, planner, timeout, lambda _: tick(1))
    if as_json:
        data = {"syntactic": syntactic.to_json()}
        if solving is not None:
            data["solving"] = solving.to_json()
        click.echo(json.dumps(data, indent=2))
    else:
        click.echo(_table(syntactic, verbose))
        if solving is not None:
            click.echo()
            click.echo(_solving_table(solving))
    if solving is not None and solving.counts()["error"] == solving.problems:
        raise Failure(f"no problem could be planned: {solving.results[0].message}", NO_RESULT)
    return OK


def problem_files(path: str) -> list[Path]:
    """Return the problem files ``path`` names: itself, or a folder's ``*.pddl`` defining no domain.

    :raises InputError: the path is missing, or a folder holds no problem file.
    """
    root = Path(path)
    if root.is_file():
        if _defines_domain(root):
            raise InputError("defines a domain, not a problem", path)
        return [root]
    if not root.is_dir():
        raise InputError("no such file or folder", path)
    found = [file for file in sorted(root.glob("*.pddl")) if not _defines_domain(file)]
    if not found:
        raise InputError("no problem files (*.pddl) in this folder", path)
    return found


def _defines_domain(file: Path) -> bool:
    try:
        head = file.read_text(encoding="utf-8-sig")[:4096]
    except (OSError, UnicodeDecodeError):
        raise InputError("cannot read the file as UTF-8 text", str(file)) from None
    return _DOMAIN_FILE.search(head) is not None


def _solve(
    learned: str,
    true: str,
    problems: Sequence[Path],
    planner: str,
    timeout: float,
    done: Callable[[ProblemResult], object],
) -> SolvingReport:
    try:
        from cdi_plan.planning.solving import solve_check
    except ImportError:
        raise Failure(
            "the solving check needs unified-planning and up-enhsp: pip install 'cdi[planner]'"
        ) from None
    return solve_check(learned, true, problems, engine=planner, timeout=timeout, progress=done)


def _table(report: EvaluationReport, verbose: bool) -> str:
    from cdi_plan.evaluate import ALL_CATEGORIES, CATEGORIES

    categories = ALL_CATEGORIES if _numeric(report) else CATEGORIES
    cells = "  ".join(f"{_LABELS[c] + ' P/R':>12}" for c in categories)
    rows = [f"{'operator':<24} {'P':>5} {'R':>5}  {cells}"]
    for op in report.operators:
        total = op.score()
        cells = "  ".join(_pr(op.score(c).precision, op.score(c).recall) for c in categories)
        name = op.name if op.learned is not None else f"{op.name} (missing)"
        rows.append(f"{name:<24} {total.precision:>5.2f} {total.recall:>5.2f}  {cells}")
        if verbose:
            rows += [f"    - {_LABELS[c]} {t}" for c, t in (*op.missing, *op.numeric_missing)]
            rows += [f"    + {_LABELS[c]} {t}" for c, t in (*op.extra, *op.numeric_extra)]
    cells = "  ".join(_pr(report.macro_precision(c), report.macro_recall(c)) for c in categories)
    rows.append(f"{'mean':<24} {report.precision:>5.2f} {report.recall:>5.2f}  {cells}")
    if report.extra_operators:
        rows.append("not in the true domain (not scored): " + ", ".join(report.extra_operators))
    return "\n".join(row.rstrip() for row in rows)


def _numeric(report: EvaluationReport) -> bool:
    """Return whether either domain has numeric preconditions or effects."""
    return any(s.tp + s.fp + s.fn for op in report.operators for s in op.numeric)


def _pr(precision: float, recall: float) -> str:
    return f"{precision:>6.2f}/{recall:<5.2f}"


def _solving_table(report: SolvingReport) -> str:
    counts = report.counts()
    rows = [f"{'problem':<28} {'status':<10} {'s':>6}  message"]
    for r in report.results:
        line = f"{Path(r.problem).name:<28} {r.status:<10} {r.seconds:>6.1f}  {r.message}"
        rows.append(line.rstrip())
    summary = ", ".join(f"{n} {s}" for s, n in counts.items())
    rows.append(f"solving ratio {report.valid}/{report.problems} with {report.engine} ({summary})")
    return "\n".join(rows)


if __name__ == "__main__":
    main()
