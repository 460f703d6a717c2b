"""The paper's metrics: ``T_adapt``, ``SR_post``, and their mean with a 95% interval over seeds.

- ``T_adapt``: the step of the first evaluation whose success rate reaches the threshold
  (0.8); a run that never reaches it within its budget is *censored* at the budget (``None``
  here, reported as "≥ budget").
- ``SR_post``: the success rate of the last evaluation within the budget.
- An evaluation after the budget counts for neither (a CDI run stops at the first episode end
  past its budget and is evaluated there, up to one episode late).
- Over seeds: the mean and Student's t 95% interval ``mean ± t(0.975, n-1)·s/√n`` (``s`` the
  sample standard deviation); with one seed the interval is undefined (reported "n/a"). For
  ``T_adapt`` a censored run counts as its budget, so the mean is a lower bound when any run is
  censored (reported "≥ mean").

Pure Python; no numpy needed.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass

__all__ = ["Interval", "MethodSummary", "mean_interval", "sr_post", "summarise", "t_adapt",
           "t_critical", "within_budget"]  # fmt: skip

_T975 = (
    12.7062, 4.3027, 3.1824, 2.7764, 2.5706, 2.4469, 2.3646, 2.3060, 2.2622, 2.2281,
    2.2010, 2.1788, 2.1604, 2.1448, 2.1314, 2.1199, 2.1098, 2.1009, 2.0930, 2.0860,
    2.0796, 2.0739, 2.0687, 2.0639, 2.0595, 2.0555, 2.0518, 2.0484, 2.0452, 2.0423,
)  # fmt: skip
"""Student's t 0.975 quantiles for 1..30 degrees of freedom."""
_Z975 = 1.959963984540054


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


def t_critical(df: int) -> float:
    """Return Student's t 0.975 quantile for ``df`` degrees of freedom (``df >= 1``).

    A table up to 30, then the Cornish-Fisher expansion (error below 1e-4).
    """
    if df < 1:
        raise ValueError("t_critical needs at least one degree of freedom")
    if df <= len(_T975):
        return _T975[df - 1]
    z = _Z975
    return (
        z
        + (z**3 + z) / (4 * df)
        + (5 * z**5 + 16 * z**3 + 3 * z) / (96 * df**2)
        + (3 * z**7 + 19 * z**5 + 17 * z**3 - 15 * z) / (384 * df**3)
    )


@dataclass(frozen=True, slots=True)
class Interval:
    """A mean over seeds with its 95% t-interval.

    :ivar mean: the sample mean.
    :ivar half_width: ``t·s/√n``, or ``None`` with fewer than two values.
    :ivar n: how many values.
    """

    mean: float
    half_width: float | None
    n: int

    @property
    def low(self) -> float | None:
        """Return the interval's lower end, or ``None``."""
        return None if self.half_width is None else self.mean - self.half_width

    @property
    def high(self) -> float | None:
        """Return the interval's upper end, or ``None``."""
        return None if self.half_width is None else self.mean + self.half_width


def mean_interval(values: Sequence[float]) -> Interval:
    """Return the mean of ``values`` and its 95% t-interval (``None`` half-width for n < 2).

    :raises ValueError: no values.
    """
    n = len(values)
    if n == 0:
        raise ValueError("mean_interval needs at least one value")
    mean = math.fsum(values) / n
    if n < 2:
        return Interval(mean, None, 1)
    var = math.fsum((v - mean) ** 2 for v in values) / (n - 1)
    return Interval(mean, t_critical(n - 1) * math.sqrt(var / n), n)


@dataclass(frozen=True, slots=True)
class MethodSummary:
    """One method on one novelty, over its seeds.

    :ivar t_adapt: ``T_adapt`` over seeds, censored runs counted as the budget.
    :ivar censored: how many runs never reached the threshold.
    :ivar sr_post: ``SR_post`` over seeds.
    :ivar budget: the step budget.
    """

    t_adapt: Interval
    censored: int
    sr_post: Interval
    budget: int

    @property
    def all_censored(self) -> bool:
        """Return whether no run reached the threshold."""
        return self.censored == self.t_adapt.n


def summarise(adapt: Sequence[int | None], post: Sequence[float], budget: int) -> MethodSummary:
    """Summarise the runs of one method on one novelty (``adapt[i]`` ``None`` if censored)."""
    if len(adapt) != len(post):
        raise ValueError("summarise needs one T_adapt and one SR_post per run")
    values = [float(budget if t is None else t) for t in adapt]
    censored = sum(t is None for t in adapt)
    return MethodSummary(mean_interval(values), censored, mean_interval(list(post)), budget)
