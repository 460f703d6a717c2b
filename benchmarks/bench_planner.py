"""Planner benchmarks: overhead over the bare ENHSP jar, cached re-plans, growing domains.

Run from the repository root::

    python benchmarks/bench_planner.py                 # both tables
    python benchmarks/bench_planner.py --repeat 3 --sizes 10,100,1000

Table 1 runs, side by side and interleaved on the same problems, (a) ``java -jar enhsp.jar`` on
the original files with up-enhsp's ``enhsp`` options, (b) the library call ``plan(domain,
problem)`` on in-memory values (no cache), (c) ``cdi-plan`` as a fresh process, (d) a cached
re-plan. Table 2 plans in an imaginary domain grown to N learned operators (variants of the
known ones: extra preconditions, varied costs, as learning from different contexts gives),
with and without pruning.
"""

from __future__ import annotations

import argparse
import json
import random
import statistics
import subprocess
import sys
import time
from collections.abc import Callable
from dataclasses import replace
from fractions import Fraction
from functools import partial
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from cdi_plan.domain import Domain  # noqa: E402
from cdi_plan.io.pddl_files import read_domain, read_problem  # noqa: E402
from cdi_plan.model import Atom  # noqa: E402
from cdi_plan.pddl_build import domain_to_text  # noqa: E402
from cdi_plan.planning.cache import PlanCache  # noqa: E402
from cdi_plan.planning.enhsp import ENHSP_SEARCH, find_jar, find_java  # noqa: E402
from cdi_plan.planning.planner import Planner, PlannerConfig, plan  # noqa: E402
from cdi_plan.problem import Problem  # noqa: E402
from cdi_plan.pruning import prune  # noqa: E402

FIX = ROOT / "tests" / "fixtures" / "domains"
PROBLEMS = [
    ("rooms-key", ROOT / "domains" / "rooms.pddl", ROOT / "problems" / "rooms-key.pddl"),
    ("pickplace", ROOT / "domains" / "pickplace.pddl", ROOT / "problems" / "pickplace.pddl"),
    ("blocksworld-p03", FIX / "blocksworld" / "domain.pddl", FIX / "blocksworld" / "p03.pddl"),
    ("depots-p01", FIX / "depots" / "domain.pddl", FIX / "depots" / "p01.pddl"),
    ("satellite-p02", FIX / "satellite" / "domain.pddl", FIX / "satellite" / "p02.pddl"),
]


def timed(fn: Callable[[], object]) -> float:
    start = time.perf_counter()
    fn()
    return time.perf_counter() - start


def raw_enhsp(domain_file: Path, problem_file: Path) -> None:
    cmd = [find_java(), "-jar", str(find_jar()), "-o", str(domain_file), "-f", str(problem_file)]
    out = subprocess.run([*cmd, "-npm", *ENHSP_SEARCH["enhsp"]], capture_output=True, text=True)
    if "Found Plan:" not in out.stdout:
        raise RuntimeError(f"ENHSP failed on {problem_file}")


def cli(domain_file: Path, problem_file: Path) -> float:
    """Run ``cdi-plan --json`` as a fresh process; return the engine's own seconds."""
    cmd = [sys.executable, "-m", "cdi_plan.cli.plan", str(domain_file), str(problem_file), "--json"]
    out = subprocess.run(cmd, capture_output=True, check=True, cwd=ROOT, text=True)
    return float(json.loads(out.stdout)["time"])


def timed_with_engine(fn: Callable[[], float]) -> tuple[float, float]:
    """Return the wall-clock seconds of ``fn`` and the engine seconds it reports."""
    start = time.perf_counter()
    engine = fn()
    return time.perf_counter() - start, engine


def library(domain: Domain, problem: Problem, jvm: tuple[str, ...] = ()) -> float:
    return plan(domain, problem, jvm_options=jvm).time


C1 = ("-XX:TieredStopAtLevel=1",)


def ms(seconds: float) -> str:
    return f"{seconds * 1000:9.1f}" if seconds >= 0.001 else f"{seconds * 1000:9.4f}"


