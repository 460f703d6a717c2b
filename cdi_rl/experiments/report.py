"""The report of an experiment: ``results.csv``, ``summary.md``, ``curves.png``.

- ``results.csv``: one row per finished run (:data:`RESULT_FIELDS`).
- ``summary.md``: per world, a ``T_adapt`` table and an ``SR_post`` table, methods x novelties,
  each cell the mean over seeds ± the 95% t-interval's half-width; the best method of each
  novelty in bold (lowest mean ``T_adapt``, censored runs counted as the budget; highest mean
  ``SR_post``; ties all bold).
- ``curves.png``: the evaluation success rate against steps, mean ± 95% interval per method,
  one panel per novelty (one row of panels per world), a step curve where each run counts with
  its latest evaluation (a run that stopped at convergence keeps its last value); needs
  matplotlib (drawn with Agg).
"""

from __future__ import annotations

import csv
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from cdi_rl.experiments.grid import Experiment
from cdi_rl.experiments.metrics import (
    Interval,
    MethodSummary,
    mean_interval,
    summarise,
    within_budget,
)
from cdi_rl.experiments.runs import RunResult
from cdi_rl.learning.curves import pyplot, style_steps
from cdi_rl.learning.eval_log import Row

__all__ = ["RESULT_FIELDS", "plot_curves", "success_at", "summary_markdown", "write_report",
           "write_results_csv"]  # fmt: skip

RESULT_FIELDS = ("world", "novelty", "method", "seed", "budget", "t_adapt", "adapted",
                 "sr_post", "steps", "evaluations", "wall_s", "folder")  # fmt: skip
"""Columns of ``results.csv`` (``t_adapt`` empty and ``adapted`` 0 for a censored run)."""


def write_report(experiment: Experiment, results: Sequence[RunResult], out: Path) -> list[Path]:
    """Write the three files into ``out``; return their paths (no plot without results)."""
    out.mkdir(parents=True, exist_ok=True)
    paths = [out / "results.csv", out / "summary.md"]
    write_results_csv(results, paths[0], out)
    paths[1].write_text(summary_markdown(experiment, results), encoding="utf-8")
    if results:
        paths.append(out / "curves.png")
        plot_curves(experiment, results, paths[2])
    return paths


def write_results_csv(results: Sequence[RunResult], path: Path, root: Path | None = None) -> None:
    """Write one row per run (folders relative to ``root`` when given)."""
    with path.open("w", newline="", encoding="utf-8") as f:
        writer = csv.DictWriter(f, RESULT_FIELDS)
        writer.writeheader()
        for r in results:
            s = r.spec
            folder = r.out.relative_to(root) if root is not None else r.out
            writer.writerow({
                "world": s.world, "novelty": s.novelty, "method": s.method, "seed": s.seed,
                "budget": s.budget, "t_adapt": "" if r.t_adapt is None else r.t_adapt,
                "adapted": int(r.t_adapt is not None), "sr_post": f"{r.sr_post:.4g}",
                "steps": r.steps, "evaluations": len(r.rows), "wall_s": f"{r.wall_s:.1f}",
                "folder": folder.as_posix(),
            })  # fmt: skip


def _summaries(
    experiment: Experiment, results: Sequence[RunResult], world: str
) -> dict[tuple[str, str], MethodSummary]:
    out = {}
    for novelty in experiment.novelties:
        for method in experiment.methods:
            runs = [r for r in results if r.spec.key[:3] == (world, novelty, method)]
            if runs:
                out[novelty, method] = summarise(
                    [r.t_adapt for r in runs], [r.sr_post for r in runs], experiment.budget
                )
    return out


def _pm(i: Interval, fmt: str) -> str:
    half = "n/a" if i.half_width is None else format(i.half_width, fmt)
    return f"{format(i.mean, fmt)} ± {half}"


def _t_cell(m: MethodSummary) -> str:
    if m.all_censored:
        return f"≥ {m.budget:,}"
    text = _pm(m.t_adapt, ",.0f")
    return f"≥ {text} ({m.censored} censored)" if m.censored else text


