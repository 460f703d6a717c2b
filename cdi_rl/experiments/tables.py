"""``summary.md``: per world, the ``T_adapt`` and ``SR_post`` tables and the tests, in Markdown.

Per world, methods x novelties:

- ``T_adapt``: the Kaplan-Meier median ``[95% interval]`` and "n adapted / N"; ``NR``: not
  reached within the budget (the median, or that end of its interval, lies beyond the budget).
  Bold: the lowest median reached in the novelty (none when no median is reached).
- ``SR_post``: the mean ``[95% interval]``, the interval Wilson's on pooled success counts or
  the percentile bootstrap over runs (marked ``W`` / ``B`` per cell when a table mixes them;
  ``n/a``: one run without a count). Bold: the highest mean of the novelty (ties all bold).
- The tests of the reference method against each other method of the novelty: the log-rank
  test on ``T_adapt`` and the rank test on ``SR_post``, each cell ``p [Holm-adjusted p]`` and
  the reference's direction; bold where the adjusted ``p < 0.05``.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

from cdi_rl.experiments.cells import comparisons, reference_method, summaries
from cdi_rl.experiments.grid import Experiment
from cdi_rl.experiments.intervals import BOOTSTRAP_RESAMPLES, BOOTSTRAP_SEED, Interval
from cdi_rl.experiments.metrics import Comparison, MethodSummary
from cdi_rl.experiments.runs import RunResult
from cdi_rl.experiments.significance import holm

__all__ = ["p_text", "sr_text", "steps_text", "summary_markdown", "t_text"]

ALPHA = 0.05
"""Adjusted p-values below this are bold."""


def steps_text(value: float | None) -> str:
    """Return a step count as ``12,000``, or ``NR`` (not reached) for ``None``."""
    return "NR" if value is None else f"{value:,.0f}"


def t_text(m: MethodSummary) -> str:
    """Return ``median [low, high] (adapted/N)`` of a cell's ``T_adapt``."""
    d = m.median
    return (f"{steps_text(d.value)} [{steps_text(d.low)}, {steps_text(d.high)}] "
            f"({m.adapted}/{m.n})")  # fmt: skip


def sr_text(i: Interval, mark: bool = False) -> str:
    """Return ``mean [low, high]`` of a cell's ``SR_post`` (``n/a`` for no interval)."""
    ends = "n/a" if i.low is None or i.high is None else f"{i.low:.2f}, {i.high:.2f}"
    tag = f" {i.method[0].upper()}" if mark and i.low is not None else ""
    return f"{i.estimate:.2f} [{ends}]{tag}"


def p_text(p: float) -> str:
    """Return a p-value with three decimals (``<0.001`` below, ``1`` for 1)."""
    return "1" if p >= 1 else ("<0.001" if p < 0.001 else f"{p:.3f}")


def summary_markdown(
    experiment: Experiment, results: Sequence[RunResult], reference: str | None = None
) -> str:
    """Return the Markdown summary (see the module docstring).

    :param reference: the method tested against the others (default: ``bimodel`` if the grid
        has it, else its first method).
    :raises InputError: ``reference`` is not one of the grid's methods.
    """
    e, ref = experiment, reference_method(experiment, reference)
    lines = [f"# {e.name}", "", _header(e, len(results), ref)]
    for world in e.worlds:
        table = summaries(e, results, world)
        tests = comparisons(e, results, world, ref)
        lines += _t_table(e, table, world)
        lines += _sr_table(e, table, world)
        if len(e.methods) > 1:
            lines += _tests_table(e, tests, world, ref)
    return "\n".join(lines) + "\n"


def _header(e: Experiment, finished: int, ref: str) -> str:
    return (
        f"{finished} of {len(e.runs)} runs finished. Budget {e.budget:,} steps, evaluation "
        f"every {e.eval_every:,} steps with {e.n_eval} deterministic episode(s); seeds "
        f"{', '.join(map(str, e.seeds))}. `T_adapt`: steps until the evaluation success rate "
        f"first reaches {e.threshold:g}, a run that never does within the budget censored at "
        "the budget; cells: the Kaplan-Meier median [95% Brookmeyer-Crowley interval, log-log] "
        "(runs adapted / runs), NR: not reached within the budget. `SR_post`: the last "
        "evaluation within the budget; cells: the mean [95% interval: Wilson on the pooled "
        "success counts (W) when every run has one, else the percentile bootstrap over runs "
        f"(B; {BOOTSTRAP_RESAMPLES:,} resamples, seed {BOOTSTRAP_SEED})]. "
        + (_tests_header(ref) if len(e.methods) > 1 else "")
        + 'Formulas: docs/experiments.md ("Statistics").'
    )


