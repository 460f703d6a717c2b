"""T_adapt, SR_post and their counts per run; a cell's statistics and tests; the summary table.

Every expected number is computed by hand in the comments (formulas: docs/experiments.md).
"""

from __future__ import annotations

from pathlib import Path

import pytest

from cdi_rl.experiments.grid import experiment_from_dict
from cdi_rl.experiments.intervals import Count
from cdi_rl.experiments.metrics import (
    RunMetrics,
    compare,
    count_at,
    sr_post,
    success_at,
    summarise,
    t_adapt,
)
from cdi_rl.experiments.runs import RunResult
from cdi_rl.experiments.tables import summary_markdown

CURVE = [
    {"step": 6000, "success_rate": 0.8},
    {"step": 2000, "success_rate": 0.0},
    {"step": 4000, "success_rate": 0.5},
    {"step": 8000, "success_rate": 0.7},
    {"step": 10000, "success_rate": 1.0},
]


def test_t_adapt_is_the_first_step_reaching_the_threshold_in_step_order() -> None:
    assert t_adapt(CURVE) == 6000  # 0.8 counts as reaching 80%
    assert t_adapt(CURVE, threshold=0.9) == 10000
    assert t_adapt([{"step": 2000, "success_rate": 0.75}]) is None  # censored
    assert t_adapt([]) is None
    # a CDI run ends at the first episode end past its budget and is evaluated there
    late = [{"step": 38000, "success_rate": 0.0}, {"step": 40015, "success_rate": 1.0}]
    assert t_adapt(late, budget=40000) is None
    assert t_adapt(late, budget=40015) == 40015 and t_adapt(late) == 40015
    assert sr_post(late, budget=40000) == 0.0 and sr_post(late) == 1.0


def test_sr_post_is_the_last_evaluation() -> None:
    assert sr_post(CURVE) == 1.0
    assert sr_post(CURVE[:4]) == 0.7  # step 8000 is the last one there
    assert sr_post([]) == 0.0


def test_count_at_reads_the_episodes_of_the_row_or_the_runs() -> None:
    held = [{"step": 2000, "success_rate": 0.35, "eval_episodes": 20},
            {"step": 4000, "success_rate": 0.85, "eval_episodes": 20}]  # fmt: skip
    assert count_at(held, 3999) == Count(7, 20) and count_at(held, 4000) == Count(17, 20)
    assert count_at(held, 1999) == Count(0, 20)  # before the first evaluation: 0 of 20
    one = [{"step": 2000, "success_rate": 1.0}]
    assert count_at(one, 2000, episodes=1) == Count(1, 1)
    assert count_at(one, 2000) is None  # episodes unknown: no count
    assert count_at([{"step": 2000, "success_rate": 0.5}], 2000, episodes=1) is None
    assert count_at([], 2000, episodes=1) is None


def test_counts_ignore_evaluations_past_the_budget() -> None:
    late = [{"step": 38000, "success_rate": 0.0}, {"step": 40015, "success_rate": 1.0}]
    assert count_at(late, 40000, episodes=1) == Count(0, 1)
    assert count_at(CURVE, 9000, episodes=1) is None  # 0.7 is not a count of 1 episode


def _m(seed: int, t: int | None, sr: float, budget: int = 1000) -> RunMetrics:
    return RunMetrics(seed, t, sr, budget, Count(round(sr), 1) if sr in (0.0, 1.0) else None)


def test_summarise_uses_kaplan_meier_not_the_budget_as_a_value() -> None:
    # two runs censored at 1000, one adapted at 100: the old mean counted (1000+1000+100)/3
    m = summarise([_m(0, None, 0.0), _m(1, 100, 1.0), _m(2, None, 0.0)])
    assert (m.n, m.adapted, m.censored, m.all_censored, m.budget) == (3, 1, 2, False, 1000)
    assert m.km.survival == pytest.approx((2 / 3, 2 / 3)) and m.median.value is None
    # SR_post: one success in three single-episode evaluations -> Wilson 1/3
    assert (m.sr_post.method, m.sr_post.estimate) == ("wilson", pytest.approx(1 / 3))
    assert m.sr_post.low == pytest.approx(0.0615, abs=1e-4)
    assert m.sr_post.high == pytest.approx(0.7923, abs=1e-4)
    every = summarise([_m(0, 400, 1.0), _m(1, 200, 1.0), _m(2, 300, 1.0), _m(3, 100, 1.0)])
    assert (every.median.value, every.median.high) == (200, 400)
    none = summarise([_m(0, None, 0.0)])
    assert none.all_censored and not none.median.reached
    assert summarise([_m(0, None, 0.5), _m(1, 10, 0.75)]).sr_post.method == "bootstrap"
    with pytest.raises(ValueError):
        summarise([])


def test_compare_pairs_seeds_and_tests_t_adapt_with_censoring() -> None:
    ref = [_m(0, 100, 1.0), _m(1, 200, 1.0), _m(2, 300, 1.0)]
    other = [_m(0, None, 0.0), _m(1, None, 0.0), _m(2, None, 0.0)]
    c = compare(ref, other)
    assert c.logrank.direction == 1 and c.logrank.observed == 3
    assert c.rank.name == "signed-rank" and c.rank.p_value == pytest.approx(0.25)
    unpaired = compare(ref, other[:2])
    assert unpaired.rank.name == "mann-whitney"
    same = compare(other, other)
    assert same.logrank.p_value == 1.0 and same.rank.p_value == 1.0
    with pytest.raises(ValueError):
        compare(ref, [])


