"""T_adapt, SR_post and the 95% t-interval against hand-computed values; the summary table."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from cdi_rl.experiments.grid import experiment_from_dict
from cdi_rl.experiments.metrics import (
    mean_interval,
    sr_post,
    summarise,
    t_adapt,
    t_critical,
)
from cdi_rl.experiments.report import success_at, summary_markdown
from cdi_rl.experiments.runs import RunResult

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


def test_mean_interval_by_hand() -> None:
    # mean 2, s = 1, t(0.975, 2) = 4.3027: half-width 4.3027 / sqrt(3) = 2.48417
    i = mean_interval([1.0, 2.0, 3.0])
    assert i.mean == 2.0 and i.n == 3
    assert i.half_width == pytest.approx(2.484165, abs=1e-5)
    assert i.low == pytest.approx(2.0 - 2.484165, abs=1e-5)
    one = mean_interval([5.0])
    assert one.mean == 5.0 and one.half_width is None and one.low is None
    with pytest.raises(ValueError):
        mean_interval([])


def test_summarise_counts_censored_runs_as_the_budget() -> None:
    # T_adapt 6000, censored (-> 20000), 10000: mean 12000; deviations -6000, 8000, -2000,
    # s^2 = (36 + 64 + 4)e6 / 2 = 52e6, half-width 4.3027 * 7211.10 / sqrt(3) = 17913.57
    m = summarise([6000, None, 10000], [1.0, 0.2, 0.9], budget=20000)
    assert m.t_adapt.mean == 12000 and m.censored == 1 and not m.all_censored
    assert m.t_adapt.half_width == pytest.approx(17913.57, abs=0.01)
    # SR_post mean 0.7, deviations 0.3, -0.5, 0.2: s^2 = 0.38 / 2 = 0.19
    assert m.sr_post.mean == pytest.approx(0.7)
    assert m.sr_post.half_width == pytest.approx(4.3027 * math.sqrt(0.19 / 3), abs=1e-9)
    assert summarise([None], [0.0], budget=500).all_censored


def test_t_critical_matches_scipy() -> None:
    stats = pytest.importorskip("scipy.stats")
    for df in [*range(1, 40), 50, 100, 1000]:
        assert t_critical(df) == pytest.approx(stats.t.ppf(0.975, df), abs=2e-4)


def _result(exp_runs: list, method: str, seed: int, t: int | None, sr: float) -> RunResult:
    spec = next(s for s in exp_runs if s.method == method and s.seed == seed)
    rows = ({"step": 1000, "success_rate": sr},)
    return RunResult(spec, rows, t, sr, 1000, 1.0, Path("x"))


def test_summary_table_bolds_the_best_and_marks_censoring() -> None:
    exp = experiment_from_dict({
        "worlds": ["tabletop"], "novelties": ["locked", "hole"], "methods": ["bimodel", "sac"],
        "seeds": 2, "budget": 1000, "eval_every": 500,
    })  # fmt: skip
    runs = list(exp.runs)
    locked = [s for s in runs if s.novelty == "locked"]
    results = [
        _result(locked, "bimodel", 0, 400, 1.0),
        _result(locked, "bimodel", 1, 600, 0.9),
        _result(locked, "sac", 0, None, 0.0),
        _result(locked, "sac", 1, 500, 0.8),
    ]
    text = summary_markdown(exp, results)
    assert "4 of 8 runs finished" in text
    # bimodel: 500 ± 12.7062 * 100 = 1,271; sac: (1000 + 500) / 2 = 750, one censored
    assert "| bimodel | **500 ± 1,271** | - |" in text
    assert "| sac | ≥ 750 ± 3,177 (1 censored) | - |" in text
    assert "| bimodel | **0.95 ± 0.64** | - |" in text
    one = summary_markdown(exp, results[2:3])
    assert "| sac | **≥ 1,000** | - |" in one and "**0.00 ± n/a**" in one


def test_a_curve_counts_each_run_with_its_latest_evaluation() -> None:
    # a CDI run: first evaluation after the pokes (254), stopped at convergence (4,254)
    rows = [{"step": 254, "success_rate": 0.0}, {"step": 2254, "success_rate": 0.5},
            {"step": 4254, "success_rate": 1.0}]  # fmt: skip
    got = [success_at(rows, s) for s in (0, 253, 254, 2000, 2254, 4253, 4254, 40000)]
    assert got == [0.0, 0.0, 0.0, 0.0, 0.5, 0.5, 1.0, 1.0]


def test_a_curve_stops_at_the_budget() -> None:
    from cdi_rl.experiments.report import _curve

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
