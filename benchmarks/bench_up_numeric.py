"""Numeric operator learning, cdi vs N-SAM, on unified-planning's own numeric test domains.

unified-planning ships PDDL test domains (``unified_planning/test/pddl/``) with fixed problems and
no generator. They are read from the installed package at run time and written, with the edits
below, under ``--work``; nothing of them is copied into this repository. Only the plain numeric
ones with instantaneous actions are used (``DOMAINS``); ``EXCLUDED`` says why each other one is
out. Per domain, as ``bench_numeric.py`` does (its code is reused): ``cdi-walk`` transitions on
all the domain's problems, cdi and N-SAM learning from the same walk, syntactic precision/recall
and the solving ratio (ENHSP, validated in the true domain, which is solved too as a check).

Test problems, since there is no generator: each given problem as it is (in range), and scaled
copies where every number of a ``(= (f ...) c)`` literal of the problem (the initial values;
none of these goals has one) is multiplied by k (``--scales``, default 2 and 4). That moves the
initial values, maxima and requests outside the range the walks saw. ``--train-scales`` (default
1, the given problems) says which scaled copies the walks run on; they are tested too.

N-SAM reads its partial domain (types, predicates, functions, action signatures) from a copy
respelt for pddl-plus-parser (:func:`for_nsam`), which rejects three spellings of these files.

The one other edit: a numeric fluent without an initial value is set to 0, because ``cdi-walk``'s
simulator needs every numeric fluent defined. It applies to ``tpp_metric`` only, where
``(drive-cost ?p ?p)`` is undefined and never read (``drive`` requires ``(not (= ?to ?from))``).
Usage::

    python benchmarks/bench_up_numeric.py [--domains counters sailing tpp_metric]
        [--transitions 1000] [--train-scales 1] [--scales 2 4] [--timeout 60]
        [--probe /tmp/probe/bin/python] [--work /tmp/bench_up_numeric] [--seed 0] [--cdi-only]
        [--json FILE]
"""

from __future__ import annotations

import argparse
import datetime
import json
import re
import sys
import time
from decimal import Decimal
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_numeric import bench_problems, print_table, probe_problem

# domain folder -> its problem files, all used for the walks and, scaled, as tests
DOMAINS: dict[str, tuple[str, ...]] = {
    "counters": ("problem.pddl", "problem2.pddl"),
    "sailing": ("problem.pddl",),
    "tpp_metric": ("problem.pddl",),
}

EXCLUDED: dict[str, str] = {
    "depot": "classical STRIPS, no numeric fluents",
    "miconic": "classical ADL (quantified, implied preconditions), no numeric fluents",
    "safe_road": "classical, a forall/when conditional effect, no numeric fluents",
    "citycar": "numbers only as action costs (total-cost, a metric in unified-planning, not a "
    "state fluent), plus a forall/when conditional effect",
    "car_nl": "PDDL+ processes and an event; the simulator rejects it",
    "matchcellar": "durative actions",
    "parking_action_cost": "durative actions",
    "visit_precedence": "durative actions, disjunctive and universal preconditions",
    "robot_fastener": "durative actions, timed initial literals, duration inequalities",
    "htn-transport": "HTN (HDDL), not PDDL actions",
}

_DASH_TYPE = re.compile(r"(?<=\s)-(?=[A-Za-z])")
_TYPED_LIST = re.compile(r"((?:\?[^\s()]+\s+){2,})-\s*([^\s()]+)")
_EMPTY_PRECONDITION = re.compile(r":precondition\s*\(\s*\)", re.IGNORECASE)
_EQUALITY = re.compile(r"(\(\s*=\s*\([^()]*\)\s*)(-?\d+(?:\.\d+)?)(\s*\))")
_INIT = re.compile(r"\(\s*:init\b", re.IGNORECASE)


def up_root() -> Path:
    """Return the folder of unified-planning's PDDL test domains in the installed package."""
    import unified_planning

    return Path(unified_planning.__file__).parent / "test" / "pddl"


def scaled(text: str, k: int) -> str:
    """Return problem ``text`` with the number of every ``(= (f ...) c)`` literal times ``k``."""
    return _EQUALITY.sub(lambda m: f"{m[1]}{Decimal(m[2]) * k}{m[3]}", text)


def undefined_numeric(domain: Path, problem: Path) -> list[str]:
    """Return ``(f a ...)`` for each numeric fluent the problem leaves without initial value."""
    from cdi_plan.planning.up_reader import read_problem
    from cdi_plan.planning.walk import _atom, _fluent_exps

    prob = read_problem(domain, problem)
    explicit = prob.explicit_initial_values
    return [
        str(_atom(fluent.name, exp.args))
        for fluent in prob.fluents
        if not fluent.type.is_bool_type()
        for exp in _fluent_exps(prob, fluent)
        if exp not in explicit
    ]


