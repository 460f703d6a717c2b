"""Rank tests of two methods' ``SR_post``, exact under ties; Holm's adjustment.

- :func:`signed_rank`: Wilcoxon's signed-rank test of paired values (runs of the same seed):
  the differences ``d_i = x_i - y_i``, zeros dropped (Wilcoxon's convention), ranked by
  ``|d_i|`` with tied values given their mid-rank; ``T⁺`` = the sum of the ranks of the positive
  differences. Its null distribution, every sign ``±`` equally likely and independent, is
  computed exactly for the observed ranks (ties included) by convolving the doubled ranks (whole
  numbers) one by one, so the test is exact at any ``n`` and with any ties: no normal
  approximation, which a 10-seed comparison of success rates in 5% steps (ties everywhere)
  would make unreliable.
- :func:`mann_whitney`: the Mann-Whitney U (Wilcoxon rank-sum) test of two independent
  samples: mid-ranks of the pooled values, ``U = R_x - m(m+1)/2``; its null distribution (every
  choice of ``m`` of the pooled ranks equally likely) exact by dynamic programming up to
  :data:`EXACT_LIMIT` values in all, beyond which the normal approximation with the tie
  correction ``Var U = mn/12 · ((N+1) - Σ(t³-t)/(N(N-1)))`` is used.
- Two-sided ``p = min(1, 2 min(P(S ≥ s), P(S ≤ s)))`` under the exact distribution. No
  non-zero difference (identical paired samples) or a single value in all: ``p = 1``.
- :func:`rank_test`: the signed-rank test when both methods ran the same seeds (paired by seed:
  seeds share the pool draws of a run), Mann-Whitney otherwise (a partial grid).
- :func:`holm`: Holm's (1979) step-down adjustment of a family of p-values.

numpy only; checked against ``scipy.stats.wilcoxon`` / ``mannwhitneyu`` in the tests.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np

__all__ = ["EXACT_LIMIT", "RankTest", "holm", "mann_whitney", "rank_test", "signed_rank"]

EXACT_LIMIT = 100
"""The most pooled values for which Mann-Whitney's distribution is computed exactly."""
_DECIMALS = 9
"""Values are rounded to this many decimals before ranking (0.85 - 0.8 ties 0.35 - 0.3)."""

TestName = Literal["signed-rank", "mann-whitney"]


@dataclass(frozen=True, slots=True)
class RankTest:
    """A two-sided rank test of ``x`` against ``y``.

    :ivar name: ``"signed-rank"`` (paired) or ``"mann-whitney"``.
    :ivar statistic: ``T⁺`` or ``U`` of ``x``.
    :ivar p_value: two-sided.
    :ivar n: the non-zero differences (signed-rank) or the values in all (Mann-Whitney).
    :ivar direction: +1 where ``x`` tends to be larger, -1 smaller, 0 neither.
    :ivar exact: whether ``p_value`` is exact (not the normal approximation).
    """

    name: TestName
    statistic: float
    p_value: float
    n: int
    direction: int
    exact: bool = True


def midranks(values: np.ndarray) -> np.ndarray:
    """Return the ranks of ``values`` (1 = smallest), tied values sharing their mean rank."""
    _, inverse, counts = np.unique(values, return_inverse=True, return_counts=True)
    ends = np.cumsum(counts)
    return (ends - (counts - 1) / 2.0)[inverse.ravel()]


def _two_sided(dist: np.ndarray, observed: int) -> float:
    """Return ``min(1, 2 min(P(S ≥ s), P(S ≤ s)))`` of ``dist`` (probabilities of 0, 1, ...)."""
    upper, lower = float(dist[observed:].sum()), float(dist[: observed + 1].sum())
    return min(1.0, 2.0 * min(upper, lower))


def _sign(x: float) -> int:
    return 0 if abs(x) < 1e-9 else (1 if x > 0 else -1)


