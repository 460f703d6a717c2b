"""Kaplan-Meier, its median and interval, and the log-rank test: by hand, a textbook, scipy.

The textbook sample is Freireich et al. (1963)'s leukaemia remission times (Gehan 1965;
Kleinbaum & Klein, *Survival Analysis*, 3rd ed., ch. 2): 21 patients on 6-MP (9 relapses, 12
censored) and 21 on placebo (all relapsed). Kleinbaum & Klein tabulate the 6-MP group's KM
estimate (0.857 at 6 weeks, ..., 0.448 at 23, median 23) and the log-rank test of the groups
(O = 9, E = 19.25 for 6-MP; chi-square 16.79); R's ``survdiff`` on ``MASS::gehan`` prints the
same chi-square (16.8).
"""

from __future__ import annotations

import math
from statistics import NormalDist

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cdi_rl.experiments.survival import kaplan_meier, km_median, logrank, z_value

MP = [6, 6, 6, -6, 7, -9, 10, -10, -11, 13, 16, -17, -19, -20, 22, 23, -25, -32, -32, -34, -35]
"""6-MP weeks of remission; negative: censored."""
PLACEBO = [1, 1, 2, 2, 3, 4, 4, 5, 5, 8, 8, 8, 8, 11, 11, 12, 12, 15, 17, 22, 23]


def split(signed: list[int]) -> tuple[list[float], list[bool]]:
    return [float(abs(t)) for t in signed], [t > 0 for t in signed]


def test_kaplan_meier_by_hand() -> None:
    # T_adapt 2000, 4000, 4000, 6000 and one run censored at its 8,000-step budget
    km = kaplan_meier([2000, 4000, 4000, 8000, 6000], [True, True, True, False, True])
    assert km.times == (2000, 4000, 6000, 8000)
    assert km.at_risk == (5, 4, 2, 1) and km.events == (1, 2, 1, 0) and km.censored == (0, 0, 0, 1)
    # S = 4/5, then x 2/4, then x 1/2; the censored run does not lower it
    assert km.survival == pytest.approx((0.8, 0.4, 0.2, 0.2))
    assert (km.n, km.adapted) == (5, 4)
    assert km.at(0) == 1.0 and km.at(3999) == pytest.approx(0.8) and km.at(10**6) == 0.2
    # Greenwood: sum d/(n(n-d)) = 1/20 at 2000; log-log: S^exp(+-1.96 sqrt(v)/|ln S|)
    sigma = math.sqrt(1 / 20) / abs(math.log(0.8))
    z = 1.959963984540054
    assert km.low[0] == pytest.approx(0.8 ** math.exp(z * sigma))  # 0.2038
    assert km.high[0] == pytest.approx(0.8 ** math.exp(-z * sigma))  # 0.9692
    assert km.low[0] == pytest.approx(0.20380, abs=1e-5)
    assert km.high[0] == pytest.approx(0.96918, abs=1e-5)
    # at 6000: v = 1/20 + 2/8 + 1/2 = 0.8, S = 0.2: upper curve 0.2^exp(-1.96 * 0.894/1.609)
    assert km.high[2] == pytest.approx(0.58185, abs=1e-5)


def test_the_median_and_its_interval_by_hand() -> None:
    km = kaplan_meier([2000, 4000, 4000, 8000, 6000], [True, True, True, False, True])
    m = km_median(km)
    # S first <= 0.5 at 4000; the lower curve (0.204) at 2000; the upper one stays at 0.58 > 0.5
    assert (m.value, m.low, m.high, m.reached) == (4000, 2000, None, True)


def test_the_median_without_censoring_is_the_lower_median() -> None:
    assert km_median(kaplan_meier([1, 2, 3, 4], [True] * 4)).value == 2  # S(2) = 0.5
    assert km_median(kaplan_meier([3, 1, 2], [True] * 3)).value == 2
    # every run adapted: the curves reach 0 at the last step, so the interval ends there
    m = km_median(kaplan_meier([10, 20, 30], [True] * 3))
    assert m.value == 20 and m.high == 30


def test_all_censored_means_not_reached() -> None:
    km = kaplan_meier([500, 500, 500], [False] * 3)
    assert km.survival == (1.0,) and km.low == (1.0,) and km.high == (1.0,) and km.adapted == 0
    m = km_median(km)
    assert (m.value, m.low, m.high, m.reached) == (None, None, None, False)


def test_the_textbook_kaplan_meier() -> None:
    times, observed = split(MP)
    km = kaplan_meier(times, observed)
    table = {6: 0.857, 7: 0.807, 10: 0.753, 13: 0.690, 16: 0.627, 22: 0.538, 23: 0.448}
    for week, s in table.items():
        assert km.at(week) == pytest.approx(s, abs=5e-4)
    assert km.at(35) == pytest.approx(0.448, abs=5e-4)
    m = km_median(km)
    assert m.value == 23 and m.low == 13 and m.high is None  # log-log: S's upper curve >= 0.68


def test_the_textbook_logrank() -> None:
    mp, placebo = split(MP), split(PLACEBO)
    test = logrank(*mp, *placebo)
    assert test.observed == 9 and test.expected == pytest.approx(19.25, abs=5e-3)
    assert test.statistic == pytest.approx(16.79, abs=5e-3)
    assert test.p_value == pytest.approx(4.17e-5, rel=1e-2) and test.direction == -1
    back = logrank(*placebo, *mp)
    assert back.p_value == pytest.approx(test.p_value) and back.direction == 1


