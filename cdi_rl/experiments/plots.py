"""The report's figures: learning curves with bands, and the Kaplan-Meier curves of ``T_adapt``.

One panel per novelty (one row of panels per world), one colour per method in every panel,
matplotlib on the Agg canvas (:func:`cdi_rl.learning.curves.pyplot`, ``rl`` extra).

- ``curves.png`` (:func:`plot_curves`): the evaluation success rate against steps, a step curve
  where, at every step some run was evaluated, each run counts with its latest evaluation so
  far (0 before its first; a run that stopped at convergence keeps its last value to the
  budget); the band is the 95% interval of :func:`.intervals.proportions` at each step (Wilson
  on the pooled counts, else the percentile bootstrap over runs, one set of resampled runs for
  the whole curve), inside [0, 1] by construction. Evaluations after the budget are not drawn.
- ``km.png`` (:func:`plot_km`): the fraction of runs not yet adapted against steps, the
  Kaplan-Meier estimate with its pointwise log-log 95% band, a tick where a run is censored,
  the 0.5 line where the median is read.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from cdi_rl.experiments.cells import cell_runs, metrics_of
from cdi_rl.experiments.grid import Experiment
from cdi_rl.experiments.intervals import proportions
from cdi_rl.experiments.metrics import assumed_episodes, count_at, km_of, success_at, within_budget
from cdi_rl.experiments.runs import RunResult
from cdi_rl.learning.curves import pyplot, style_steps

__all__ = ["plot_curves", "plot_km"]

Draw = Callable[[Any, Sequence[RunResult], str, str, int], Any]
"""``draw(ax, runs, method, colour, budget)`` -> the line for the legend."""


def plot_curves(experiment: Experiment, results: Sequence[RunResult], path: Path) -> None:
    """Draw the learning curves into a PNG (see the module docstring).

    :raises ImportError: matplotlib is missing (``pip install 'cdi[rl]'``).
    """
    _panels(experiment, results, path, _curve, "success rate", experiment.threshold)


def plot_km(experiment: Experiment, results: Sequence[RunResult], path: Path) -> None:
    """Draw the Kaplan-Meier curves of ``T_adapt`` into a PNG (see the module docstring).

    :raises ImportError: matplotlib is missing (``pip install 'cdi[rl]'``).
    """
    _panels(experiment, results, path, _km_curve, "not yet adapted", 0.5)


def _panels(
    e: Experiment, results: Sequence[RunResult], path: Path, draw: Draw, ylabel: str, level: float
) -> None:
    plt = pyplot()
    rows, cols = len(e.worlds), len(e.novelties)
    width = max(3.2 * cols, 1.7 * len(e.methods))  # room for the legend's one row
    fig, axes = plt.subplots(rows, cols, figsize=(width, 2.6 * rows), squeeze=False)
    handles: dict[str, Any] = {}
    for i, world in enumerate(e.worlds):
        for j, novelty in enumerate(e.novelties):
            ax = axes[i][j]
            for k, method in enumerate(e.methods):
                runs = cell_runs(results, world, novelty, method)
                if runs:
                    handles[method] = draw(ax, runs, method, f"C{k % 10}", e.budget)
            ax.set_title(f"{novelty}" if rows == 1 else f"{world}: {novelty}", fontsize=9)
            style_steps(ax, level)
        axes[i][0].set_ylabel(ylabel, fontsize=8)
    if handles:
        labels = [m for m in e.methods if m in handles]
        lines = [handles[m] for m in labels]
        fig.legend(lines, labels, loc="lower center", ncol=len(labels), fontsize=8)
    fig.tight_layout(rect=(0, 0.08, 1, 1))
    fig.savefig(path, dpi=120)
    plt.close(fig)


def _curve(ax: Any, runs: Sequence[RunResult], method: str, color: str, budget: int) -> Any:
    """Draw one method's success rate and its 95% band over its runs; return the line."""
    steps = sorted({int(row["step"]) for r in runs for row in within_budget(r.rows, budget)}
                   | {budget})  # fmt: skip
    rates = [[success_at(r.rows, s) for r in runs] for s in steps]
    counts = [[count_at(r.rows, s, assumed_episodes(r.spec)) for r in runs] for s in steps]
    bands = proportions(rates, counts)
    means = [b.estimate for b in bands]
    lows = [b.estimate if b.low is None else b.low for b in bands]
    highs = [b.estimate if b.high is None else b.high for b in bands]
    (line,) = ax.step(steps, means, where="post", label=method, lw=1.2, color=color)
    ax.fill_between(steps, lows, highs, step="post", color=color, alpha=0.2)
    return line


def _km_curve(ax: Any, runs: Sequence[RunResult], method: str, color: str, budget: int) -> Any:
    """Draw one method's Kaplan-Meier curve, band and censoring ticks; return the line."""
    km = km_of([metrics_of(r) for r in runs])
    xs = [0.0, *km.times, float(budget)]
    ys = [1.0, *km.survival, km.survival[-1]]
    (line,) = ax.step(xs, ys, where="post", label=method, lw=1.2, color=color)
    ax.fill_between(xs, [1.0, *km.low, km.low[-1]], [1.0, *km.high, km.high[-1]], step="post",
                    color=color, alpha=0.15)  # fmt: skip
    cut = [(t, s) for t, s, c in zip(km.times, km.survival, km.censored, strict=True) if c]
    if cut:
        ax.plot([t for t, _ in cut], [s for _, s in cut], "|", ms=7, color=color)
    return line