def _tests_header(ref: str) -> str:
    return (
        f"Tests: `{ref}` against each method: log-rank on `T_adapt`, exact Wilcoxon "
        "signed-rank on `SR_post` (paired by seed; Mann-Whitney, marked unpaired, when the "
        "seeds differ); two-sided p [Holm-adjusted over the novelty's methods], bold below "
        f"{ALPHA:g}. "
    )


def _grid(
    e: Experiment,
    title: str,
    rows: Sequence[str],
    cell: Callable[[str, str], str],
    first: str = "method",
) -> list[str]:
    """Return a Markdown table: one row per entry of ``rows``, one column per novelty."""
    lines = ["", f"## {title}", "", f"| {first} | " + " | ".join(e.novelties) + " |",
             "|---|" + "---:|" * len(e.novelties)]  # fmt: skip
    return lines + [f"| {r} | " + " | ".join(cell(r, n) for n in e.novelties) + " |" for r in rows]


def _t_table(e: Experiment, table: dict[tuple[str, str], MethodSummary], world: str) -> list[str]:
    best = {}
    for n in e.novelties:
        reached = [m.median.value for (nn, _), m in table.items() if nn == n and m.median.reached]
        best[n] = min((v for v in reached if v is not None), default=None)

    def cell(method: str, novelty: str) -> str:
        m = table.get((novelty, method))
        if m is None:
            return "-"
        top = best[novelty] is not None and m.median.value == best[novelty]
        return f"**{t_text(m)}**" if top else t_text(m)

    return _grid(e, f"{world}: T_adapt (steps, lower is better)", e.methods, cell)


def _sr_table(e: Experiment, table: dict[tuple[str, str], MethodSummary], world: str) -> list[str]:
    mixed = len({m.sr_post.method for m in table.values() if m.sr_post.low is not None}) > 1
    best = {n: max((m.sr_post.estimate for (nn, _), m in table.items() if nn == n), default=0.0)
            for n in e.novelties}  # fmt: skip

    def cell(method: str, novelty: str) -> str:
        m = table.get((novelty, method))
        if m is None:
            return "-"
        text = sr_text(m.sr_post, mixed)
        return f"**{text}**" if abs(m.sr_post.estimate - best[novelty]) < 1e-9 else text

    return _grid(e, f"{world}: SR_post (higher is better)", e.methods, cell)


def _tests_table(
    e: Experiment, tests: dict[tuple[str, str], Comparison], world: str, ref: str
) -> list[str]:
    adjusted: dict[tuple[str, str, str], float | None] = {}
    for n in e.novelties:
        keys = [k for k in tests if k[0] == n]
        for kind in ("logrank", "rank"):
            ps = holm([_test(tests[k], kind)[0] for k in keys])
            adjusted.update({(kind, *k): p for k, p in zip(keys, ps, strict=True)})
    others = [m for m in e.methods if m != ref]
    rows = [f"{m}: {label}" for m in others for label in ("T_adapt log-rank", "SR_post rank")]

    def cell(row: str, novelty: str) -> str:
        method, _, label = row.partition(": ")
        kind = "logrank" if label.startswith("T_adapt") else "rank"
        c = tests.get((novelty, method))
        if c is None:
            return "-"
        p, words = _test(c, kind)
        adj = adjusted[kind, novelty, method]
        text = f"{p_text(p)} [{p_text(adj if adj is not None else p)}]{words}"
        return f"**{text}**" if adj is not None and adj < ALPHA else text

    title = f"{world}: {ref} against each method (two-sided p [Holm])"
    return _grid(e, title, rows, cell, "method: test")


def _test(c: Comparison, kind: str) -> tuple[float, str]:
    """Return a test's p-value and the reference's direction in words."""
    if kind == "logrank":
        words = {1: " faster", -1: " slower", 0: ""}[c.logrank.direction]
        return c.logrank.p_value, words
    words = {1: " higher", -1: " lower", 0: ""}[c.rank.direction]
    unpaired = " (unpaired)" if c.rank.name == "mann-whitney" else ""
    return c.rank.p_value, words + unpaired