def defined(text: str, missing: list[str]) -> str:
    """Return problem ``text`` with ``(= f 0)`` added to ``:init`` for each of ``missing``."""
    if not missing:
        return text
    zeros = "".join(f"\n    (= {f} 0)" for f in missing)
    m = _INIT.search(text)
    if m is None:
        raise RuntimeError("no :init in the problem")
    return text[: m.end()] + zeros + text[m.end() :]


def for_nsam(text: str) -> str:
    """Return domain ``text`` spelt so that pddl-plus-parser reads it; the meaning is the same.

    ``?b -boat`` becomes ``?b - boat``, ``?p1 ?p2 - place`` becomes ``?p1 - place ?p2 - place``
    and ``:precondition ()`` becomes ``:precondition (and)``.
    """
    text = _DASH_TYPE.sub("- ", text)
    text = _TYPED_LIST.sub(lambda m: "".join(f"{v} - {m[2]} " for v in m[1].split()), text)
    return _EMPTY_PRECONDITION.sub(":precondition (and)", text)


def prepare(
    name: str, work: Path, train_scales: list[int], scales: list[int]
) -> tuple[list[Path], list[Path], int]:
    """Write domain.pddl, domain.nsam.pddl, p_*_xK.pddl (walks) and t_*_xK.pddl (tests).

    Return the training problems, the test problems and how many fluents were set to 0.
    """
    src = up_root() / name
    work.mkdir(parents=True, exist_ok=True)
    domain = work / "domain.pddl"
    text = (src / "domain.pddl").read_text(encoding="utf-8")
    domain.write_text(text, encoding="utf-8")
    (work / "domain.nsam.pddl").write_text(for_nsam(text), encoding="utf-8")
    train, tests, zeros = [], [], 0
    for file in DOMAINS[name]:
        missing = undefined_numeric(domain, src / file)
        zeros += len(missing)
        text = defined((src / file).read_text(encoding="utf-8"), missing)
        stem = Path(file).stem
        for k in train_scales:
            train.append(work / f"p_{stem}_x{k}.pddl")
            train[-1].write_text(scaled(text, k), encoding="utf-8")
        for k in dict.fromkeys([*train_scales, *scales]):
            tests.append(work / f"t_{stem}_x{k}.pddl")
            tests[-1].write_text(scaled(text, k), encoding="utf-8")
    return train, tests, zeros


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    ap.add_argument("--domains", nargs="+", default=list(DOMAINS), choices=list(DOMAINS))
    ap.add_argument("--transitions", type=int, default=1000)
    ap.add_argument("--train-scales", nargs="+", type=int, default=[1], help="Walk these.")
    ap.add_argument("--scales", nargs="*", type=int, default=[2, 4], help="Test these too.")
    ap.add_argument("--timeout", type=float, default=60.0)
    ap.add_argument("--probe", default="/tmp/probe/bin/python", help="Python of the N-SAM venv.")
    ap.add_argument("--work", default="/tmp/bench_up_numeric")
    ap.add_argument("--json", help="Also write the raw results here.")
    ap.add_argument("--seed", type=int, default=0, help="Seed of the random walks (cdi-walk).")
    ap.add_argument("--cdi-only", action="store_true", help="Skip N-SAM and the true domain.")
    args = ap.parse_args()
    problem = None if args.cdi_only else probe_problem(args.probe)
    if problem:
        print(problem)
        return 2
    print(
        f"# {datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M} UTC, unified-planning "
        f"test domains from {up_root()}, {args.transitions} transitions, walks on scales "
        f"{args.train_scales}, tests on {list(dict.fromkeys([*args.train_scales, *args.scales]))}"
        f", timeout {args.timeout:g} s, walk seed "
        f"{args.seed}"
    )
    for name, why in EXCLUDED.items():
        print(f"- {name}: excluded: {why}")
    rows = []
    for name in args.domains:
        t = time.perf_counter()
        work = Path(args.work) / name
        train, tests, zeros = prepare(name, work, args.train_scales, args.scales)
        if zeros:
            print(f"- {name}: {zeros} undefined numeric fluent(s) set to 0")
        rows.append(bench_problems(args, name, work, train, tests, work / "domain.nsam.pddl"))
        rows[-1]["tests"] = [t.name for t in tests]
        print(f"{name}: done in {time.perf_counter() - t:.0f} s", file=sys.stderr, flush=True)
        if args.json:
            Path(args.json).write_text(json.dumps(rows, indent=2, default=str))
    print_table(rows)
    print()
    print("Per test problem (true / cdi / N-SAM):")
    for row in rows:
        print(f"- {row['domain']}: " + "; ".join(_per_test(row)))
    return 0


def _per_test(row: dict[str, Any]) -> list[str]:
    who = [w for w in ("true", "cdi", "nsam") if "solving" in row.get(w, {})]
    out = []
    for i, test in enumerate(row["tests"]):
        out.append(f"{test}: " + " / ".join(row[w]["solving"][i][0] for w in who))
    return out


if __name__ == "__main__":
    sys.exit(main())
