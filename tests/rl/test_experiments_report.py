"""The report from run folders (no learning: the runs' result.json files are written here).

``cdi-experiment --report-only`` on a grid whose runs are finished: results.csv one row per run
with the success counts, summary.md's cells, km.csv's curve, the figures; ``--reference``; the
curves' bands.
"""

from __future__ import annotations

import csv
from pathlib import Path
from typing import Any

import pytest
from click.testing import CliRunner

from cdi_rl.cli.experiment import main
from cdi_rl.experiments.grid import Experiment, load_experiment
from cdi_rl.experiments.intervals import wilson
from cdi_rl.experiments.metrics import sr_post, t_adapt
from cdi_rl.experiments.plots import _curve, _km_curve
from cdi_rl.experiments.report import KM_FIELDS, RESULT_FIELDS
from cdi_rl.experiments.runs import RunResult, write_result

GRID = """\
name = "held"
worlds = ["tabletop"]
novelties = ["locked"]
methods = ["bimodel", "prm", "sac"]
seeds = 3
budget = 6000
eval_every = 2000
n_eval = 20
"""
# success rates at 2000, 4000, 6000 (and one evaluation past the budget) per method and seed
CURVES = {
    "bimodel": [(0.5, 0.85, 0.9, None), (0.8, 0.9, 1.0, None), (0.3, 0.6, 0.85, None)],
    "prm": [(0.2, 0.85, 0.8, None), (0.1, 0.4, 0.7, 0.9), (0.0, 0.2, 0.9, None)],
    "sac": [(0.0, 0.0, 0.05, None), (0.0, 0.1, 0.0, None), (0.0, 0.0, 0.0, 1.0)],
}


def _rows(rates: tuple[float | None, ...], episodes: int | None) -> list[dict[str, float]]:
    rows = []
    for step, rate in zip((2000, 4000, 6000, 6015), rates, strict=True):
        if rate is not None:
            row = {"step": step, "success_rate": rate}
            rows.append(row if episodes is None else {**row, "eval_episodes": episodes})
    return rows


def write_runs(exp: Experiment, root: Path, episodes: int | None = 20) -> None:
    """Write every run's result.json as a finished run would (held-out counts: 20 episodes)."""
    for spec in exp.runs:
        rows = _rows(CURVES[spec.method][spec.seed], episodes)
        out = spec.folder(root)
        out.mkdir(parents=True)
        t, sr = t_adapt(rows, spec.threshold, spec.budget), sr_post(rows, spec.budget)
        write_result(RunResult(spec, tuple(rows), t, sr, rows[-1]["step"], 1.0, out))


@pytest.fixture
def grid(tmp_path: Path) -> tuple[Path, Path]:
    toml = tmp_path / "held.toml"
    toml.write_text(GRID, encoding="utf-8")
    out = tmp_path / "out"
    write_runs(load_experiment(toml), out)
    return toml, out


