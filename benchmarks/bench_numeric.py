"""Numeric operator learning, cdi vs N-SAM, on the same random-walk transitions.

For each domain: generate small training problems and larger, out-of-range test problems with
pypddl-datasets' generators (GPL: run in the N-SAM environment, never imported here), walk
transitions on the training problems with ``cdi-walk``, learn with ``cdi-learn-ops`` and with
N-SAM (``benchmarks/nsam_runner.py`` in the N-SAM environment), then print side by side: learning
CPU time, per-operator status, syntactic numeric precision/recall (``cdi_plan.evaluate``) and the
solving ratio on the test problems (``cdi_plan.planning.solving``, ENHSP). The true domain is
solved too, as a check that the test problems are within the planner's reach. Usage::

    python benchmarks/bench_numeric.py [--domains counters zenotravel] [--transitions 1000]
        [--tests 8] [--timeout 60] [--probe /tmp/probe/bin/python] [--work /tmp/bench_numeric]
        [--seed 0] [--cdi-only]

``--seed`` is the random walk's seed (``cdi-walk --seed``); ``--cdi-only`` skips N-SAM and the
true domain's check (for sweeps over seeds).

Without the N-SAM environment (``--probe``) the benchmark stops and says what is missing:
the generators live there too.
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent
GEN = "pypddl_datasets.generators.numeric.ipc"

# (train parameters, test parameters): tests are larger than anything in training.
DOMAINS: dict[str, tuple[list[dict[str, Any]], list[dict[str, Any]]]] = {
    "counters": (
        [{"num_counters": n, "init": "random", "seed": i} for i, n in enumerate([3, 4, 5])],
        [
            {"num_counters": n, "init": ["zero", "reverse", "random"][i % 3], "seed": 100 + i}
            for i, n in enumerate([6, 7, 8, 8, 9, 10, 11, 12])
        ],
    ),
    "farmland": (
        [
            {"num_farms": f, "num_units": u, "seed": i}
            for i, (f, u) in enumerate([(2, 4), (4, 5), (4, 6)])
        ],
        [
            {"num_farms": f, "num_units": u, "seed": 100 + i}
            for i, (f, u) in enumerate(
                [(4, 10), (4, 12), (6, 14), (6, 20), (8, 16), (8, 18), (8, 24), (10, 30)]
            )
        ],
    ),
    "zenotravel": (
        [
            {"num_cities": c, "num_planes": p, "num_people": q, "seed": i}
            for i, (c, p, q) in enumerate([(3, 1, 2), (3, 2, 3), (4, 2, 3)])
        ],
        [
            {"num_cities": c, "num_planes": p, "num_people": q, "seed": 100 + i}
            for i, (c, p, q) in enumerate(
                # larger ones (up to 8 cities, 5 planes, 10 people) cost ENHSP minutes here
                [
                    (4, 2, 4),
                    (4, 2, 5),
                    (5, 2, 4),
                    (5, 2, 5),
                    (5, 3, 5),
                    (5, 3, 6),
                    (6, 2, 5),
                    (6, 3, 6),
                ]
            )
        ],
    ),
    "sailing": (
        [
            # people within reach of 50-step walks: with max_distance 30 the walks of the
            # first run saved one person (d = -22) only, too little to identify the relation
            {"num_boats": b, "num_people": p, "seed": i, "max_distance": 10}
            for i, (b, p) in enumerate([(1, 2), (1, 3), (2, 3), (2, 4)])
        ],
        [
            {"num_boats": b, "num_people": p, "seed": 100 + i, "max_distance": 100}
            for i, (b, p) in enumerate(
                [(1, 2), (2, 3), (2, 4), (3, 4), (3, 5), (2, 6), (4, 6), (4, 8)]
            )
        ],
    ),
}

_GENERATE = """
import importlib, json, shutil, sys
from pathlib import Path
spec = json.loads(sys.argv[1])
gen = importlib.import_module(spec["module"] + ".generator")
root = Path(gen.__file__).parent
out = Path(spec["out"])
shutil.copy(root / "domain.pddl", out / "domain.pddl")
for name, params in spec["problems"].items():
    (out / (name + ".pddl")).write_text(gen.make_problem(**params))
