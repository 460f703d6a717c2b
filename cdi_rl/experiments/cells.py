"""The cells of a report: a grid's finished runs by world, novelty and method, and their metrics.

A *cell* is one method on one world and novelty, over its seeds. The report's tables, tests and
curves all read the runs through :func:`cell_runs` and :func:`metrics_of`, so that they count
the same runs the same way.
"""

from __future__ import annotations

from collections.abc import Sequence

from cdi_plan.exceptions import InputError
from cdi_rl.experiments.grid import Experiment
from cdi_rl.experiments.metrics import (
    Comparison,
    MethodSummary,
    RunMetrics,
    assumed_episodes,
    compare,
    count_at,
    summarise,
)
from cdi_rl.experiments.runs import RunResult

__all__ = ["DEFAULT_REFERENCE", "cell_runs", "comparisons", "metrics_of", "reference_method",
           "summaries"]  # fmt: skip

DEFAULT_REFERENCE = "bimodel"
"""The method the others are tested against when the grid has it and none is named."""


def reference_method(experiment: Experiment, name: str | None = None) -> str:
    """Return the reference method: ``name``, else ``bimodel`` if the grid has it, else its first.

    :raises InputError: ``name`` is not one of the grid's methods.
    """
    methods = experiment.methods
    if name is None:
        return DEFAULT_REFERENCE if DEFAULT_REFERENCE in methods else methods[0]
    if name not in methods:
        known = ", ".join(methods)
        raise InputError(f"reference method {name!r} is not one of the grid's methods: {known}")
    return name


def cell_runs(
    results: Sequence[RunResult], world: str, novelty: str, method: str
) -> list[RunResult]:
    """Return the finished runs of one cell, in the order given."""
    return [r for r in results if r.spec.key[:3] == (world, novelty, method)]


def metrics_of(result: RunResult) -> RunMetrics:
    """Return a finished run's metrics (its success counts as :func:`.metrics.count_at`)."""
    s = result.spec
    count = count_at(result.rows, s.budget, assumed_episodes(s))
    return RunMetrics(s.seed, result.t_adapt, result.sr_post, s.budget, count)


def summaries(
    experiment: Experiment, results: Sequence[RunResult], world: str
) -> dict[tuple[str, str], MethodSummary]:
    """Return ``(novelty, method) -> summary`` of one world's cells that have runs."""
    out = {}
    for novelty in experiment.novelties:
        for method in experiment.methods:
            runs = cell_runs(results, world, novelty, method)
            if runs:
                out[novelty, method] = summarise([metrics_of(r) for r in runs])
    return out


def comparisons(
    experiment: Experiment, results: Sequence[RunResult], world: str, reference: str
) -> dict[tuple[str, str], Comparison]:
    """Return ``(novelty, method) -> the tests of reference against method`` (both with runs)."""
    out = {}
    for novelty in experiment.novelties:
        ref = [metrics_of(r) for r in cell_runs(results, world, novelty, reference)]
        for method in experiment.methods:
            other = [metrics_of(r) for r in cell_runs(results, world, novelty, method)]
            if method != reference and ref and other:
                out[novelty, method] = compare(ref, other)
    return out
