"""Planner benchmarks: overhead over the bare ENHSP jar, cached re-plans, growing domains.

Run from the repository root::

    python benchmarks/bench_planner.py                 # both tables
    python benchmarks/bench_planner.py --repeat 3 --sizes 10,100,1000

Table 1 runs, side by side and interleaved on the same problems (the order rotating from one
round to the next), (a) ``java -jar enhsp.jar`` on the original files with up-enhsp's ``enhsp``
options, (a') the same with the class-data archive cdi gives the JVM (``ClassArchive``), (b) the
library call ``plan(domain, problem)`` on in-memory values (no cache), (c) ``cdi-plan`` as a
fresh process, (d) a cached re-plan, (e) the library call with ``-XX:TieredStopAtLevel=1``.
Overheads are paired: the median over rounds of (run / the raw run of the same round) - 1,
in wall-clock time; CPU time (process and children) is printed beside it, being steadier on a
loaded machine. Table 2 plans in an imaginary domain grown to N learned operators (variants of the
known ones: extra preconditions, varied costs, as learning from different contexts gives),
with and without pruning.
"""

from __future__ import annotations

import argparse
import json
import random
import resource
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
from cdi_plan.imagine.pruning import prune  # noqa: E402
from cdi_plan.io.pddl_read import read_domain, read_problem  # noqa: E402
from cdi_plan.io.pddl_write import domain_to_text  # noqa: E402
from cdi_plan.model import Atom  # noqa: E402
from cdi_plan.planning.cache import PlanCache  # noqa: E402
from cdi_plan.planning.enhsp import ENHSP_SEARCH, find_jar, find_java  # noqa: E402
from cdi_plan.planning.enhsp_launch import ClassArchive  # noqa: E402
from cdi_plan.planning.planner import Planner, PlannerConfig, plan  # noqa: E402
from cdi_plan.problem import Problem  # noqa: E402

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


def raw_enhsp(domain_file: Path, problem_file: Path, jvm: tuple[str, ...] = ()) -> None:
    files = ["-o", str(domain_file), "-f", str(problem_file)]
    cmd = [find_java(), *jvm, "-jar", str(find_jar()), *files]
    out = subprocess.run([*cmd, "-npm", *ENHSP_SEARCH["enhsp"]], capture_output=True, text=True)
    if "Found Plan:" not in out.stdout:
        raise RuntimeError(f"ENHSP failed on {problem_file}")


def cli(domain_file: Path, problem_file: Path) -> float:
    """Run ``cdi-plan --json`` as a fresh process; return the engine's own seconds."""
    cmd = [sys.executable, "-m", "cdi_plan.cli.plan", str(domain_file), str(problem_file), "--json"]
    out = subprocess.run(cmd, capture_output=True, check=True, cwd=ROOT, text=True)
    return float(json.loads(out.stdout)["time"])


def library(domain: Domain, problem: Problem, jvm: tuple[str, ...] = ()) -> float:
    return plan(domain, problem, jvm_options=jvm).time


C1 = ("-XX:TieredStopAtLevel=1",)


def ms(seconds: float) -> str:
    return f"{seconds * 1000:9.1f}" if seconds >= 0.001 else f"{seconds * 1000:9.4f}"


def cpu_seconds() -> float:
    """Return the CPU seconds of this process and of its finished children so far."""
    usage = [resource.getrusage(who) for who in (resource.RUSAGE_SELF, resource.RUSAGE_CHILDREN)]
    return sum(u.ru_utime + u.ru_stime for u in usage)


def measured(fn: Callable[[], object]) -> tuple[float, float, object]:
    """Return the wall-clock and CPU seconds of ``fn`` and what it returned."""
    cpu, start = cpu_seconds(), time.perf_counter()
    out = fn()
    return time.perf_counter() - start, cpu_seconds() - cpu, out


def archive_options() -> tuple[str, ...]:
    """Return the class-archive options cdi gives the JVM, writing the archive if needed."""
    archive = ClassArchive.for_run((), 60.0)
    if archive is not None and archive.writing:  # no archive yet: one run writes it
        domain = read_domain(PROBLEMS[0][1])
        library(domain, read_problem(PROBLEMS[0][2], domain))
        archive = ClassArchive.for_run((), 60.0)
    return archive.options if archive is not None else ()