def test_logrank_by_hand() -> None:
    # a: events at 1, 2; b: an event at 3, one censored at 4. At 1: n 4, n_a 2 -> E 1/2,
    # V 1/2*1/2*3/3; at 2: n 3, n_a 1 -> E 1/3, V 1/3*2/3*2/2; at 3 a is out of the risk set.
    t = logrank([1, 2], [True, True], [3, 4], [True, False])
    assert t.observed == 2 and t.expected == pytest.approx(5 / 6)
    assert t.variance == pytest.approx(1 / 4 + 2 / 9)
    assert t.z == pytest.approx(7 / math.sqrt(17))  # (7/6) / sqrt(17/36)
    assert t.p_value == pytest.approx(2 * (1 - NormalDist().cdf(7 / math.sqrt(17))))


def test_logrank_without_a_difference_to_see() -> None:
    censored = logrank([100, 100], [False, False], [100, 100, 100], [False] * 3)
    assert (censored.p_value, censored.z, censored.direction) == (1.0, 0.0, 0)
    same = logrank([5, 7, 9], [True, True, False], [5, 7, 9], [True, True, False])
    assert same.p_value == pytest.approx(1.0) and same.direction == 0
    together = logrank([5, 5], [True, True], [5], [True])  # everyone adapts at once: V = 0
    assert together.p_value == 1.0
    with pytest.raises(ValueError):
        logrank([], [], [1], [True])


def test_bad_input() -> None:
    with pytest.raises(ValueError):
        kaplan_meier([], [])
    with pytest.raises(ValueError):
        kaplan_meier([1, 2], [True])
    with pytest.raises(ValueError):
        z_value(1.0)
    assert z_value(0.95) == pytest.approx(1.959964, abs=1e-6)


samples = st.lists(
    st.tuples(st.integers(1, 12).map(lambda k: 1000 * k), st.booleans()), min_size=1, max_size=15
)


@settings(max_examples=150, deadline=None)
@given(samples)
def test_kaplan_meier_laws(sample: list[tuple[int, bool]]) -> None:
    times, observed = [float(t) for t, _ in sample], [e for _, e in sample]
    km = kaplan_meier(times, observed)
    s, lo, hi = np.array(km.survival), np.array(km.low), np.array(km.high)
    assert np.all(np.diff(s) <= 1e-12) and np.all(np.diff(lo) <= 1e-12)
    assert np.all(np.diff(hi) <= 1e-12)
    assert np.all((lo >= 0) & (hi <= 1) & (lo <= s + 1e-12) & (s <= hi + 1e-12))
    assert km.adapted == sum(observed) and km.n == len(sample)
    m = km_median(km)
    if m.value is not None:
        assert km.at(m.value) <= 0.5 + 1e-9 and (m.low is None or m.low <= m.value)
        assert m.high is None or m.high >= m.value
    else:
        assert s[-1] > 0.5


@settings(max_examples=100, deadline=None)
@given(st.lists(st.integers(1, 9), min_size=1, max_size=15))
def test_without_censoring_kaplan_meier_is_one_minus_the_ecdf(times: list[int]) -> None:
    km = kaplan_meier(times, [True] * len(times))
    for t in range(11):
        assert km.at(t) == pytest.approx(1 - sum(x <= t for x in times) / len(times))
    lower_median = sorted(times)[math.ceil(len(times) / 2) - 1]
    assert km_median(km).value == lower_median


@pytest.mark.filterwarnings("ignore:The confidence interval is undefined")
@settings(max_examples=100, deadline=None)
@given(samples)
def test_kaplan_meier_agrees_with_scipy(sample: list[tuple[int, bool]]) -> None:
    stats = pytest.importorskip("scipy.stats")
    times, observed = np.array([t for t, _ in sample], float), np.array([e for _, e in sample])
    if not observed.any():
        return  # scipy's ecdf has nothing to estimate
    km = kaplan_meier(times, observed)
    data = stats.CensoredData(uncensored=times[observed], right=times[~observed])
    sf = stats.ecdf(data).sf
    ci = sf.confidence_interval(method="log-log")
    for t in np.unique(times[observed]):
        j = km.times.index(t)
        assert km.survival[j] == pytest.approx(float(sf.evaluate(t)), abs=1e-12)
        s = km.survival[j]
        if 1e-9 < s < 1:  # scipy leaves the interval undefined at 0
            assert km.low[j] == pytest.approx(float(ci.low.evaluate(t)), abs=1e-9)
            assert km.high[j] == pytest.approx(float(ci.high.evaluate(t)), abs=1e-9)


@settings(max_examples=100, deadline=None)
@given(samples, samples)
def test_logrank_agrees_with_scipy_and_is_symmetric(
    a: list[tuple[int, bool]], b: list[tuple[int, bool]]
) -> None:
    stats = pytest.importorskip("scipy.stats")
    ta, ea = np.array([t for t, _ in a], float), np.array([e for _, e in a])
    tb, eb = np.array([t for t, _ in b], float), np.array([e for _, e in b])
    ours, back = logrank(ta, ea, tb, eb), logrank(tb, eb, ta, ea)
    assert back.p_value == pytest.approx(ours.p_value) and back.direction == -ours.direction
    assert 0 <= ours.p_value <= 1
    if ours.variance > 1e-9:
        res = stats.logrank(
            stats.CensoredData(uncensored=ta[ea], right=ta[~ea]),
            stats.CensoredData(uncensored=tb[eb], right=tb[~eb]),
        )
        assert ours.z == pytest.approx(float(res.statistic), abs=1e-9)
        assert ours.p_value == pytest.approx(float(res.pvalue), abs=1e-9)
