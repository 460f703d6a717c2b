"""The report of an experiment: ``results.csv``, ``summary.md``, ``km.csv`` and two figures.

- ``results.csv``: one row per finished run (:data:`RESULT_FIELDS`): everything the summary's
  statistics use (``t_adapt`` or censored at ``budget``, ``sr_post`` and its success count,
  the seed that pairs runs).
- ``summary.md``: per world the ``T_adapt``, ``SR_post`` and test tables (:mod:`.tables`).
- ``km.csv``: the Kaplan-Meier "not yet adapted" curve of every cell, one row per distinct
  time (:data:`KM_FIELDS`).
- ``curves.png`` and ``km.png`` (:mod:`.plots`; matplotlib).

The statistics are those of :mod:`.metrics`; docs/experiments.md ("Statistics") explains them.
"""

from __future__ import annotations

import csv
from collections.abc import Sequence
from pathlib import Path

from cdi_rl.experiments.cells import metrics_of, reference_method, summaries
from cdi_rl.experiments.grid import Experiment
from cdi_rl.experiments.plots import plot_curves, plot_km
from cdi_rl.experiments.runs import RunResult
from cdi_rl.experiments.tables import summary_markdown

__all__ = ["KM_FIELDS", "RESULT_FIELDS", "plot_curves", "plot_km", "summary_markdown",
           "write_km_csv", "write_report", "write_results_csv"]  # fmt: skip

RESULT_FIELDS = ("world", "novelty", "method", "seed", "budget", "t_adapt", "adapted",
                 "sr_post", "sr_post_successes", "sr_post_episodes", "steps", "evaluations",
                 "wall_s", "folder")  # fmt: skip
"""Columns of ``results.csv`` (``t_adapt`` empty and ``adapted`` 0 for a censored run; the
success count empty when unknown)."""
KM_FIELDS = ("world", "novelty", "method", "step", "at_risk", "adapted", "censored",
             "not_adapted", "low", "high")  # fmt: skip
"""Columns of ``km.csv``: ``not_adapted`` is ``S(step)``, ``low``/``high`` its 95% band."""


def write_report(
    experiment: Experiment,
    results: Sequence[RunResult],
    out: Path,
    reference: str | None = None,
) -> list[Path]:
    """Write the report's files into ``out``; return their paths (no figures without results).

    :param reference: the method the tests compare the others with (see
        :func:`.cells.reference_method`).
    :raises InputError: ``reference`` is not one of the grid's methods (nothing is written).
    :raises ImportError: matplotlib is missing (the tables are written first).
    """
    ref = reference_method(experiment, reference)
    out.mkdir(parents=True, exist_ok=True)
    paths = [out / "results.csv", out / "summary.md", out / "km.csv"]
    write_results_csv(results, paths[0], out)
    paths[1].write_text(summary_markdown(experiment, results, ref), encoding="utf-8")
    write_km_csv(experiment, results, paths[2])
    if results:
        paths += [out / "curves.png", out / "km.png"]
        plot_curves(experiment, results, paths[3])
        plot_km(experiment, results, paths[4])
    return paths


def write_results_csv(results: Sequence[RunResult], path: Path, root: Path | None = None) -> None:
    """Write one row per run (folders relative to ``root`` when given)."""
    with path.open("w", newline="", encoding="utf-8") as f:
        writer = csv.DictWriter(f, RESULT_FIELDS)
        writer.writeheader()
        for r in results:
            s, count = r.spec, metrics_of(r).count
            folder = r.out.relative_to(root) if root is not None else r.out
            writer.writerow({
                "world": s.world, "novelty": s.novelty, "method": s.method, "seed": s.seed,
                "budget": s.budget, "t_adapt": "" if r.t_adapt is None else r.t_adapt,
                "adapted": int(r.t_adapt is not None), "sr_post": f"{r.sr_post:.4g}",
                "sr_post_successes": "" if count is None else count.successes,
                "sr_post_episodes": "" if count is None else count.episodes,
                "steps": r.steps, "evaluations": len(r.rows), "wall_s": f"{r.wall_s:.1f}",
                "folder": folder.as_posix(),
            })  # fmt: skip


def write_km_csv(experiment: Experiment, results: Sequence[RunResult], path: Path) -> None:
    """Write the Kaplan-Meier curve of every cell with runs (:data:`KM_FIELDS`)."""
    with path.open("w", newline="", encoding="utf-8") as f:
        writer = csv.writer(f)
        writer.writerow(KM_FIELDS)
        for world in experiment.worlds:
            for (novelty, method), m in summaries(experiment, results, world).items():
                km = m.km
                for row in zip(km.times, km.at_risk, km.events, km.censored, km.survival,
                               km.low, km.high, strict=True):  # fmt: skip
                    t, n, d, c, s, lo, hi = row
                    writer.writerow([world, novelty, method, f"{t:.10g}", n, d, c, f"{s:.6g}",
                                     f"{lo:.6g}", f"{hi:.6g}"])  # fmt: skip