"""


def _run(cmd: list[str], **kw: Any) -> subprocess.CompletedProcess[str]:
    return subprocess.run(cmd, capture_output=True, text=True, check=False, **kw)


def _cdi(command: str) -> list[str]:
    """Return the argv prefix of a cdi command, run with this interpreter and this ``cdi_plan``.

    Same as the console scripts ``cdi-walk`` / ``cdi-learn-ops``, but the code is the one this
    process imports (so a ``PYTHONPATH`` export of a commit is benchmarked as a whole).
    """
    module = {"cdi-walk": "walk", "cdi-learn-ops": "learn_ops"}[command]
    return [sys.executable, "-c", f"from cdi_plan.cli.{module} import main; main()"]


def generate(probe: str, domain: str, out: Path, tests: int) -> tuple[list[Path], list[Path]]:
    """Write domain.pddl, p*.pddl (train) and t*.pddl (test) under ``out``."""
    train, test = DOMAINS[domain]
    problems = {f"p{i}": p for i, p in enumerate(train)}
    problems |= {f"t{i}": p for i, p in enumerate(test[:tests])}
    out.mkdir(parents=True, exist_ok=True)
    spec = {"module": f"{GEN}.{domain}", "out": str(out), "problems": problems}
    r = _run([probe, "-c", _GENERATE, json.dumps(spec)])
    if r.returncode:
        raise RuntimeError(f"generator for {domain} failed: {r.stderr.strip()[-300:]}")
    return sorted(out.glob("p*.pddl")), sorted(out.glob("t*.pddl"))


def walk(domain: Path, train: list[Path], n: int, out: Path, seed: int = 0) -> None:
    """Write ``n`` random-walk transitions over the training problems with ``cdi-walk``."""
    more = [a for p in train[1:] for a in ("--problem", str(p))]
    cmd = [*_cdi("cdi-walk"), str(domain), str(train[0]), *more, "-n", str(n), "-o", str(out)]
    cmd += ["--seed", str(seed)]
    r = _run(cmd)
    if r.returncode:
        raise RuntimeError(f"cdi-walk failed: {r.stderr.strip()[-300:]}")


def learn_cdi(transitions: Path, out: Path) -> dict[str, Any]:
    """Learn with ``cdi-learn-ops``; CPU seconds of the learning itself measured in-process."""
    from cdi_plan.io.pddl_names import NameMap
    from cdi_plan.io.pddl_write import domain_to_text
    from cdi_plan.io.transitions import iter_records
    from cdi_plan.learn import LearnerConfig, OperatorLearner

    lines = transitions.read_text(encoding="utf-8").splitlines()
    start = time.process_time()
    learner = OperatorLearner(LearnerConfig())
    for record in iter_records(lines, str(transitions)):
        learner.declare_objects(record.objects)
        learner.add(record.transition)
    domain_to_text(learner.domain(), NameMap())
    cpu = time.process_time() - start
    report = out.with_suffix(".report.json")
    wall = time.perf_counter()
    r = _run([*_cdi("cdi-learn-ops"), str(transitions), "-o", str(out), "--report", str(report)])
    wall = time.perf_counter() - wall
    if r.returncode:
        return {"error": r.stderr.strip()[-300:], "cpu": cpu}
    status = {}
    for op in json.loads(report.read_text())["operators"]:
        notes = [*op["unexplained"], *op.get("numeric_notes", [])]
        status[op["name"]] = "OK" if not notes else "; ".join(map(str, notes))
    return {"cpu": cpu, "cli_wall": wall, "status": status}


def learn_nsam(probe: str, domain: Path, transitions: Path, out: Path) -> dict[str, Any]:
    """Learn with N-SAM in its own environment; returns its JSON line."""
    r = _run([probe, str(HERE / "nsam_runner.py"), str(domain), str(transitions), str(out)])
    try:
        return dict(json.loads(r.stdout.strip().splitlines()[-1]))
    except (IndexError, json.JSONDecodeError):
        return {"error": (r.stderr.strip() or "no output")[-300:]}


def score(
    learned: Path, true: Path, tests: list[Path], timeout: float, solve: bool = True
) -> dict[str, Any]:
    """Syntactic scores and (with ``solve``) the solving check of one learned domain."""
    from cdi_plan.evaluate import evaluate_files
    from cdi_plan.exceptions import InputError
    from cdi_plan.planning.solving import solve_check

    out: dict[str, Any] = {}
    try:
        rep = evaluate_files(learned, true)
        out["syntax"] = {
            c or "all": (rep.macro_precision(c), rep.macro_recall(c))
            for c in ("num_pre", "num_eff", None)
        }
    except InputError as e:
        out["syntax_error"] = str(e)
    if not solve:
        return out
    solving = solve_check(learned, true, tests, timeout=timeout)
    out["solving"] = [(r.status, round(r.seconds, 1), r.message[:120]) for r in solving.results]
    return out


def _fmt_pr(res: dict[str, Any], category: str | None) -> str:
    if "syntax" not in res:
        return "unparsable"
    table = res["syntax"]
    key = category or "all"
    p, r = table[key] if key in table else table["null"]  # "null": JSON of an older run
    return f"{p:.2f}/{r:.2f}"


def _fmt_solving(res: dict[str, Any]) -> str:
    statuses = [s for s, _, _ in res["solving"]]
    counts = {k: statuses.count(k) for k in ("valid", "invalid", "unsolvable", "timeout", "error")}
    rest = ", ".join(f"{v} {k}" for k, v in counts.items() if v and k != "valid")
    return f"{counts['valid']}/{len(statuses)}" + (f" ({rest})" if rest else "")


def bench_domain(args: argparse.Namespace, domain: str) -> dict[str, Any]:
    work = Path(args.work) / domain
    train, tests = generate(args.probe, domain, work, args.tests)
    return bench_problems(args, domain, work, train, tests)


def bench_problems(
    args: argparse.Namespace,
    domain: str,
    work: Path,
    train: list[Path],
    tests: list[Path],
    nsam_domain: Path | None = None,
) -> dict[str, Any]:
    """Walk ``train``, learn with cdi (and N-SAM), score on ``tests``; ``work/domain.pddl`` is true.

    ``args`` gives ``transitions``, ``seed``, ``timeout``, ``probe`` and ``cdi_only``;
    ``nsam_domain`` is the file N-SAM reads its partial domain from (default the true domain).
    """
    true = work / "domain.pddl"
    jsonl = work / "walk.jsonl"
    walk(true, train, args.transitions, jsonl, args.seed)
    row: dict[str, Any] = {"domain": domain, "transitions": args.transitions, "seed": args.seed}
    row["cdi"] = learn_cdi(jsonl, work / "cdi.pddl")
    learners = ["cdi"]
    if not args.cdi_only:
        row["true"] = {"solving": score(true, true, tests, args.timeout)["solving"]}
        row["nsam"] = learn_nsam(args.probe, nsam_domain or true, jsonl, work / "nsam.pddl")
        learners.append("nsam")
    for who in learners:
        path = work / f"{who}.pddl"
        if "error" not in row[who] and path.exists():
            row[who] |= score(path, true, tests, args.timeout)
    return row


def _status(res: dict[str, Any]) -> str:
    if "error" in res:
        return "failed: " + res["error"][:60]
    return ", ".join(f"{k} {v}" for k, v in res["status"].items())


def print_table(rows: list[dict[str, Any]]) -> None:
    print("| domain | learner | CPU s | num pre P/R | num eff P/R | all P/R | solving ratio |")
    print("|---|---|---:|---|---|---|---|")
    for row in rows:
        if "true" in row:
            slowest = max((t for _, t, _ in row["true"]["solving"]), default=0)
            true = f"{_fmt_solving(row['true'])}, slowest {slowest:.0f} s"
            print(f"| {row['domain']} | true domain | - | - | - | - | {true} |")
        for who, label in (("cdi", "cdi"), ("nsam", "N-SAM")):
            if who not in row:
                continue
            res = row[who]
            if "error" in res or "solving" not in res:
                why = res.get("error", "")[:80]
                print(f"| {row['domain']} | {label} | - | - | - | - | failed: {why} |")
                continue
            print(
                f"| {row['domain']} | {label} | {res['cpu']:.2f} | {_fmt_pr(res, 'num_pre')} "
                f"| {_fmt_pr(res, 'num_eff')} | {_fmt_pr(res, None)} | {_fmt_solving(res)} |"
            )
    print()
    print(
        "Per-operator status (cdi: effects explained by the learned model; N-SAM: its own status):"
    )
    for row in rows:
        nsam = f"; N-SAM: {_status(row['nsam'])}" if "nsam" in row else ""
        print(f"- {row['domain']}: cdi: {_status(row['cdi'])}{nsam}")


def time_zenotravel(args: argparse.Namespace) -> None:
    work = Path(args.work) / "zenotravel"
    if not (work / "domain.pddl").exists():
        return
    jsonl = work / "walk2k.jsonl"
    walk(work / "domain.pddl", sorted(work.glob("p*.pddl")), 2000, jsonl, args.seed)
    cdi = learn_cdi(jsonl, work / "cdi2k.pddl")
    nsam = learn_nsam(args.probe, work / "domain.pddl", jsonl, work / "nsam2k.pddl")
    print()
    print("Learning 2,000 zenotravel transitions (process CPU seconds):")
    wall = cdi.get("cli_wall", 0)
    print(
        f"- cdi: {cdi['cpu']:.2f} s for JSONL parsing + learning + PDDL text, in-process "
        f"(cdi-learn-ops end to end: {wall:.2f} s wall)"
    )
    if "error" in nsam:
        print(f"- N-SAM: failed: {nsam['error']}")
    else:
        print(
            f"- N-SAM: {nsam['cpu']:.2f} s for learn_action_model only, conversion excluded "
            f"({nsam['seconds']:.2f} s wall)"
        )


def probe_problem(probe: str) -> str | None:
    """Return what is wrong with the N-SAM environment ``probe``, or None when it is usable."""
    if not os.access(probe, os.X_OK):
        return (
            f"{probe}: no such Python; create the N-SAM environment first: python -m venv "
            "/tmp/probe && /tmp/probe/bin/pip install n-sam pddl-plus-parser pypddl-datasets"
        )
    missing = _run([probe, "-c", "import sam_learning, pddl_plus_parser, pypddl_datasets"])
    if missing.returncode:
        return f"{probe}: missing package: {missing.stderr.strip().splitlines()[-1]}"
    return None


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    ap.add_argument("--domains", nargs="+", default=list(DOMAINS), choices=list(DOMAINS))
    ap.add_argument("--transitions", type=int, default=1000)
    ap.add_argument("--tests", type=int, default=8)
    ap.add_argument("--timeout", type=float, default=60.0)
    ap.add_argument("--probe", default="/tmp/probe/bin/python", help="Python of the N-SAM venv.")
    ap.add_argument("--work", default="/tmp/bench_numeric")
    ap.add_argument("--json", help="Also write the raw results here.")
    ap.add_argument("--no-timing", action="store_true", help="Skip the 2,000-transition timing.")
    ap.add_argument("--seed", type=int, default=0, help="Seed of the random walks (cdi-walk).")
    ap.add_argument("--cdi-only", action="store_true", help="Skip N-SAM and the true domain.")
    ap.add_argument("--from-json", help="Only print the table of results saved with --json.")
    args = ap.parse_args()
    if args.from_json:
        print_table(json.loads(Path(args.from_json).read_text()))
        return 0
    problem = probe_problem(args.probe)
    if problem:
        print(problem)
        return 2
    print(
        f"# {datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M} UTC, "
        f"{args.transitions} transitions, {args.tests} test problems, timeout {args.timeout:g} s, "
        f"walk seed {args.seed}"
    )
    rows = []
    for domain in args.domains:
        t = time.perf_counter()
        try:
            rows.append(bench_domain(args, domain))
        except RuntimeError as e:
            print(f"{domain}: skipped: {e}")
            continue
        print(f"{domain}: done in {time.perf_counter() - t:.0f} s", file=sys.stderr, flush=True)
        if args.json:  # after every domain, so that an interrupted run keeps what it did
            Path(args.json).write_text(json.dumps(rows, indent=2, default=str))
    print_table(rows)
    if not args.no_timing and not args.cdi_only:
        time_zenotravel(args)
    return 0


if __name__ == "__main__":
    sys.exit(main())