def _result(exp_runs: list, method: str, seed: int, t: int | None, sr: float) -> RunResult:
    spec = next(s for s in exp_runs if s.method == method and s.seed == seed)
    rows = ({"step": 1000, "success_rate": sr},)
    return RunResult(spec, rows, t, sr, 1000, 1.0, Path("x"))


def test_summary_tables_by_hand() -> None:
    exp = experiment_from_dict({
        "worlds": ["tabletop"], "novelties": ["locked", "hole"], "methods": ["bimodel", "sac"],
        "seeds": 3, "budget": 1000, "eval_every": 500,
    })  # fmt: skip
    locked = [s for s in exp.runs if s.novelty == "locked"]
    results = [
        _result(locked, "bimodel", 0, 400, 1.0),
        _result(locked, "bimodel", 1, 600, 1.0),
        _result(locked, "bimodel", 2, None, 0.0),
        _result(locked, "sac", 0, None, 0.0),
        _result(locked, "sac", 1, 500, 1.0),
        _result(locked, "sac", 2, None, 0.0),
    ]
    text = summary_markdown(exp, results)
    assert "6 of 12 runs finished" in text
    # bimodel: S = 2/3 at 400, 1/3 at 600 -> median 600; the lower curve at 400 is
    # (2/3)^exp(1.96 sqrt(1/6) / ln 1.5) = 0.054, the upper one at 600 and after
    # (1/3)^exp(-1.96 sqrt(2/3) / ln 3) = 0.774 > 0.5. sac: S = 2/3 from 500 on: not reached.
    assert "| bimodel | **600 [400, NR] (2/3)** | - |" in text
    assert "| sac | NR [500, NR] (1/3) | - |" in text
    # one episode per evaluation: Wilson on 2/3 and 1/3
    assert "| bimodel | **0.67 [0.21, 0.94]** | - |" in text
    assert "| sac | 0.33 [0.06, 0.79] | - |" in text
    # log-rank: events at 400 (n 6, 3 bimodel's), 500 (5, 2), 600 (4, 2): O = 2, E = 1.4,
    # V = 0.25 + 0.24 + 0.25; Z = 0.6 / sqrt(0.74) = 0.697, p = 0.4855. SR_post by seed:
    # differences 1, 0, 0 -> one non-zero difference: p = 1.
    assert "| sac: T_adapt log-rank | 0.485 [0.485] faster | - |" in text
    assert "| sac: SR_post rank | 1 [1] higher | - |" in text
    one = summary_markdown(exp, results[3:4])
    assert "| sac | NR [NR, NR] (0/1) | - |" in one and "| sac | **0.00 [0.00, 0.79]** | - |" in one
    assert "| sac: T_adapt log-rank | - | - |" in one  # no bimodel run to compare with
    assert "sac against each method" in summary_markdown(exp, results, reference="sac")


def test_summary_without_counts_uses_the_bootstrap() -> None:
    exp = experiment_from_dict({
        "worlds": ["tabletop"], "novelties": ["locked"], "methods": ["bimodel"], "seeds": 2,
        "budget": 1000, "eval_every": 500, "n_eval": 3,
    })  # fmt: skip
    runs = list(exp.runs)
    one = summary_markdown(exp, [_result(runs, "bimodel", 0, None, 0.0)])
    assert "| bimodel | **0.00 [n/a]** |" in one and "against" not in one  # one method
    two = summary_markdown(exp, [_result(runs, "bimodel", 0, None, 0.0),
                                 _result(runs, "bimodel", 1, 1000, 1.0)])  # fmt: skip
    assert "| bimodel | **0.50 [0.00, 1.00]** |" in two


def test_a_curve_counts_each_run_with_its_latest_evaluation() -> None:
    # a CDI run: first evaluation after the pokes (254), stopped at convergence (4,254)
    rows = [{"step": 254, "success_rate": 0.0}, {"step": 2254, "success_rate": 0.5},
            {"step": 4254, "success_rate": 1.0}]  # fmt: skip
    got = [success_at(rows, s) for s in (0, 253, 254, 2000, 2254, 4253, 4254, 40000)]
    assert got == [0.0, 0.0, 0.0, 0.0, 0.5, 0.5, 1.0, 1.0]


def test_a_curve_stops_at_the_budget() -> None:
    from cdi_rl.experiments.plots import _curve

    exp = experiment_from_dict({
        "worlds": ["tabletop"], "novelties": ["locked"], "methods": ["bimodel"], "seeds": 1,
        "budget": 4000, "eval_every": 2000,
    })  # fmt: skip
    rows = ({"step": 2254, "success_rate": 0.0}, {"step": 4015, "success_rate": 1.0})
    run = RunResult(exp.runs[0], rows, None, 0.0, 4015, 1.0, Path("x"))

    class Axes:  # records what _curve draws
        def step(self, xs: list[int], ys: list[float], **_: object) -> tuple[object]:
            self.xs, self.ys = xs, ys
            return (object(),)

        def fill_between(self, *_: object, **__: object) -> None:
            pass

    ax = Axes()
    _curve(ax, [run], "bimodel", "C0", exp.budget)
    assert (ax.xs, ax.ys) == ([2254, 4000], [0.0, 0.0])  # the evaluation at 4,015 is past it
