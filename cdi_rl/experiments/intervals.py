"""Intervals for success rates in [0, 1]: Wilson on pooled counts, or a bootstrap over runs.

- :func:`wilson`: the score interval of a binomial proportion (Wilson 1927) for ``k`` successes
  in ``n`` trials, ``p̂ = k/n``::

      (p̂ + z²/2n ± z √(p̂(1 - p̂)/n + z²/4n²)) / (1 + z²/n)

  It lies in [0, 1], is never empty at ``k = 0`` or ``k = n`` (0/20 gives [0, 0.161]) and keeps
  close to its nominal coverage for small ``n`` where the Wald interval ``p̂ ± z √(p̂(1-p̂)/n)``
  does not (Brown, Cai & DasGupta 2001; Newcombe 1998).
- :func:`bootstrap_means`: the percentile bootstrap of a mean over runs (Efron & Tibshirani
  1993, ch. 13): ``B`` resamples of the runs with replacement, the ``alpha/2`` and ``1 - alpha/2``
  quantiles of their means (linear interpolation). A mean of values in [0, 1] resamples to
  values in [0, 1], so the interval does too. Seeded (``numpy.random.default_rng(seed)``) and
  computed on the values sorted, so the same values give the same interval in any order. With
  one run there is nothing to resample: no interval.
- :func:`proportions`: which one applies. Wilson on the runs' pooled counts
  ``Σ k_i / Σ n_i`` when every run gives its success count out of its evaluation episodes (the
  runs' episodes are then treated as independent trials of one success probability), the
  bootstrap over runs otherwise.

numpy only.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np

from cdi_rl.experiments.survival import z_value

__all__ = [
    "BOOTSTRAP_RESAMPLES",
    "BOOTSTRAP_SEED",
    "Count",
    "Interval",
    "bootstrap_means",
    "proportions",
    "wilson",
]

BOOTSTRAP_RESAMPLES = 10_000
"""Resamples of the runs in a bootstrap interval."""
BOOTSTRAP_SEED = 0
"""The bootstrap's seed (every interval of a report uses it)."""

IntervalMethod = Literal["wilson", "bootstrap"]


@dataclass(frozen=True, slots=True)
class Count:
    """Successes out of evaluation episodes.

    :ivar successes: episodes that succeeded.
    :ivar episodes: episodes run (``≥ 1``).
    """

    successes: int
    episodes: int

    def __post_init__(self) -> None:
        """Refuse a count that is not one.

        :raises ValueError: ``episodes < 1`` or ``successes`` outside ``[0, episodes]``.
        """
        if self.episodes < 1 or not 0 <= self.successes <= self.episodes:
            raise ValueError(f"not a success count: {self.successes} of {self.episodes}")


@dataclass(frozen=True, slots=True)
class Interval:
    """An estimate of a success rate with its interval.

    :ivar estimate: the mean over runs, or the pooled proportion for Wilson.
    :ivar low: the lower end, or ``None`` (one run, no counts: no interval).
    :ivar high: the upper end, or ``None``.
    :ivar method: ``"wilson"`` or ``"bootstrap"``.
    :ivar n: the runs.
    :ivar confidence: the level.
    """

    estimate: float
    low: float | None
    high: float | None
    method: IntervalMethod
    n: int
    confidence: float = 0.95


def wilson(successes: int, trials: int, confidence: float = 0.95, runs: int = 1) -> Interval:
    """Return the Wilson score interval of ``successes / trials`` (see the module docstring).

    :param runs: how many runs pooled their counts (recorded in the result).
    :raises ValueError: ``trials < 1`` or ``successes`` outside ``[0, trials]``.
    """
    Count(successes, trials)  # checks them
    z, n, p = z_value(confidence), trials, successes / trials
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z / (1 + z * z / n) * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    low = 0.0 if successes == 0 else max(0.0, centre - half)
    high = 1.0 if successes == trials else min(1.0, centre + half)
    return Interval(p, low, high, "wilson", runs, confidence)


def bootstrap_means(
    values: np.ndarray,
    confidence: float = 0.95,
    resamples: int = BOOTSTRAP_RESAMPLES,
    seed: int = BOOTSTRAP_SEED,
) -> tuple[np.ndarray, np.ndarray]:
    """Return the percentile-bootstrap interval of the mean of each row of ``values``.

    Every row is resampled with the same draws of the columns (the runs), so the intervals of
    a learning curve's steps come from one set of resampled runs.

    :param values: rows x runs (at least two runs).
    :return: the lower and the upper ends, one per row.
    :raises ValueError: fewer than two runs, or ``resamples < 1``.
    """
    v = np.sort(np.atleast_2d(np.asarray(values, dtype=float)), axis=1)
    runs = v.shape[1]
    if runs < 2 or resamples < 1:
        raise ValueError("a bootstrap needs two or more runs and one or more resamples")
    z_value(confidence)  # checks it
    rng = np.random.default_rng(seed)
    weights = rng.multinomial(runs, np.full(runs, 1.0 / runs), size=resamples) / runs
    means = v @ weights.T  # rows x resamples
    alpha = 1.0 - confidence
    low, high = np.quantile(means, [alpha / 2, 1 - alpha / 2], axis=1)
    return np.clip(low, v.min(axis=1), v.max(axis=1)), np.clip(high, v.min(axis=1), v.max(axis=1))


def proportions(
    rates: np.ndarray | Sequence[Sequence[float]],
    counts: Sequence[Sequence[Count | None]] | None = None,
    confidence: float = 0.95,
    seed: int = BOOTSTRAP_SEED,
) -> list[Interval]:
    """Return the interval of the mean success rate of each row of ``rates`` (rows x runs).

    :param counts: the runs' success counts, row by row (``None`` where a run's is unknown);
        a row where every run has one gets Wilson on the pooled counts, any other row the
        bootstrap over runs (no interval with one run).
    :raises ValueError: no runs, ``counts`` of another shape, or a rate outside [0, 1].
    """
    r = np.atleast_2d(np.asarray(rates, dtype=float))
    if r.shape[1] == 0:
        raise ValueError("an interval needs one or more runs")
    if np.any((r < -1e-9) | (r > 1 + 1e-9)):
        raise ValueError("a success rate lies in [0, 1]")
    if counts is not None and [len(c) for c in counts] != [r.shape[1]] * r.shape[0]:
        raise ValueError("counts must give one entry per run in every row")
    n = r.shape[1]
    pooled = {i: _pooled(row, confidence, n) for i, row in enumerate(counts or ())
              if all(c is not None for c in row)}  # fmt: skip
    rest = [i for i in range(r.shape[0]) if i not in pooled]
    ends: dict[int, tuple[float | None, float | None]] = {i: (None, None) for i in rest}
    if rest and n >= 2:
        low, high = bootstrap_means(r[rest], confidence, seed=seed)
        ends = {i: (float(lo), float(hi)) for i, lo, hi in zip(rest, low, high, strict=True)}
    return [
        pooled[i] if i in pooled
        else Interval(float(r[i].mean()), *ends[i], "bootstrap", n, confidence)
        for i in range(r.shape[0])
    ]  # fmt: skip


def _pooled(row: Sequence[Count | None], confidence: float, runs: int) -> Interval:
    known = [c for c in row if c is not None]
    return wilson(sum(c.successes for c in known), sum(c.episodes for c in known), confidence, runs)
