"""Time to adaptation as right-censored data: Kaplan-Meier, its median, the log-rank test.

A run's ``T_adapt`` is an *event* (the first evaluation step whose success rate reaches the
threshold) or is *right-censored* at the budget: the run is only known not to have adapted by
then. Averaging a censored run as if it were the budget biases every mean; these estimators
use the censored runs for exactly what they say.

- :func:`kaplan_meier`: the product-limit estimate ``S(t) = Π_{t_j ≤ t} (1 - d_j / n_j)`` of the
  fraction of runs *not yet adapted* at step ``t`` (``t_j`` the distinct event steps, ``d_j``
  the runs adapting at ``t_j``, ``n_j`` the runs still at risk, i.e. with time ``≥ t_j``; a
  run censored at ``t_j`` is at risk there), Greenwood's variance
  ``Var S(t) = S(t)² Σ_{t_j ≤ t} d_j / (n_j (n_j - d_j))`` and the pointwise interval on the
  log-log scale (Kalbfleisch & Prentice 1980): ``S(t)^exp(±z sigma(t))``,
  ``sigma(t)² = Σ d_j / (n_j (n_j - d_j)) / (log S(t))²``, which stays inside [0, 1].
- :func:`km_median`: the smallest step with ``S(t) ≤ 0.5``, and its interval by Brookmeyer &
  Crowley (1982) with the log-log transform: the steps whose pointwise interval contains 0.5,
  from the first step where the lower curve reaches 0.5 to the first where the upper curve
  does. ``None`` where a curve never gets there within the follow-up: "not reached".
- :func:`logrank`: Mantel's log-rank test of two samples, ``Z = (O - E) / √V`` over the pooled
  event steps with ``E = Σ d_j n_{1j} / n_j`` and the hypergeometric variance
  ``V = Σ d_j (n_{1j}/n_j)(1 - n_{1j}/n_j)(n_j - d_j)/(n_j - 1)``; two-sided ``p`` from the
  normal distribution (``χ²₁ = Z²``). ``V = 0`` (no event, or no step where both samples are
  at risk with a choice left) means no evidence of a difference: ``p = 1``.

numpy only (the normal quantile from :mod:`statistics`); checked against ``scipy.stats`` in the
tests.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from statistics import NormalDist

import numpy as np

__all__ = [
    "KaplanMeier",
    "LogRank",
    "Median",
    "kaplan_meier",
    "km_median",
    "logrank",
    "z_value",
]

_EPS = 1e-12


def z_value(confidence: float) -> float:
    """Return the two-sided standard normal quantile ``z`` of ``confidence`` (1.96 for 0.95).

    :raises ValueError: ``confidence`` outside (0, 1).
    """
    if not 0 < confidence < 1:
        raise ValueError(f"confidence must lie in (0, 1), not {confidence!r}")
    return NormalDist().inv_cdf(0.5 + confidence / 2)


@dataclass(frozen=True, slots=True)
class KaplanMeier:
    """The Kaplan-Meier "not yet adapted" curve of one sample, one entry per distinct time.

    :ivar times: the distinct times (events and censorings), increasing.
    :ivar at_risk: ``n_j``, the runs with a time ``≥ times[j]``.
    :ivar events: ``d_j``, the runs adapting at ``times[j]``.
    :ivar censored: the runs censored at ``times[j]``.
    :ivar survival: ``S`` on ``[times[j], times[j+1])`` (1 before ``times[0]``).
    :ivar low: the pointwise log-log interval's lower curve.
    :ivar high: its upper curve.
    :ivar confidence: the intervals' level.
    """

    times: tuple[float, ...]
    at_risk: tuple[int, ...]
    events: tuple[int, ...]
    censored: tuple[int, ...]
    survival: tuple[float, ...]
    low: tuple[float, ...]
    high: tuple[float, ...]
    confidence: float = 0.95

    @property
    def n(self) -> int:
        """Return how many runs the sample has."""
        return self.at_risk[0] if self.at_risk else 0

    @property
    def adapted(self) -> int:
        """Return how many runs adapted (were not censored)."""
        return sum(self.events)

    def at(self, t: float) -> float:
        """Return ``S(t)``, the estimated fraction of runs not adapted by step ``t``."""
        j = int(np.searchsorted(self.times, t, side="right"))
        return 1.0 if j == 0 else self.survival[j - 1]


def kaplan_meier(
    times: Sequence[float] | np.ndarray,
    observed: Sequence[bool] | np.ndarray,
    confidence: float = 0.95,
) -> KaplanMeier:
    """Return the Kaplan-Meier curve with Greenwood log-log intervals (see the module docstring).

    :param times: each run's event or censoring time.
    :param observed: whether each run's time is an event (``False``: censored).
    :raises ValueError: no runs, or lengths that differ.
    """
    t = np.asarray(times, dtype=float)
    e = np.asarray(observed, dtype=bool)
    if t.shape != e.shape or t.ndim != 1 or t.size == 0:
        raise ValueError("kaplan_meier needs one or more runs, one time and one flag each")
    z = z_value(confidence)
    distinct = np.unique(t)
    at_risk = (t[None, :] >= distinct[:, None]).sum(axis=1)
    here = t[None, :] == distinct[:, None]
    events = (here & e[None, :]).sum(axis=1)
    censored = (here & ~e[None, :]).sum(axis=1)
    survival = np.cumprod(1.0 - events / at_risk)
    with np.errstate(divide="ignore", invalid="ignore"):
        greenwood = np.cumsum(np.where(events > 0, events / (at_risk * (at_risk - events)), 0.0))
        sigma = np.sqrt(greenwood) / np.abs(np.log(survival))
        low = survival ** np.exp(z * sigma)
        high = survival ** np.exp(-z * sigma)
    one, zero = survival >= 1.0 - _EPS, survival <= _EPS
    low = np.where(one, 1.0, np.where(zero, 0.0, low))
    high = np.where(one, 1.0, np.where(zero, 0.0, high))
    return KaplanMeier(
        tuple(distinct.tolist()), tuple(at_risk.tolist()), tuple(events.tolist()),
        tuple(censored.tolist()), tuple(survival.tolist()), tuple(low.tolist()),
        tuple(high.tolist()), confidence,
    )  # fmt: skip


@dataclass(frozen=True, slots=True)
class Median:
    """A Kaplan-Meier median with its Brookmeyer-Crowley interval; ``None``: not reached.

    :ivar value: the smallest time with ``S(t) ≤ 0.5``.
    :ivar low: the interval's lower end (the first time the lower curve is ``≤ 0.5``).
    :ivar high: its upper end (the first time the upper curve is ``≤ 0.5``).
    :ivar confidence: the interval's level.
    """

    value: float | None
    low: float | None
    high: float | None
    confidence: float = 0.95

    @property
    def reached(self) -> bool:
        """Return whether half the runs adapted within the follow-up."""
        return self.value is not None


def _first_at_or_below(
    times: Sequence[float], curve: Sequence[float], level: float
) -> float | None:
    for t, s in zip(times, curve, strict=True):
        if s <= level + _EPS:
            return t
    return None


def km_median(km: KaplanMeier) -> Median:
    """Return the median of ``km`` and its interval (see the module docstring)."""
    return Median(
        _first_at_or_below(km.times, km.survival, 0.5),
        _first_at_or_below(km.times, km.low, 0.5),
        _first_at_or_below(km.times, km.high, 0.5),
        km.confidence,
    )


@dataclass(frozen=True, slots=True)
class LogRank:
    """The log-rank test of sample ``a`` against sample ``b``.

    :ivar observed: ``O``, the events of ``a``.
    :ivar expected: ``E``, the events ``a`` would have under the null hypothesis.
    :ivar variance: ``V``, the variance of ``O - E``.
    :ivar p_value: two-sided.
    """

    observed: float
    expected: float
    variance: float
    p_value: float

    @property
    def z(self) -> float:
        """Return ``(O - E) / √V`` (0 when ``V = 0``)."""
        if self.variance <= 0:
            return 0.0
        return (self.observed - self.expected) / math.sqrt(self.variance)

    @property
    def statistic(self) -> float:
        """Return the chi-square statistic ``Z²`` (one degree of freedom)."""
        return self.z**2

    @property
    def direction(self) -> int:
        """Return +1 where ``a`` has more events than expected (adapts sooner), -1, or 0."""
        diff = self.observed - self.expected
        return 0 if abs(diff) < 1e-9 else (1 if diff > 0 else -1)


def logrank(
    a_times: Sequence[float] | np.ndarray,
    a_observed: Sequence[bool] | np.ndarray,
    b_times: Sequence[float] | np.ndarray,
    b_observed: Sequence[bool] | np.ndarray,
) -> LogRank:
    """Return the log-rank test of ``a`` against ``b`` (see the module docstring).

    :raises ValueError: a sample is empty, or its times and flags differ in length.
    """
    ta, ea = np.asarray(a_times, dtype=float), np.asarray(a_observed, dtype=bool)
    tb, eb = np.asarray(b_times, dtype=float), np.asarray(b_observed, dtype=bool)
    if ta.size == 0 or tb.size == 0 or ta.shape != ea.shape or tb.shape != eb.shape:
        raise ValueError("logrank needs two non-empty samples, one time and one flag per run")
    t, e = np.concatenate([ta, tb]), np.concatenate([ea, eb])
    first = np.arange(t.size) < ta.size
    steps = np.unique(t[e])
    risk = t[None, :] >= steps[:, None]
    n, n1 = risk.sum(axis=1), (risk & first).sum(axis=1)
    died = (t[None, :] == steps[:, None]) & e[None, :]
    d, d1 = died.sum(axis=1), (died & first).sum(axis=1)
    share = n1 / n
    expected = float(np.sum(d * share))
    with np.errstate(divide="ignore", invalid="ignore"):
        terms = np.where(n > 1, d * share * (1 - share) * (n - d) / (n - 1), 0.0)
    variance = float(np.sum(terms))
    observed = float(np.sum(d1))
    if variance <= _EPS:
        return LogRank(observed, expected, 0.0, 1.0)
    z = (observed - expected) / math.sqrt(variance)
    return LogRank(observed, expected, variance, min(1.0, math.erfc(abs(z) / math.sqrt(2))))