def summary_markdown(experiment: Experiment, results: Sequence[RunResult]) -> str:
    """Return the Markdown summary (see the module docstring)."""
    e = experiment
    lines = [
        f"# {e.name}",
        "",
        f"{len(results)} of {len(e.runs)} runs finished. Budget {e.budget:,} steps, evaluation "
        f"every {e.eval_every:,} steps with {e.n_eval} deterministic episode(s); seeds "
        f"{', '.join(map(str, e.seeds))}. Cells: mean over seeds ± half-width of the 95% "
        f"t-interval (n/a with one seed); best per novelty in bold. `T_adapt`: steps until the "
        f"evaluation success rate first reaches {e.threshold:g}; a run that never does within "
        "the budget counts as the budget, and a mean with such runs is a lower bound (≥). "
        "`SR_post`: the last evaluation within the budget.",
    ]
    for world in e.worlds:
        table = _summaries(e, results, world)
        lines += _table(e, table, f"{world}: T_adapt (steps, lower is better)", "t")
        lines += _table(e, table, f"{world}: SR_post (higher is better)", "sr")
    return "\n".join(lines) + "\n"


def _table(
    e: Experiment, table: dict[tuple[str, str], MethodSummary], title: str, which: str
) -> list[str]:
    lines = ["", f"## {title}", "", "| method | " + " | ".join(e.novelties) + " |",
             "|---|" + "---:|" * len(e.novelties)]  # fmt: skip
    best: dict[str, float] = {}
    for n in e.novelties:
        values = [_score(m, which) for (nn, _), m in table.items() if nn == n]
        if values:
            best[n] = min(values)
    for method in e.methods:
        cells = []
        for n in e.novelties:
            m = table.get((n, method))
            if m is None:
                cells.append("-")
                continue
            text = _t_cell(m) if which == "t" else _pm(m.sr_post, ".2f")
            cells.append(f"**{text}**" if abs(_score(m, which) - best[n]) < 1e-9 else text)
        lines.append(f"| {method} | " + " | ".join(cells) + " |")
    return lines


def _score(m: MethodSummary, which: str) -> float:
    """Return a number to minimise: mean T_adapt, or minus mean SR_post."""
    return m.t_adapt.mean if which == "t" else -m.sr_post.mean


def plot_curves(experiment: Experiment, results: Sequence[RunResult], path: Path) -> None:
    """Draw the learning curves into a PNG (see the module docstring).

    :raises ImportError: matplotlib is missing (``pip install 'cdi[rl]'``).
    """
    plt = pyplot()
    e = experiment
    rows, cols = len(e.worlds), len(e.novelties)
    width = max(3.2 * cols, 1.7 * len(e.methods))  # room for the legend's one row
    fig, axes = plt.subplots(rows, cols, figsize=(width, 2.6 * rows), squeeze=False)
    handles: dict[str, Any] = {}
    for i, world in enumerate(e.worlds):
        for j, novelty in enumerate(e.novelties):
            ax = axes[i][j]
            for k, method in enumerate(e.methods):
                runs = [r for r in results if r.spec.key[:3] == (world, novelty, method)]
                if runs:
                    handles[method] = _curve(ax, runs, method, f"C{k % 10}", e.budget)
            ax.set_title(f"{novelty}" if rows == 1 else f"{world}: {novelty}", fontsize=9)
            style_steps(ax, e.threshold)
        axes[i][0].set_ylabel("success rate", fontsize=8)
    if handles:
        labels = [m for m in e.methods if m in handles]
        lines = [handles[m] for m in labels]
        fig.legend(lines, labels, loc="lower center", ncol=len(labels), fontsize=8)
    fig.tight_layout(rect=(0, 0.08, 1, 1))
    fig.savefig(path, dpi=120)
    plt.close(fig)


def _curve(ax: Any, runs: Sequence[RunResult], method: str, color: str, budget: int) -> Any:
    """Draw one method's mean and 95% interval over its runs; return the line (for the legend).

    Runs are evaluated at different steps (the CDI methods' first evaluation follows the pokes)
    and the CDI methods stop at ``eta``: at every step where some run was evaluated, each run
    counts with its latest evaluation so far (0 before its first), the last one carried to the
    budget. Evaluations after the budget are not drawn (the metrics do not count them either).
    """
    steps = sorted({int(row["step"]) for r in runs for row in within_budget(r.rows, budget)}
                   | {budget})  # fmt: skip
    means, lows, highs = [], [], []
    for step in steps:
        i = mean_interval([success_at(r.rows, step) for r in runs])
        means.append(i.mean)
        lows.append(i.mean if i.low is None else max(i.low, 0.0))
        highs.append(i.mean if i.high is None else min(i.high, 1.0))
    (line,) = ax.step(steps, means, where="post", label=method, lw=1.2, color=color)
    ax.fill_between(steps, lows, highs, step="post", color=color, alpha=0.2)
    return line


def success_at(rows: Sequence[Row], step: int) -> float:
    """Return the success rate of the latest evaluation at or before ``step`` (0 before any)."""
    value = 0.0
    for row in rows:
        if int(row["step"]) > step:
            break
        value = float(row["success_rate"])
    return value