def test_report_only_writes_every_statistic(grid: tuple[Path, Path]) -> None:
    toml, out = grid
    result = CliRunner().invoke(main, [str(toml), "--out", str(out), "--report-only"])
    assert result.exit_code == 0, result.output
    assert "9 of 9 runs finished" in result.stdout
    with (out / "results.csv").open(encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    assert tuple(rows[0]) == RESULT_FIELDS and len(rows) == 9
    prm1 = next(r for r in rows if (r["method"], r["seed"]) == ("prm", "1"))
    # prm/s1 reached 0.9 at 6,015 only, past the budget: censored, SR_post 0.7 = 14 of 20
    assert (prm1["t_adapt"], prm1["adapted"], prm1["sr_post"]) == ("", "0", "0.7")
    assert (prm1["sr_post_successes"], prm1["sr_post_episodes"]) == ("14", "20")
    summary = (out / "summary.md").read_text(encoding="utf-8")
    # bimodel adapted at 4000, 2000, 6000 -> S = 2/3, 1/3, 0: median 4000, the curves reach 0
    # at 6000; SR_post 18 + 20 + 17 of 60 -> Wilson 55/60
    w = wilson(55, 60)
    assert "| bimodel | **4,000 [2,000, 6,000] (3/3)** |" in summary
    assert f"| bimodel | **0.92 [{w.low:.2f}, {w.high:.2f}]** |" in summary
    # prm: 4000 (s0), 6000 (s2), s1 censored at 6000: S = 2/3, then 2/3 x 1/2 = 1/3
    assert "| prm | 6,000 [4,000, NR] (2/3) |" in summary
    assert "| sac | NR [NR, NR] (0/3) |" in summary and "| sac | 0.02 [" in summary
    assert "## tabletop: bimodel against each method" in summary
    assert "| sac: T_adapt log-rank | " in summary and " faster" in summary
    with (out / "km.csv").open(encoding="utf-8") as f:
        km = list(csv.DictReader(f))
    assert tuple(km[0]) == KM_FIELDS
    bimodel = [(r["step"], r["at_risk"], r["adapted"], r["not_adapted"])
               for r in km if r["method"] == "bimodel"]  # fmt: skip
    assert bimodel == [("2000", "3", "1", "0.666667"), ("4000", "2", "1", "0.333333"),
                       ("6000", "1", "1", "0")]  # fmt: skip
    sac = [r for r in km if r["method"] == "sac"]
    assert [(r["step"], r["censored"], r["not_adapted"]) for r in sac] == [("6000", "3", "1")]
    for name in ("curves.png", "km.png"):
        assert (out / name).read_bytes()[:4] == b"\x89PNG"


def test_the_reference_method_is_chosen_and_checked(grid: tuple[Path, Path]) -> None:
    toml, out = grid
    ok = CliRunner().invoke(main, [str(toml), "--out", str(out), "--report-only",
                                   "--reference", "prm"])  # fmt: skip
    assert ok.exit_code == 0, ok.output
    summary = (out / "summary.md").read_text(encoding="utf-8")
    assert "## tabletop: prm against each method" in summary and "| bimodel: SR_post" in summary
    bad = CliRunner().invoke(main, [str(toml), "--out", str(out), "--reference", "ppo"])
    assert bad.exit_code == 2
    assert "reference method 'ppo' is not one of the grid's methods: bimodel, prm, sac" in (
        bad.stderr
    )


def test_without_counts_the_sr_post_interval_is_the_bootstrap(tmp_path: Path) -> None:
    toml = tmp_path / "held.toml"
    toml.write_text(GRID, encoding="utf-8")
    write_runs(load_experiment(toml), tmp_path / "out", episodes=None)  # 20 repeats of one state
    result = CliRunner().invoke(main, [str(toml), "--out", str(tmp_path / "out"), "--report-only"])
    assert result.exit_code == 0, result.output
    summary = (tmp_path / "out" / "summary.md").read_text(encoding="utf-8")
    # the percentile bootstrap of 0.9, 1.0, 0.85 lies within them
    assert "| bimodel | **0.92 [0.85, 1.00]** |" in summary
    with (tmp_path / "out" / "results.csv").open(encoding="utf-8") as f:
        assert {r["sr_post_episodes"] for r in csv.DictReader(f)} == {""}


class Axes:
    """Records what a curve function draws."""

    def __init__(self) -> None:
        self.calls: dict[str, Any] = {}

    def step(self, xs: list[float], ys: list[float], **_: object) -> tuple[object]:
        self.calls["step"] = (xs, ys)
        return (object(),)

    def fill_between(
        self, xs: list[float], low: list[float], high: list[float], **_: object
    ) -> None:
        self.calls["band"] = (xs, low, high)

    def plot(self, xs: list[float], ys: list[float], *_: object, **__: object) -> None:
        self.calls["ticks"] = (xs, ys)


def _results(toml: Path, out: Path, method: str) -> list[RunResult]:
    from cdi_rl.experiments.runs import read_result

    exp = load_experiment(toml)
    found = [read_result(s, out) for s in exp.runs if s.method == method]
    return [r for r in found if r is not None]


def test_the_curve_band_is_wilson_on_pooled_counts(grid: tuple[Path, Path]) -> None:
    runs = _results(*grid, "bimodel")
    ax = Axes()
    _curve(ax, runs, "bimodel", "C0", 6000)
    xs, ys = ax.calls["step"]
    assert xs == [2000, 4000, 6000] and ys == pytest.approx([1.6 / 3, 2.35 / 3, 2.75 / 3])
    _, low, high = ax.calls["band"]
    w = wilson(32, 60)  # 10 + 16 + 6 successes of 60 at 2000
    assert (low[0], high[0]) == pytest.approx((w.low, w.high))
    assert all(0 <= lo <= y <= hi <= 1 for lo, y, hi in zip(low, ys, high, strict=True))


def test_the_curve_band_without_counts_stays_in_0_1(tmp_path: Path) -> None:
    toml = tmp_path / "held.toml"
    toml.write_text(GRID, encoding="utf-8")
    write_runs(load_experiment(toml), tmp_path / "out", episodes=None)
    ax = Axes()
    _curve(ax, _results(toml, tmp_path / "out", "sac"), "sac", "C0", 6000)
    xs, ys = ax.calls["step"]
    _, low, high = ax.calls["band"]
    assert xs == [2000, 4000, 6000] and ys == pytest.approx([0.0, 0.1 / 3, 0.05 / 3])
    assert (low[0], high[0]) == (0.0, 0.0) and 0 <= low[1] <= ys[1] <= high[1] <= 0.1


def test_the_km_curve_starts_at_1_and_marks_the_censored_runs(grid: tuple[Path, Path]) -> None:
    ax = Axes()
    _km_curve(ax, _results(*grid, "prm"), "prm", "C1", 6000)
    xs, ys = ax.calls["step"]
    # prm: adapted at 4000 (s0) and 6000 (s2); s1 censored at the 6000-step budget
    assert xs == [0, 4000, 6000, 6000] and ys == pytest.approx([1, 2 / 3, 1 / 3, 1 / 3])
    assert ax.calls["ticks"] == ([6000], [pytest.approx(1 / 3)])
    _, low, high = ax.calls["band"]
    assert low[0] == high[0] == 1.0 and all(lo <= hi for lo, hi in zip(low, high, strict=True))