def overhead_table(repeat: int) -> None:
    print(f"Table 1: median wall-clock ms over {repeat} interleaved runs (engine: enhsp)")
    print("  overhead: paired median of (run / raw-jar run next to it) - 1;")
    print("  own: wall-clock time outside the engine process (printing, files, checks, states)")
    print("  lib (C1): the library call with jvm_options=('-XX:TieredStopAtLevel=1',)")
    print("  min: the fastest of the runs (least disturbed by other load on the machine)")
    header = (
        "problem            raw jar   library  overhead   own ms   cdi-plan  overhead"
        "   own ms     cached   lib (C1)   raw min   lib min   cli min"
    )
    print(header)
    print("-" * len(header))
    lib_ratios, cli_ratios, lib_own, cli_own = [], [], [], []
    for name, dfile, pfile in PROBLEMS:
        domain = read_domain(dfile)
        problem = read_problem(pfile, domain)
        cached_planner = Planner(PlannerConfig("enhsp"), PlanCache())
        cached_planner.plan(domain, problem)
        raw, lib, proc, hit, own_l, own_c, c1 = [], [], [], [], [], [], []
        for _ in range(repeat):
            raw.append(timed(partial(raw_enhsp, dfile, pfile)))
            wall, engine = timed_with_engine(partial(library, domain, problem))
            lib.append(wall)
            own_l.append(wall - engine)
            wall, engine = timed_with_engine(partial(cli, dfile, pfile))
            proc.append(wall)
            own_c.append(wall - engine)
            hit.append(timed(partial(cached_planner.plan, domain, problem)))
            c1.append(timed(partial(library, domain, problem, C1)))
        r, lb, c, h, fast = (statistics.median(x) for x in (raw, lib, proc, hit, c1))
        lib_o = statistics.median(x / y - 1 for x, y in zip(lib, raw, strict=True))
        cli_o = statistics.median(x / y - 1 for x, y in zip(proc, raw, strict=True))
        lib_ratios.append(lib_o)
        cli_ratios.append(cli_o)
        lib_own.append(statistics.median(own_l))
        cli_own.append(statistics.median(own_c))
        print(
            f"{name:16s} {ms(r)} {ms(lb)} {100 * lib_o:+8.1f}% {ms(lib_own[-1])} {ms(c)}"
            f" {100 * cli_o:+8.1f}% {ms(cli_own[-1])} {ms(h)} {ms(fast)}"
            f" {ms(min(raw))} {ms(min(lib))} {ms(min(proc))}"
        )
    print(
        f"median overhead: library {100 * statistics.median(lib_ratios):+.1f}% "
        f"({1000 * statistics.median(lib_own):.1f} ms own), cdi-plan "
        f"{100 * statistics.median(cli_ratios):+.1f}% "
        f"({1000 * statistics.median(cli_own):.1f} ms own)"
    )


def grown_domain(base: Domain, n: int, seed: int = 0) -> Domain:
    """Return ``base`` plus ``n`` learned variants of its operators."""
    rng = random.Random(seed)
    preds = base.predicates
    ops = list(base.operators)
    for i in range(n):
        known = rng.choice(base.operators)
        extra: set[Atom] = set()
        wanted = rng.randint(1, 2)
        for _ in range(50):
            if len(extra) == wanted:
                break
            sig = rng.choice(preds)
            slots = [[v for v, t in known.parameters if t == want] for want in sig.types]
            if all(slots):
                atom = Atom(sig.name, tuple(rng.choice(slot) for slot in slots))
                if atom not in known.precondition:
                    extra.add(atom)
        cost = Fraction(1 if known.cost is None else known.cost)
        cost = cost * Fraction(rng.choice([7, 9, 10, 12, 15, 20]), 10)
        ops.append(
            replace(
                known,
                name=f"{known.name}-learned{i}",
                precondition=known.precondition | extra,
                cost=cost,
            )
        )
    return base.with_operators(ops)


def growth_table(sizes: list[int], repeat: int) -> None:
    base = read_domain(ROOT / "domains" / "rooms.pddl")
    problem: Problem = read_problem(ROOT / "problems" / "rooms-key.pddl", base)
    print()
    print(
        f"Table 2: rooms-key in an imaginary domain with N learned operators "
        f"(median of {repeat}; enhsp-opt, so costs matter)"
    )
    header = (
        "   N  operators  prune ms  print ms  plan ms (no pruning)  "
        "kept  plan ms (pruned)  cached ms  cached (equal) ms"
    )
    print(header)
    print("-" * len(header))
    for n in sizes:
        domain = grown_domain(base, n)
        prune_s = timed(partial(prune, domain.operators, keep_first=len(base.operators)))
        pruned = domain.with_operators(prune(domain.operators, keep_first=len(base.operators)))
        print_s = timed(partial(domain_to_text, domain))
        full, small = [], []
        for _ in range(repeat):
            full.append(timed(partial(plan, domain, problem, engine="enhsp-opt", timeout=300)))
            small.append(timed(partial(plan, pruned, problem, engine="enhsp-opt", timeout=300)))
        cache = PlanCache()
        planner = Planner(PlannerConfig("enhsp-opt", 300), cache)
        first = planner.plan(domain, problem)
        rebuilt = grown_domain(base, n)  # equal, not identical: the key is compared in full
        same = statistics.median(
            timed(partial(planner.plan, domain, problem)) for _ in range(20)
        )  # the same object again: what the RL loop does between changes
        hit = timed(partial(planner.plan, rebuilt, problem))
        assert first.found and planner.plan(rebuilt, problem).cached
        print(
            f"{n:4d} {len(domain.operators):10d} {ms(prune_s)} {ms(print_s)} "
            f"{ms(statistics.median(full)):>21s} {len(pruned.operators):5d} "
            f"{ms(statistics.median(small)):>17s} {ms(same)} {ms(hit):>17s}"
        )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--sizes", default="10,100,1000")
    parser.add_argument("--only", choices=["overhead", "growth"])
    args = parser.parse_args()
    if args.only != "growth":
        overhead_table(args.repeat)
    if args.only != "overhead":
        growth_table([int(s) for s in args.sizes.split(",")], max(1, args.repeat // 2))


if __name__ == "__main__":
    main()