def signed_rank(x: Sequence[float], y: Sequence[float]) -> RankTest:
    """Return Wilcoxon's exact signed-rank test of the pairs ``(x_i, y_i)`` (module docstring).

    :raises ValueError: no pairs, or ``x`` and ``y`` differ in length.
    """
    if len(x) != len(y) or not x:
        raise ValueError("signed_rank needs one or more pairs")
    d = np.round(np.asarray(x, dtype=float) - np.asarray(y, dtype=float), _DECIMALS)
    d = d[d != 0]
    if d.size == 0:
        return RankTest("signed-rank", 0.0, 1.0, 0, 0)
    doubled = np.rint(2 * midranks(np.abs(d))).astype(int)
    dist = np.zeros(int(doubled.sum()) + 1)
    dist[0] = 1.0
    for r in doubled:  # one more rank, its sign + or - with probability 1/2 each
        dist = (dist + np.concatenate([np.zeros(r), dist[: dist.size - r]])) / 2
    t2 = int(doubled[d > 0].sum())
    p = _two_sided(dist, t2)
    return RankTest("signed-rank", t2 / 2, p, int(d.size), _sign(2 * t2 - doubled.sum()))


def mann_whitney(x: Sequence[float], y: Sequence[float]) -> RankTest:
    """Return the Mann-Whitney U test of ``x`` against ``y`` (see the module docstring).

    :raises ValueError: a sample is empty.
    """
    if not x or not y:
        raise ValueError("mann_whitney needs two non-empty samples")
    m, n = len(x), len(y)
    pooled = np.round(np.concatenate([np.asarray(x, float), np.asarray(y, float)]), _DECIMALS)
    ranks = midranks(pooled)
    u = float(ranks[:m].sum()) - m * (m + 1) / 2
    direction = _sign(u - m * n / 2)
    if np.unique(pooled).size == 1:
        return RankTest("mann-whitney", u, 1.0, m + n, 0)
    if m + n > EXACT_LIMIT:
        return RankTest("mann-whitney", u, _normal_u(u, m, n, pooled), m + n, direction, False)
    doubled = np.rint(2 * ranks).astype(int)
    ways = np.zeros((m + 1, int(doubled.sum()) + 1))  # ways[k, s]: k ranks chosen, sum s
    ways[0, 0] = 1.0
    for r in doubled:
        ways[1:, r:] += ways[:-1, : ways.shape[1] - r].copy()
    dist = ways[m] / ways[m].sum()
    return RankTest("mann-whitney", u, _two_sided(dist, int(doubled[:m].sum())), m + n, direction)


def _normal_u(u: float, m: int, n: int, pooled: np.ndarray) -> float:
    """Return the two-sided normal-approximation p-value of ``U`` with the tie correction."""
    big = m + n
    _, ties = np.unique(pooled, return_counts=True)
    var = m * n / 12 * ((big + 1) - float(np.sum(ties**3 - ties)) / (big * (big - 1)))
    return min(1.0, math.erfc(abs(u - m * n / 2) / math.sqrt(2 * var)))


def rank_test(x: Mapping[int, float], y: Mapping[int, float]) -> RankTest:
    """Return the rank test of two methods' values by seed (see the module docstring).

    :param x: seed -> the first method's value.
    :param y: seed -> the second method's value.
    :raises ValueError: a method has no value.
    """
    if x and set(x) == set(y):
        seeds = sorted(x)
        return signed_rank([x[s] for s in seeds], [y[s] for s in seeds])
    return mann_whitney(list(x.values()), list(y.values()))


def holm(p_values: Sequence[float | None]) -> list[float | None]:
    """Return Holm's adjusted p-values (``None`` entries are left out of the family and kept).

    The ``i``-th smallest of ``m`` becomes ``max_{j ≤ i} min(1, (m - j + 1) p_(j))``.
    """
    order = sorted((p, i) for i, p in enumerate(p_values) if p is not None)
    out: list[float | None] = list(p_values)
    running = 0.0
    for rank, (p, i) in enumerate(order):
        running = max(running, min(1.0, (len(order) - rank) * p))
        out[i] = running
    return out
