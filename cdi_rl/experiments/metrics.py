"""The paper's metrics per run, and their statistics per cell (world x novelty x method).

Per run, from its evaluation rows (``step``, ``success_rate``):

- ``T_adapt``: the step of the first evaluation whose success rate reaches the threshold
  (0.8); a run that never reaches it within its budget is *censored* at the budget (``None``).
- ``SR_post``: the success rate of the last evaluation within the budget, and its success
  count when the rows say how many episodes it ran (:func:`count_at`).
- An evaluation after the budget counts for neither (a CDI run stops at the first episode end
  past its budget and is evaluated there, up to one episode late).

Per cell (:func:`summarise`): "n adapted / N", the Kaplan-Meier "not yet adapted" curve and
its median ``T_adapt`` with the Brookmeyer-Crowley interval (:mod:`.survival`: censored runs
are never averaged as the budget), ``SR_post``'s mean with a Wilson or bootstrap interval
(:mod:`.intervals`). Between two cells of the same world and novelty (:func:`compare`): the
log-rank test on ``T_adapt`` and a rank test on ``SR_post`` (:mod:`.significance`).
docs/experiments.md ("Statistics") gives every formula with an example.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass

from cdi_rl.experiments.intervals import BOOTSTRAP_SEED, Count, Interval, proportions
from cdi_rl.experiments.significance import RankTest, mann_whitney, rank_test
from cdi_rl.experiments.spec import RunSpec
from cdi_rl.experiments.survival import (
    KaplanMeier,
    LogRank,
    Median,
    kaplan_meier,
    km_median,
    logrank,
)

__all__ = ["EPISODES_FIELD", "Comparison", "MethodSummary", "RunMetrics", "assumed_episodes",
           "compare", "count_at", "km_of", "sr_post", "success_at", "summarise",
           "t_adapt", "within_budget"]  # fmt: skip

EPISODES_FIELD = "eval_episodes"
"""The ``eval.csv`` column, if an evaluator writes it, with the episodes of each evaluation
(one per held-out failure state); ``success_rate x eval_episodes`` is then its success count."""

Rows = Iterable[Mapping[str, float]]


def within_budget(rows: Rows, budget: int | None) -> list[Mapping[str, float]]:
    """Return the evaluations at or before ``budget`` in step order (all of them for ``None``)."""
    kept = (r for r in rows if budget is None or r["step"] <= budget)
    return sorted(kept, key=lambda r: r["step"])


def t_adapt(rows: Rows, threshold: float = 0.8, budget: int | None = None) -> int | None:
    """Return the step of the first evaluation with ``success_rate >= threshold``, or ``None``.

    :param budget: evaluations after this step are not counted (``None``: all are).
    """
    for row in within_budget(rows, budget):
        if row["success_rate"] >= threshold - 1e-12:
            return int(row["step"])
    return None


def sr_post(rows: Rows, budget: int | None = None) -> float:
    """Return the success rate of the last evaluation (0 when there is none).

    :param budget: evaluations after this step are not counted (``None``: all are).
    """
    within = within_budget(rows, budget)
    return float(within[-1]["success_rate"]) if within else 0.0


def success_at(rows: Rows, step: int) -> float:
    """Return the success rate of the latest evaluation at or before ``step`` (0 before any)."""
    before = within_budget(rows, step)
    return float(before[-1]["success_rate"]) if before else 0.0


def assumed_episodes(spec: RunSpec) -> int | None:
    """Return the episodes of each evaluation of ``spec`` where its rows do not say.

    1 when the run evaluates one episode (its success rate is one Bernoulli outcome), else
    ``None``: repeated episodes from one failure state are not independent trials.
    """
    return 1 if spec.config.eval.episodes == 1 else None


def count_at(rows: Rows, step: int, episodes: int | None = None) -> Count | None:
    """Return the success count of the latest evaluation at or before ``step``.

    Its episodes are the row's :data:`EPISODES_FIELD`, else ``episodes``; before the first
    evaluation, 0 successes of the first row's episodes. ``None`` without rows, when the
    episodes are unknown, or when the rate is not a whole number of them.
    """
    ordered = within_budget(rows, None)
    if not ordered:
        return None
    before = [r for r in ordered if r["step"] <= step]
    row = before[-1] if before else ordered[0]
    rate = float(row["success_rate"]) if before else 0.0
    n = row.get(EPISODES_FIELD, episodes)
    if n is None or n < 1 or int(n) != n:
        return None
    k = round(rate * n)
    return Count(k, int(n)) if abs(rate * n - k) < 1e-3 and 0 <= k <= n else None


@dataclass(frozen=True, slots=True)
class RunMetrics:
    """One run's metrics, as the statistics of a cell use them.

    :ivar seed: the run's seed (runs of two methods with the same seed are paired).
    :ivar t_adapt: ``T_adapt``, ``None`` if censored.
    :ivar sr_post: ``SR_post``.
    :ivar budget: the step budget (the censoring time).
    :ivar count: ``SR_post``'s success count, if known.
    """

    seed: int
    t_adapt: int | None
    sr_post: float
    budget: int
    count: Count | None = None


@dataclass(frozen=True, slots=True)
class MethodSummary:
    """One method on one world and novelty, over its runs.

    :ivar n: the runs.
    :ivar adapted: the runs that reached the threshold within the budget.
    :ivar budget: the step budget (the largest, if the runs differ).
    :ivar km: the Kaplan-Meier "not yet adapted" curve of ``T_adapt``.
    :ivar median: its median ``T_adapt`` with the Brookmeyer-Crowley interval.
    :ivar sr_post: ``SR_post``'s mean with its interval.
    """

    n: int
    adapted: int
    budget: int
    km: KaplanMeier
    median: Median
    sr_post: Interval

    @property
    def censored(self) -> int:
        """Return how many runs never reached the threshold."""
        return self.n - self.adapted

    @property
    def all_censored(self) -> bool:
        """Return whether no run reached the threshold."""
        return self.adapted == 0


def _times(runs: Sequence[RunMetrics]) -> tuple[list[float], list[bool]]:
    times = [float(r.budget if r.t_adapt is None else r.t_adapt) for r in runs]
    return times, [r.t_adapt is not None for r in runs]


def km_of(runs: Sequence[RunMetrics], confidence: float = 0.95) -> KaplanMeier:
    """Return the Kaplan-Meier curve of the runs' ``T_adapt``, each censored at its budget.

    :raises ValueError: no runs.
    """
    return kaplan_meier(*_times(runs), confidence=confidence)


def summarise(
    runs: Sequence[RunMetrics], confidence: float = 0.95, seed: int = BOOTSTRAP_SEED
) -> MethodSummary:
    """Summarise the runs of one cell (see the module docstring).

    :param seed: the bootstrap's seed (used where some run has no success count).
    :raises ValueError: no runs.
    """
    if not runs:
        raise ValueError("summarise needs one or more runs")
    km = km_of(runs, confidence)
    (post,) = proportions([[r.sr_post for r in runs]], [[r.count for r in runs]], confidence,
                          seed)  # fmt: skip
    return MethodSummary(len(runs), km.adapted, max(r.budget for r in runs), km, km_median(km),
                         post)  # fmt: skip


@dataclass(frozen=True, slots=True)
class Comparison:
    """A reference method against another in the same world and novelty.

    :ivar logrank: the log-rank test on ``T_adapt`` (``direction`` +1: the reference adapts
        sooner).
    :ivar rank: the rank test on ``SR_post`` (``direction`` +1: the reference's is higher).
    """

    logrank: LogRank
    rank: RankTest


def compare(reference: Sequence[RunMetrics], other: Sequence[RunMetrics]) -> Comparison:
    """Return the tests of ``reference``'s runs against ``other``'s.

    ``SR_post`` is compared run by run with the signed-rank test when both ran the same seeds
    (once each), with Mann-Whitney otherwise.

    :raises ValueError: a side has no runs.
    """
    if not reference or not other:
        raise ValueError("compare needs runs on both sides")
    test = logrank(*_times(reference), *_times(other))
    seeds_a, seeds_b = [r.seed for r in reference], [r.seed for r in other]
    if len(set(seeds_a)) == len(seeds_a) and len(set(seeds_b)) == len(seeds_b):
        rank = rank_test({r.seed: r.sr_post for r in reference}, {r.seed: r.sr_post for r in other})
    else:
        rank = mann_whitney([r.sr_post for r in reference], [r.sr_post for r in other])
    return Comparison(test, rank)
