"""Time the plan → automaton → reward machine pipeline and compare translators.

Usage::

    python benchmarks/bench_automata.py [--lengths 1,2,3,5,10,20,50] [--flloat-max 3]

For each plan length ``n`` it builds a symbolic trace in which step ``t`` moves object ``t``
(adds ``(at o_t goal)``, deletes ``(at o_t start)``, increments ``(moved)``) while
``(gripper ok)`` stays true, and prints the median time of:

- ``chain``: ``plan_formula`` + ``chain_automaton`` (the exact translator);
- ``machine``: ``chain`` + ``RewardMachine.from_automaton`` (what CDI builds per re-plan);
- ``progression``: ``progression_automaton`` on the same formula (while it has ≤ 12 atoms);
- ``flloat``: ``flloat``'s ``to_automaton`` on the same formula (test-only; ``n ≤ --flloat-max``:
  flloat's construction is exponential in the number of atoms, 5 minutes for n = 2 here);
- ``step``: one ``RewardMachine.step`` on a symbolic state, label evaluation cached;
- ``crm``: ``RewardMachine.counterfactual`` on a batch of 256 labels drawn from the plan's
  states (labels repeat, as in a replay buffer: per-label results are cached);
- ``crm cold``: the same on 256 random labels, none seen before, on a fresh machine.

A second table times the three translators on the smallest plan formulas (one atom per step).
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Callable, Iterable
from fractions import Fraction

import numpy as np

from cdi_plan.model import Atom, FluentMap, State
from cdi_rl.automata import chain_automaton, progression_automaton
from cdi_rl.ltl import Prop, atomics, to_str
from cdi_rl.ltl.plan import chain_formula, plan_formula
from cdi_rl.rm.machine import RewardMachine


def plan_trace(n: int) -> list[State]:
    """Return ``s_0 … s_n``; atoms are shared between states, as interned atoms are."""
    keep, moved = Atom("gripper", ("ok",)), Atom("moved")
    start = [Atom("at", (f"o{i}", "start")) for i in range(1, n + 1)]
    goal = [Atom("at", (f"o{i}", "goal")) for i in range(1, n + 1)]
    states = []
    for t in range(n + 1):
        facts = {keep, *goal[:t], *start[t:]}
        states.append(State(frozenset(facts), FluentMap({moved: Fraction(t)})))
    return states


def median_time(fn: Callable[[], object], budget: float = 0.3, repeats: int = 200) -> float:
    times: list[float] = []
    start = time.perf_counter()
    while len(times) < repeats and (time.perf_counter() - start < budget or len(times) < 3):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def flloat_time(text: str) -> float | None:
    try:
        from flloat.parser.ltlf import LTLfParser
    except ImportError:
        return None
    parser = LTLfParser()
    # flloat wants plain lowercase names: rename every atomic formula
    t0 = time.perf_counter()
    parser(text).to_automaton()
    return time.perf_counter() - t0


def flloat_text(formula) -> str:
    names = {to_str(a): f"p{i}" for i, a in enumerate(atomics(formula))}
    text = to_str(formula)
    for original in sorted(names, key=len, reverse=True):
        text = text.replace(original, names[original])
    return text


def step_time(rm: RewardMachine, trace: list[State]) -> float:
    for s in trace:  # warm the label and transition caches
        rm.step(0, s)
    loops = max(1, 20_000 // len(trace))
    t0 = time.perf_counter()
    for _ in range(loops):
        u = rm.initial
        for s in trace:
            u, _ = rm.step(u, s)
    return (time.perf_counter() - t0) / (loops * len(trace))


def crm_time(rm: RewardMachine, trace: list[State], rng: np.random.Generator) -> float:
    bits = np.stack([rm.labels.bits(s) for s in trace])
    batch = bits[rng.integers(0, len(trace), size=256)]
    rm.counterfactual(batch)  # warm the per-label columns
    return median_time(lambda: rm.counterfactual(batch))


def crm_cold_time(trace: list[State], rng: np.random.Generator) -> float:
    """Time one batch of 256 random labels on a fresh machine (no label seen before)."""
    times = []
    for _ in range(5):
        rm = RewardMachine.from_plan(trace)
        batch = rng.random((256, len(rm.atoms))) < 0.5
        t0 = time.perf_counter()
        rm.counterfactual(batch)
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def us(seconds: float | None) -> str:
    if seconds is None:
        return "—"
    return f"{seconds * 1e6:,.1f} µs" if seconds < 1e-3 else f"{seconds * 1e3:,.2f} ms"


PIPELINE_COLUMNS = "n states atoms chain machine progression flloat step crm".split()
PIPELINE_COLUMNS.append("crm cold")


def pipeline_row(n: int, flloat_max: int, rng: np.random.Generator) -> list[str]:
    trace = plan_trace(n)
    plan = plan_formula(trace)
    formula = plan.formula
    k = len(atomics(formula))
    chain = median_time(lambda: chain_automaton(plan_formula(trace).checkpoints, plan.invariant))
    machine = median_time(lambda: RewardMachine.from_plan(trace))
    prog = median_time(lambda: progression_automaton(formula), budget=1.0) if k <= 12 else None
    theirs = flloat_time(flloat_text(formula)) if n <= flloat_max else None
    rm = RewardMachine.from_plan(trace)
    return [
        str(n),
        str(rm.n_states),
        str(k),
        us(chain),
        us(machine),
        us(prog),
        us(theirs),
        us(step_time(rm, trace[1:])),
        us(crm_time(rm, trace, rng)),
        us(crm_cold_time(trace, rng)),
    ]


def translator_row(n: int, flloat_max: int) -> list[str]:
    """One atom per checkpoint, no invariant: the smallest plan formula of length ``n``."""
    checkpoints = [Prop(Atom(f"p{i}")) for i in range(n)]
    formula = chain_formula(checkpoints)
    chain = median_time(lambda: chain_automaton(checkpoints))
    prog = median_time(lambda: progression_automaton(formula), budget=1.0) if n <= 8 else None
    theirs = flloat_time(to_str(formula)) if n <= flloat_max else None
    return [str(n), us(chain), us(prog), us(theirs)]


def table(header: list[str], rows: Iterable[list[str]]) -> None:
    print("| " + " | ".join(header) + " |")
    print("|" + "---|" * len(header))
    for row in rows:
        print("| " + " | ".join(row) + " |", flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--lengths", default="1,2,3,5,10,20,50")
    parser.add_argument("--flloat-max", type=int, default=1, help="plan pipeline (4 atoms/step)")
    parser.add_argument("--translator-lengths", default="1,2,3,4,5,8,20,50")
    parser.add_argument("--flloat-max-small", type=int, default=4, help="one atom per step")
    args = parser.parse_args()
    rng = np.random.default_rng(0)
    lengths = [int(x) for x in args.lengths.split(",")]
    print("Plan → machine pipeline (3 literals per checkpoint, an invariant, a fluent):\n")
    table(PIPELINE_COLUMNS, (pipeline_row(n, args.flloat_max, rng) for n in lengths))
    print("\nTranslators on F(p0 & X F(p1 & … X F p_{n-1})):\n")
    small = [int(x) for x in args.translator_lengths.split(",")]
    table(
        ["n", "chain", "progression", "flloat"],
        (translator_row(n, args.flloat_max_small) for n in small),
    )


if __name__ == "__main__":
    main()
