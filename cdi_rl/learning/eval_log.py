"""The evaluation log ``eval.csv``: one row per evaluation of a learning run.

A training run (``cdi-train``) writes :data:`EVAL_FIELDS`; a CDI run (``cdi-adapt``) writes
:data:`ADAPT_FIELDS`, the training run's first columns and its own. Both are read back by
:func:`read_rows` as numbers (``step`` an ``int``; empty cells skipped), what the experiment
grids and the curves use.
"""

from __future__ import annotations

import csv
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path

__all__ = [
    "ADAPT_FIELDS",
    "EVAL_FIELDS",
    "Row",
    "append_row",
    "read_rows",
    "start_log",
    "truncate_rows",
    "write_rows",
]

Row = dict[str, float]
"""One evaluation: column -> number (``step`` an ``int``)."""

EVAL_FIELDS = (
    "step",
    "success_rate",
    "mean_return",
    "mean_length",
    "checkpoints_reached",
    "episodes_done",
    "train_success",
    "train_reward",
    "train_intrinsic",
    "train_progress",
    "icm_loss",
    "wall_s",
    "steps_per_s",
    "eval_episodes",
)
"""Columns of a training run's ``eval.csv`` (``eval_episodes``: the episodes an evaluation ran,
one per held-out failure state when there is a set)."""

ADAPT_FIELDS = (*EVAL_FIELDS[: EVAL_FIELDS.index("train_success") + 1],
                "learned_operators", "plan", "wall_s", "eval_episodes")  # fmt: skip
"""Columns of a CDI run's ``eval.csv``: the training run's first ones, then its own."""


def _text(value: float) -> str:
    return str(value) if isinstance(value, int) else f"{value:.6g}"


def start_log(path: Path, fields: Sequence[str] = EVAL_FIELDS) -> None:
    """Create ``path`` with the header row unless it exists."""
    if not path.exists():
        with path.open("w", newline="", encoding="utf-8") as f:
            csv.writer(f).writerow(fields)


def append_row(path: Path, row: Mapping[str, float], fields: Sequence[str] = EVAL_FIELDS) -> None:
    """Append one row (whole numbers as they are, others with 6 significant digits)."""
    with path.open("a", newline="", encoding="utf-8") as f:
        csv.writer(f).writerow([_text(row[k]) for k in fields])


def write_rows(
    path: Path, rows: Iterable[Mapping[str, object]], fields: Sequence[str] = ADAPT_FIELDS
) -> None:
    """Write ``rows`` with a header (a column a row lacks is left empty; extra keys dropped)."""
    with path.open("w", encoding="utf-8", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(fields), restval="", extrasaction="ignore")
        w.writeheader()
        for row in rows:
            w.writerow(row)


def truncate_rows(path: Path, step: int, fields: Sequence[str] = EVAL_FIELDS) -> None:
    """Drop the rows after ``step`` (a resumed run makes them again), in the current columns."""
    if not path.exists():
        return
    with path.open(newline="", encoding="utf-8") as f:
        rows = [r for r in csv.DictReader(f) if int(r["step"]) <= step]
    write_rows(path, rows, fields)


def read_rows(path: Path) -> list[Row]:
    """Read an ``eval.csv`` into rows of numbers (``step`` an ``int``; empty cells skipped)."""
    with path.open(newline="", encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    out: list[Row] = []
    for r in rows:
        row: Row = {k: float(v) for k, v in r.items() if k != "step" and v not in ("", None)}
        out.append({"step": int(r["step"]), **row})
    return out
