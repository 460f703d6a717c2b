from __future__ import annotations

import math
from fractions import Fraction

import pytest
from hypothesis import given
from hypothesis import strategies as st

from cdi_plan.domain import Domain, Operator
from cdi_plan.imagine.costs import (
    CostRule,
    CostRuleConfig,
    ReplanSchedule,
    scale_costs,
    update_costs,
)

THETA = Fraction(21, 20)
positive_costs = st.fractions(min_value=Fraction(1, 100), max_value=1000, max_denominator=100)
cost_maps = st.dictionaries(st.sampled_from("abcdef"), positive_costs, min_size=1)
returns = st.one_of(
    st.integers(min_value=-100, max_value=100),
    st.floats(min_value=-100, max_value=100, allow_nan=False),
)


def test_defaults_are_the_papers() -> None:
    config = CostRuleConfig()
    assert config.window == 5 and config.theta == Fraction(21, 20) and config.windows == "sliding"


def test_rule_by_hand() -> None:
    rule = CostRule()
    costs = {"reach": Fraction(10), "pick": Fraction(4), "other": Fraction(3)}
    plan = ["reach", "pick", "reach"]
    updates = [rule.end_episode(r, plan) for r in (1, 2, 3, 4, 5)]
    assert updates == [None] * 5  # first window: nothing to compare with
    up = rule.end_episode(6, plan)  # mean(2..6)=4 > mean(1..5)=3
    assert up is not None and up.improved and up.factor == 1 / THETA
    assert (up.mean, up.previous) == (4, 3)
    costs = up.apply(costs)
    assert costs == {"reach": Fraction(200, 21), "pick": Fraction(80, 21), "other": 3}
    down = rule.end_episode(1, plan)  # mean(3,4,5,6,1)=19/5 < 4
    assert down is not None and not down.improved and down.factor == THETA
    costs = down.apply(costs)
    assert costs == {"reach": 10, "pick": 4, "other": 3}
    flat = rule.end_episode(2, plan)  # mean(4,5,6,1,2)=18/5 < 19/5
    assert flat is not None and not flat.improved


def test_equal_mean_is_not_an_improvement() -> None:
    rule = CostRule(CostRuleConfig(window=2))
    for r in (1, 1):
        assert rule.end_episode(r, ["a"]) is None
    up = rule.end_episode(1, ["a"])
    assert up is not None and not up.improved


def test_disjoint_windows_update_every_window() -> None:
    rule = CostRule(CostRuleConfig(window=3, windows="disjoint"))
    results = [rule.end_episode(r, ["a"]) for r in (0, 0, 0, 1, 1, 1, 0, 0, 0)]
    assert [u is not None for u in results] == [False] * 5 + [True, False, False, True]
    assert results[5] is not None and results[5].improved
    assert results[8] is not None and not results[8].improved


@pytest.mark.parametrize(
    "kwargs", [{"window": 0}, {"theta": Fraction(1)}, {"theta": Fraction(1, 2)}, {"windows": "x"}]
)
def test_bad_config_is_rejected(kwargs: dict[str, object]) -> None:
    with pytest.raises(ValueError):
        CostRuleConfig(**kwargs)  # type: ignore[arg-type]


@given(cost_maps, st.lists(st.sampled_from("abcdefgh")), st.integers(min_value=0, max_value=30))
def test_k_divisions_then_k_multiplications_restore_costs_exactly(
    costs: dict[str, Fraction], plan: list[str], k: int
) -> None:
    current: dict[str, object] = dict(costs)
    for _ in range(k):
        current = update_costs(current, plan, True, THETA)  # type: ignore[arg-type]
    for _ in range(k):
        current = update_costs(current, plan, False, THETA)  # type: ignore[arg-type]
    assert current == costs


@given(cost_maps, st.lists(st.sampled_from("abcdefgh")), st.booleans())
def test_only_plan_operators_change_and_by_exactly_theta(
    costs: dict[str, Fraction], plan: list[str], improved: bool
) -> None:
    new = update_costs(costs, plan, improved, THETA)
    assert new.keys() == costs.keys()
    for name, cost in costs.items():
        if name in plan:
            assert new[name] == (cost / THETA if improved else cost * THETA)
            assert new[name] > 0
        else:
            assert new[name] == cost


@given(st.lists(returns, min_size=1, max_size=40), st.integers(min_value=1, max_value=6))
def test_rule_matches_a_direct_reading_of_the_paper(values: list[float], window: int) -> None:
    rule = CostRule(CostRuleConfig(window=window))
    exact = [Fraction(v) for v in values]
    for n, value in enumerate(values, 1):
        update = rule.end_episode(value, ["op"])
        if n <= window:
            assert update is None
            continue
        mean = sum(exact[n - window : n], Fraction(0)) / window
        previous = sum(exact[n - window - 1 : n - 1], Fraction(0)) / window
        assert update is not None
        assert (update.mean, update.previous, update.improved) == (mean, previous, mean > previous)
        assert update.factor == (1 / THETA if mean > previous else THETA)


def test_scale_costs_on_a_domain() -> None:
    domain = Domain("d", operators=(Operator("a", cost=3), Operator("b"), Operator("c", cost=2)))
    scaled = scale_costs(domain, ["a", "b"], THETA)
    assert [o.cost for o in scaled.operators] == [Fraction(63, 20), Fraction(21, 20), 2]
    with pytest.raises(ValueError):
        scale_costs(domain, ["a"], 0)


def test_schedule_defaults_are_powers_of_two() -> None:
    schedule = ReplanSchedule()
    assert schedule.episodes(70) == [0, 1, 2, 4, 8, 16, 32, 64]
    assert [e for e in range(70) if schedule.due(e)] == schedule.episodes(70)


@given(
    st.fractions(min_value=Fraction(11, 10), max_value=5, max_denominator=10),
    st.fractions(min_value=Fraction(1, 2), max_value=20, max_denominator=4),
    st.integers(min_value=1, max_value=3000),
)
def test_schedule_is_logarithmic_and_consistent(base: Fraction, scale: Fraction, n: int) -> None:
    schedule = ReplanSchedule(base=base, scale=scale)
    episodes = schedule.episodes(n)
    assert episodes == sorted(set(episodes)) and episodes[0] == 0
    assert all(schedule.due(e) == (e in episodes) for e in range(min(n, 400)))
    bound = math.log(max(n, 1) / float(scale), float(base)) + 2 if n >= scale else 2
    assert len(episodes) <= max(bound, 2)


def test_schedule_rejects_bad_parameters() -> None:
    with pytest.raises(ValueError):
        ReplanSchedule(base=Fraction(1))
    with pytest.raises(ValueError):
        ReplanSchedule(scale=Fraction(0))