def paired(runs: list[float], raws: list[float]) -> float:
    """Return the median over rounds of (run / the raw run of the same round) - 1."""
    return statistics.median(x / y - 1 for x, y in zip(runs, raws, strict=True))


def pct(ratio: float) -> str:
    return f"{100 * ratio:+7.1f}%"


VARIANTS = ("raw", "raw+cds", "library", "cdi-plan", "cached", "lib C1")


def overhead_table(repeat: int) -> None:
    cds = archive_options()
    print(f"Table 1: median wall-clock ms over {repeat} interleaved rounds (engine: enhsp)")
    print("  raw: the bare jar, default JVM options; raw+cds: with cdi's class archive")
    print(f"    ({' '.join(cds) or 'none: no cache folder'})")
    print("  vs raw / vs raw+cds: paired median of (run / that raw run of the round) - 1")
    print("  own: wall-clock time outside the engine process (files, checks, states, printing;")
    print("    for cdi-plan also interpreter start, imports and parsing)")
    print("  cpu: median CPU ms (process + children); lib C1: -XX:TieredStopAtLevel=1")
    header = (
        "problem               raw  raw+cds  library  vs raw  vs cds      own cdi-plan  vs raw"
        "  vs cds      own   cached   lib C1 |cpu: raw  raw+cds  library cdi-plan"
    )
    print(header)
    print("-" * len(header))
    lib_r, lib_c, cli_r, cli_c, lib_own, cli_own = [], [], [], [], [], []
    for name, dfile, pfile in PROBLEMS:
        domain = read_domain(dfile)
        problem = read_problem(pfile, domain)
        cached_planner = Planner(PlannerConfig("enhsp"), PlanCache())
        cached_planner.plan(domain, problem)
        runs: dict[str, Callable[[], object]] = {
            "raw": partial(raw_enhsp, dfile, pfile),
            "raw+cds": partial(raw_enhsp, dfile, pfile, cds),
            "library": partial(library, domain, problem),
            "cdi-plan": partial(cli, dfile, pfile),
            "cached": partial(cached_planner.plan, domain, problem),
            "lib C1": partial(library, domain, problem, C1),
        }
        wall: dict[str, list[float]] = {k: [] for k in VARIANTS}
        cpu: dict[str, list[float]] = {k: [] for k in VARIANTS}
        own: dict[str, list[float]] = {"library": [], "cdi-plan": []}
        for i in range(repeat):
            for k in VARIANTS[i % len(VARIANTS) :] + VARIANTS[: i % len(VARIANTS)]:
                w, c, engine = measured(runs[k])
                wall[k].append(w)
                cpu[k].append(c)
                if k in own:
                    assert isinstance(engine, float)
                    own[k].append(w - engine)
        med = {k: statistics.median(v) for k, v in wall.items()}

        lib_r.append(paired(wall["library"], wall["raw"]))
        lib_c.append(paired(wall["library"], wall["raw+cds"]))
        cli_r.append(paired(wall["cdi-plan"], wall["raw"]))
        cli_c.append(paired(wall["cdi-plan"], wall["raw+cds"]))
        lib_own.append(statistics.median(own["library"]))
        cli_own.append(statistics.median(own["cdi-plan"]))
        c = {k: statistics.median(v) for k, v in cpu.items()}
        print(
            f"{name:16s}{ms(med['raw'])}{ms(med['raw+cds'])}{ms(med['library'])}"
            f"{pct(lib_r[-1])}{pct(lib_c[-1])}{ms(lib_own[-1])}{ms(med['cdi-plan'])}"
            f"{pct(cli_r[-1])}{pct(cli_c[-1])}{ms(cli_own[-1])}{ms(med['cached'])}"
            f"{ms(med['lib C1'])} |{ms(c['raw'])}{ms(c['raw+cds'])}{ms(c['library'])}"
            f"{ms(c['cdi-plan'])}"
        )
    print(
        f"median overhead vs raw (vs raw+cds): library {100 * statistics.median(lib_r):+.1f}%"
        f" ({100 * statistics.median(lib_c):+.1f}%, {1000 * statistics.median(lib_own):.1f} ms"
        f" own), cdi-plan {100 * statistics.median(cli_r):+.1f}%"
        f" ({100 * statistics.median(cli_c):+.1f}%, {1000 * statistics.median(cli_own):.1f} ms own)"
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
