"""Time the plan → automaton → reward machine pipeline and compare translators.

Usage::

    python benchmarks/bench_automata.py [--lengths 1,2,3,5,10,20,50] [--flloat-max 3]

For each plan length ``n`` it builds a symbolic trace in which step ``t`` moves object ``t``
(adds ``(at o_t goal)``, deletes ``(at o_t start)``, increments ``(moved)``) while
``(gripper ok)`` stays true, and prints the median time of:

- ``chain``: ``plan_formula`` + ``chain_automaton`` (the exact translator);
- ``machine``: ``chain`` + ``RewardMachine.from_automaton`` (what CDI builds per re-plan);
- ``progression``: ``progression_automaton`` on the same formula (while it has ≤ 12 atoms);
- ``flloat``: ``flloat``'s ``to_automaton`` on the same formula (test-only; ``n ≤ --flloat-max``);
- ``step``: one ``RewardMachine.step`` on a symbolic state, label evaluation cached;
- ``crm``: ``RewardMachine.counterfactual`` on a batch of 256 labels.
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Callable
from fractions import Fraction

import numpy as np

from cdi_plan.model import Atom, FluentMap, State
from cdi_rl.automata import chain_automaton, progression_automaton
from cdi_rl.ltl import atomics, to_str
from cdi_rl.plan_ltl import plan_formula
from cdi_rl.reward_machine import RewardMachine


def plan_trace(n: int) -> list[State]:
    keep = Atom("gripper", ("ok",))
    states = []
    for t in range(n + 1):
        facts = {keep}
        for i in range(1, n + 1):
            facts.add(Atom("at", (f"o{i}", "goal" if i <= t else "start")))
        states.append(State(frozenset(facts), FluentMap({Atom("moved"): Fraction(t)})))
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


def us(seconds: float | None) -> str:
    if seconds is None:
        return "—"
    return f"{seconds * 1e6:,.1f} µs" if seconds < 1e-3 else f"{seconds * 1e3:,.2f} ms"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--lengths", default="1,2,3,5,10,20,50")
    parser.add_argument("--flloat-max", type=int, default=3)
    args = parser.parse_args()
    rng = np.random.default_rng(0)
    header = ["n", "states", "atoms", "chain", "machine", "progression", "flloat", "step", "crm"]
    print("| " + " | ".join(header) + " |")
    print("|" + "---|" * len(header))
    for n in (int(x) for x in args.lengths.split(",")):
        trace = plan_trace(n)
        plan = plan_formula(trace)
        formula = plan.formula
        chain = median_time(lambda: chain_automaton(plan_formula(trace).checkpoints,
                                                    plan.invariant))
        machine = median_time(lambda: RewardMachine.from_plan(trace))
        k = len(atomics(formula))
        prog = median_time(lambda: progression_automaton(formula), budget=1.0) if k <= 12 else None
        theirs = flloat_time(flloat_text(formula)) if n <= args.flloat_max else None
        rm = RewardMachine.from_plan(trace)
        row = [str(n), str(rm.n_states), str(k), us(chain), us(machine), us(prog), us(theirs),
               us(step_time(rm, trace[1:])), us(crm_time(rm, trace, rng))]
        print("| " + " | ".join(row) + " |", flush=True)


if __name__ == "__main__":
    main()
