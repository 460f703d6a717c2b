"""Wilson and bootstrap intervals, the exact rank tests and Holm's adjustment.

Wilson's textbook values are Newcombe (1998, *Statistics in Medicine* 17:857, Table I, method
3): 81/263 -> 0.2553-0.3662, 15/148 -> 0.0624-0.1605, 0/20 -> 0-0.1611, 1/29 -> 0.0061-0.1718.
The rank tests are checked by hand on small samples and against scipy's exact permutation
versions (``PermutationMethod(n_resamples=inf)``) on random samples with ties.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cdi_rl.experiments.intervals import Count, bootstrap_means, proportions, wilson
from cdi_rl.experiments.significance import (
    EXACT_LIMIT,
    holm,
    mann_whitney,
    midranks,
    rank_test,
    signed_rank,
)


@pytest.mark.parametrize(
    ("k", "n", "low", "high"),
    [
        (81, 263, 0.2553, 0.3662),
        (15, 148, 0.0624, 0.1605),
        (0, 20, 0.0, 0.1611),
        (1, 29, 0.0061, 0.1718),
    ],
)
def test_wilson_against_newcombe(k: int, n: int, low: float, high: float) -> None:
    i = wilson(k, n)
    assert i.low is not None and i.high is not None
    assert (round(i.low, 4), round(i.high, 4)) == (low, high)
    assert i.estimate == k / n and i.method == "wilson"


def test_wilson_ends_and_errors() -> None:
    assert wilson(20, 20).high == 1.0 and wilson(0, 20).low == 0.0
    assert wilson(1, 2).low == pytest.approx(0.0945, abs=1e-4)  # one success of two
    for k, n in [(3, 2), (-1, 2), (0, 0)]:
        with pytest.raises(ValueError):
            wilson(k, n)
    with pytest.raises(ValueError):
        Count(2, 1)


@settings(max_examples=200, deadline=None)
@given(st.integers(1, 500).flatmap(lambda n: st.tuples(st.integers(0, n), st.just(n))))
def test_wilson_laws_and_scipy(kn: tuple[int, int]) -> None:
    k, n = kn
    i = wilson(k, n)
    assert i.low is not None and i.high is not None
    assert 0 <= i.low <= k / n <= i.high <= 1
    stats = pytest.importorskip("scipy.stats")
    ci = stats.binomtest(k, n).proportion_ci(method="wilson")
    assert (i.low, i.high) == pytest.approx((ci.low, ci.high), abs=1e-12)


def test_bootstrap_is_seeded_order_free_and_inside_the_values() -> None:
    values = np.array([[0.0, 0.2, 0.9, 1.0, 0.5]])
    low, high = bootstrap_means(values)
    again = bootstrap_means(values[:, ::-1])
    assert (low[0], high[0]) == (again[0][0], again[1][0])
    assert (low[0], high[0]) == pytest.approx((0.18, 0.86))  # this seed's draws, fixed by the seed
    assert 0.0 <= low[0] < values.mean() < high[0] <= 1.0
    same = bootstrap_means(np.array([[0.4, 0.4, 0.4]]))
    assert (same[0][0], same[1][0]) == (0.4, 0.4)
    with pytest.raises(ValueError):
        bootstrap_means(np.array([[0.4]]))


@settings(max_examples=60, deadline=None)
@given(st.lists(st.integers(0, 20).map(lambda k: k / 20), min_size=2, max_size=12))
def test_bootstrap_laws(rates: list[float]) -> None:
    (i,) = proportions([rates])
    assert i.method == "bootstrap" and i.low is not None and i.high is not None
    assert min(rates) - 1e-12 <= i.low <= i.high <= max(rates) + 1e-12
    assert 0 <= i.low and i.high <= 1 and i.estimate == pytest.approx(np.mean(rates))


def test_proportions_choose_wilson_on_pooled_counts_else_the_bootstrap() -> None:
    counts = [Count(18, 20), Count(15, 20), Count(20, 20)]
    w, b, one = proportions(
        [[0.9, 0.75, 1.0], [0.9, 0.75, 1.0], [0.2, 0.2, 0.2]], [counts, [*counts[:2], None],
         [None] * 3],
    )  # fmt: skip
    assert w.method == "wilson" and w.estimate == pytest.approx(53 / 60)
    assert (w.low, w.high) == (wilson(53, 60).low, wilson(53, 60).high) and w.n == 3
    assert b.method == "bootstrap" and b.estimate == pytest.approx(2.65 / 3)
    assert (one.low, one.high) == (0.2, 0.2)  # every run agrees: the bootstrap cannot see more
    (alone,) = proportions([[0.35]])
    assert alone.low is None and alone.high is None and alone.n == 1  # one run: n/a
    (counted,) = proportions([[0.0]], [[Count(0, 20)]])
    assert counted.high == pytest.approx(0.1611, abs=1e-4)
    with pytest.raises(ValueError):
        proportions([[1.5, 0.2]])
    with pytest.raises(ValueError):
        proportions([[0.5, 0.2]], [[None]])


def test_midranks() -> None:
    assert midranks(np.array([3.0, 1.0, 3.0, 2.0])).tolist() == [3.5, 1.0, 3.5, 2.0]


def test_signed_rank_by_hand() -> None:
    # five positive differences: only one of 2^5 sign patterns is as extreme each way
    assert signed_rank([1, 2, 3, 4, 5], [0] * 5).p_value == pytest.approx(2 / 32)
    # d = -1, 2, 3, 4, 5: T+ = 14; T+ >= 14 for 2 patterns ({} or {1} negative)
    t = signed_rank([-1, 2, 3, 4, 5], [0] * 5)
    assert (t.statistic, t.p_value, t.n, t.direction) == (14, pytest.approx(4 / 32), 5, 1)
    # ten seeds, the reference better on each: the smallest p a 10-seed comparison can give
    assert signed_rank([1.0] * 10, [0.5] * 10).p_value == pytest.approx(2 / 1024)
    # ties: |d| = 1, 1, 2 get ranks 1.5, 1.5, 3; all positive: 1 of 8 patterns each way
    assert signed_rank([1, 1, 2], [0, 0, 0]).p_value == pytest.approx(2 / 8)
    # zero differences are dropped (0.85 - 0.8 equals 0.35 - 0.3 after rounding)
    z = signed_rank([0.85, 0.35, 0.5], [0.8, 0.3, 0.5])
    assert z.n == 2 and z.p_value == pytest.approx(0.5)


def test_identical_samples_give_p_1() -> None:
    same = signed_rank([0.0, 1.0, 0.5], [0.0, 1.0, 0.5])
    assert (same.p_value, same.n, same.direction) == (1.0, 0, 0)
    assert mann_whitney([0.0, 0.0], [0.0, 0.0, 0.0]).p_value == 1.0
    with pytest.raises(ValueError):
        signed_rank([], [])
    with pytest.raises(ValueError):
        mann_whitney([1.0], [])


def test_mann_whitney_by_hand() -> None:
    # x below y: U = 0, one of C(4, 2) = 6 splits as low
    t = mann_whitney([1, 2], [3, 4])
    assert (t.statistic, t.p_value, t.direction, t.exact) == (0, pytest.approx(2 / 6), -1, True)
    # ties: 0 -> rank 1, the three 1s -> rank 3; x = {0, 1}: U = 1, half the splits as low
    assert mann_whitney([0, 1], [1, 1]).p_value == pytest.approx(1.0)


def test_mann_whitney_beyond_the_exact_limit_uses_the_normal_approximation() -> None:
    stats = pytest.importorskip("scipy.stats")
    rng = np.random.default_rng(0)
    x, y = rng.integers(0, 5, 60) / 4, rng.integers(1, 6, 70) / 5
    assert len(x) + len(y) > EXACT_LIMIT
    t = mann_whitney(list(x), list(y))
    ref = stats.mannwhitneyu(x, y, method="asymptotic", use_continuity=False)
    assert not t.exact and t.p_value == pytest.approx(ref.pvalue, abs=1e-12)


def test_rank_test_pairs_by_seed_when_the_seeds_match() -> None:
    paired = rank_test({0: 1.0, 1: 0.9, 2: 0.8}, {2: 0.1, 0: 0.2, 1: 0.3})
    assert paired.name == "signed-rank" and paired.p_value == pytest.approx(0.25)
    unpaired = rank_test({0: 1.0, 1: 0.9}, {0: 0.2, 1: 0.3, 2: 0.1})
    assert unpaired.name == "mann-whitney" and unpaired.direction == 1


def test_holm() -> None:
    # sorted 0.005, 0.01, 0.03, 0.04 -> 4x, 3x, 2x, 1x, then the running maximum
    assert holm([0.01, 0.04, 0.03, 0.005]) == pytest.approx([0.03, 0.06, 0.06, 0.02])
    assert holm([0.5, None, 0.9]) == [pytest.approx(1.0), None, pytest.approx(1.0)]
    assert holm([]) == []


grades = st.integers(0, 4).map(lambda k: k / 4)  # success rates with many ties


@settings(max_examples=80, deadline=None)
@given(st.lists(st.tuples(grades, grades), min_size=2, max_size=9))
def test_signed_rank_agrees_with_scipys_exact_permutation(pairs: list[tuple[float, float]]) -> None:
    stats = pytest.importorskip("scipy.stats")
    x, y = [a for a, _ in pairs], [b for _, b in pairs]
    ours = signed_rank(x, y)
    assert 0 < ours.p_value <= 1
    if ours.n < 2:
        return  # scipy's permutation test needs two non-zero differences
    ref = stats.wilcoxon(x, y, method=stats.PermutationMethod(n_resamples=np.inf))
    assert ours.p_value == pytest.approx(float(ref.pvalue), abs=1e-9)


@settings(max_examples=80, deadline=None)
@given(st.lists(grades, min_size=2, max_size=7), st.lists(grades, min_size=2, max_size=7))
def test_mann_whitney_agrees_with_scipys_exact_permutation(x: list[float], y: list[float]) -> None:
    stats = pytest.importorskip("scipy.stats")
    ours = mann_whitney(x, y)
    assert 0 < ours.p_value <= 1
    if len(set(x + y)) == 1:
        assert ours.p_value == 1.0
        return
    ref = stats.mannwhitneyu(x, y, method=stats.PermutationMethod(n_resamples=np.inf))
    assert ours.statistic == pytest.approx(float(ref.statistic))
    assert ours.p_value == pytest.approx(float(ref.pvalue), abs=1e-9)
