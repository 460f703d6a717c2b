"""The operator learner on public IPC domains it was not built on: cdi vs SAM / N-SAM.

Classical and numeric domains of ``pypddl-datasets`` 0.0.18 (``DOMAINS`` in
``ipc_domains.py``; none of them is in ``tests/fixtures`` or in the other benchmarks), each with
its generator's small training problems and larger test problems. Per domain:

1. the true domain solves the test problems (the ceiling: ``true`` rows);
2. ``cdi-walk`` walks the training problems (``--transitions``, ``--seed``);
3. **labelled**: ``cdi-learn-ops`` and SAM (classical) or N-SAM (numeric) learn from the same
   walk; precision / recall against the true domain (``cdi_plan.evaluate``), and the solving
   check on the test problems (ENHSP, every plan replayed in the true domain: ``valid`` or
   ``invalid``);
4. **effects**: the same walk without its action labels, ``cdi-learn-ops --mode effects``; each
   test problem planned with that domain, every imagined step checked against the true domain
   (``realise.py``: some true action must lead to exactly the imagined next state).

Times: cdi's is ``cdi-learn-ops`` end to end (a fresh process: start-up, imports, reading,
learning, writing), wall clock; SAM's and N-SAM's is their learner call alone
(``learn_action_model``, in their own venv, parsing and imports excluded), wall clock, measured
in the same run. The ``cdi_plan`` benchmarked is byte-compiled first, as an installed package is
(this machine sets ``PYTHONDONTWRITEBYTECODE``: every fresh process would compile it again, about
0.1 s). The generators (GPL) and n-sam run in the separate venv ``--probe``; nothing of
them is imported here. Usage::

    python benchmarks/bench_ipc.py [--kind classical numeric] [--domains childsnack ...]
        [--transitions 1000] [--seed 0] [--timeout 60] [--work /tmp/bench_ipc] [--json F]
        [--no-sam] [--no-effects] [--no-solve] [--reuse] [--from-json F]
"""

from __future__ import annotations

import argparse
import datetime
import json
import re
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
from bench_numeric import _cdi, learn_cdi, learn_nsam, probe_problem, score, walk  # noqa: E402
from bench_up_numeric import defined, undefined_numeric  # noqa: E402
from bench_vs_sam import _learn_sam  # noqa: E402
from ipc_domains import DOMAINS, Spec  # noqa: E402
from sam_adapter import jsonl_to_trajectories  # noqa: E402

_GENERATE = """
import importlib, json, shutil, sys
from pathlib import Path
spec = json.loads(sys.argv[1])
gen = importlib.import_module(spec["module"] + ".generator")
out = Path(spec["out"])
shutil.copy(Path(gen.__file__).parent / "domain.pddl", out / "domain.pddl")
for name, params in spec["problems"].items():
    (out / (name + ".pddl")).write_text(gen.make_problem(**params))
"""


def generate(probe: str, name: str, spec: Spec, out: Path) -> tuple[list[Path], list[Path]]:
    """Write domain.pddl, p*.pddl (training) and t*.pddl (test) under ``out``.

    A numeric fluent a problem leaves undefined is set to 0 (``cdi-walk``'s simulator needs
    every one; in these domains they are read only where a precondition rules them out, as
    ``(drive-cost ?m ?m)``): the same files go to every learner and to the true domain.
    """
    problems = {f"p{i}": p for i, p in enumerate(spec.train)}
    problems |= {f"t{i}": p for i, p in enumerate(spec.test)}
    out.mkdir(parents=True, exist_ok=True)
    module = f"pypddl_datasets.generators.{spec.kind}.ipc.{spec.module or name}"
    payload = json.dumps({"module": module, "out": str(out), "problems": problems})
    r = subprocess.run([probe, "-c", _GENERATE, payload], capture_output=True, text=True)
    if r.returncode:
        raise RuntimeError(f"generator for {name} failed: {r.stderr.strip()[-300:]}")
    train, tests = sorted(out.glob("p*.pddl")), sorted(out.glob("t*.pddl"))
    if spec.kind == "numeric":
        for problem in [*train, *tests]:
            missing = undefined_numeric(out / "domain.pddl", problem)
            problem.write_text(defined(problem.read_text(encoding="utf-8"), missing))
    return train, tests


def compile_cdi() -> None:
    """Byte-compile the ``cdi_plan`` this process imports (what ``pip install`` does)."""
    import compileall

    import cdi_plan

    compileall.compile_dir(str(Path(cdi_plan.__file__).parent), quiet=1)


def strip_actions(jsonl: Path, out: Path) -> None:
    """Write the walk without its action labels (the paper's ``(s, s')`` data)."""
    with jsonl.open(encoding="utf-8") as src, out.open("w", encoding="utf-8") as dst:
        for line in src:
            record = json.loads(line)
            record.pop("action", None)
            dst.write(json.dumps(record) + "\n")


def learn_effects(jsonl: Path, out: Path) -> dict[str, Any]:
    """Learn in effects mode with ``cdi-learn-ops``; wall clock end to end."""
    start = time.perf_counter()
    r = subprocess.run(
        [*_cdi("cdi-learn-ops"), str(jsonl), "--mode", "effects", "-o", str(out)],
        capture_output=True,
        text=True,
    )
    wall = time.perf_counter() - start
    if r.returncode:
        return {"error": r.stderr.strip()[-300:], "cli_wall": wall}
    return {"cli_wall": wall}


def learn_sam(probe: str, true: Path, jsonl: Path, work: Path, timeout: float) -> dict[str, Any]:
    """Learn with SAM in its venv; its learner call's wall clock (``learn_s``)."""
    trajectories, _ = jsonl_to_trajectories(jsonl, work / "trajectories")
    raw = work / "sam.raw.pddl"
    partial = work / "domain.sam.pddl"  # pddl-plus-parser rejects "(total-cost) - number"
    partial.write_text(_NUMBER.sub(")", true.read_text(encoding="utf-8")), encoding="utf-8")
    try:
        info = _learn_sam(probe, "sam", partial, trajectories, raw, timeout)
    except (RuntimeError, subprocess.TimeoutExpired) as e:
        return {"error": str(e)[:300]}
    (work / "sam.pddl").write_text(_respelt(raw.read_text(encoding="utf-8")), encoding="utf-8")
    return {"learn_s": info["learn_s"], "parse_s": info["parse_s"], "info": info}


_NUMBER = re.compile(r"\)\s*-\s*number\b", re.IGNORECASE)
_OBJECT_TYPE = re.compile(r"\(:types\s+object\s*\)", re.IGNORECASE)
_OBJECT_TAG = re.compile(r"\s-\s+object\b", re.IGNORECASE)


def _respelt(text: str) -> str:
    """Return SAM's untyped domain without ``(:types object)`` and ``- object`` (same meaning).

    pddl-plus-parser declares the root type of an untyped domain, which the ``pddl`` reader
    behind ``cdi_plan.evaluate`` and the solving check rejects as a keyword.
    """
    if not _OBJECT_TYPE.search(text):
        return text
    return _OBJECT_TAG.sub("", _OBJECT_TYPE.sub("", text))


def bench_domain(args: argparse.Namespace, name: str) -> dict[str, Any]:
    spec = DOMAINS[name]
    work = Path(args.work) / name
    true = work / "domain.pddl"
    jsonl = work / "walk.jsonl"
    start = time.perf_counter()
    if args.reuse and jsonl.exists():  # the problems and the walk of an earlier run
        tests = sorted(work.glob("t*.pddl"))
    else:
        train, tests = generate(args.probe, name, spec, work)
        walk(true, train, args.transitions, jsonl, args.seed)
    row: dict[str, Any] = {"domain": name, "kind": spec.kind, "tests": [t.name for t in tests]}
    row["walk_s"] = time.perf_counter() - start
    solve = not args.no_solve
    row["true"] = {"solving": score(true, true, tests, args.timeout)["solving"] if solve else []}
    if args.true_only:
        return row
    row["cdi"] = learn_cdi(jsonl, work / "cdi.pddl")
    learners = ["cdi"]
    if not args.no_sam:
        other = "nsam" if spec.kind == "numeric" else "sam"
        if other == "sam":
            row[other] = learn_sam(args.probe, true, jsonl, work, args.sam_timeout)
        else:
            row[other] = learn_nsam(args.probe, true, jsonl, work / "nsam.pddl")
        learners.append(other)
    for who in learners:
        path = work / f"{who}.pddl"
        if "error" not in row[who] and path.exists():
            row[who] |= score(path, true, tests, args.timeout, solve)
    if not args.no_effects and solve:
        row["effects"] = bench_effects(args, work, true, jsonl, tests)
    return row


def bench_effects(
    args: argparse.Namespace, work: Path, true: Path, jsonl: Path, tests: list[Path]
) -> dict[str, Any]:
    from realise import realise

    unlabelled = work / "walk_effects.jsonl"
    strip_actions(jsonl, unlabelled)
    learned = work / "cdi_effects.pddl"
    out = learn_effects(unlabelled, learned)
    if "error" in out:
        return out
    out["plans"] = []
    for test in tests:
        r = realise(learned, true, test, args.timeout)
        out["plans"].append((r.status, r.steps, r.realised, r.message[:120], round(r.seconds, 1)))
    return out


# --------------------------------------------------------------------------------- tables


def _solving(res: dict[str, Any]) -> tuple[int, int, int]:
    """Return (valid, invalid, problems)."""
    statuses = [s for s, _, _ in res.get("solving", [])]
    return statuses.count("valid"), statuses.count("invalid"), len(statuses)


def _pr(res: dict[str, Any], category: str | None) -> str:
    table = res.get("syntax")
    if not table:
        return "-"
    p, r = table[category or "all"] if (category or "all") in table else table["null"]
    return f"{p:.2f}/{r:.2f}"


def _time(who: str, res: dict[str, Any]) -> str:
    if who == "cdi":
        return f"{res['cli_wall']:.2f}" if "cli_wall" in res else "-"
    key = "learn_s" if who == "sam" else "seconds"
    return f"{res[key]:.2f}" if key in res else "-"


_LABEL = {"true": "true domain", "cdi": "cdi", "sam": "SAM", "nsam": "N-SAM"}


def print_tables(rows: list[dict[str, Any]]) -> None:
    for kind in ("classical", "numeric"):
        mine = [r for r in rows if r["kind"] == kind and "cdi" in r]
        if not mine:
            continue
        print(f"\n### {kind}, labelled\n")
        extra = " num pre P/R | num eff P/R |" if kind == "numeric" else ""
        print(f"| domain | learner | P/R |{extra} valid/tests | invalid | learn s | note |")
        print("|---|---|---|" + ("---|---|" if extra else "") + "---:|---:|---:|---|")
        for row in mine:
            for who in ("true", "cdi", "sam", "nsam"):
                if who not in row:
                    continue
                print(_line(row, who, kind))
        _summary(mine, kind)
    effects = [r for r in rows if "effects" in r]
    if effects:
        print("\n### effects mode: imagined plans checked step by step in the true domain\n")
        print("| domain | kind | plans | realisable | unrealisable | no plan | learn s |")
        print("|---|---|---:|---:|---:|---|---:|")
        for row in effects:
            print(_effects_line(row))


def _line(row: dict[str, Any], who: str, kind: str) -> str:
    res = row[who]
    valid, invalid, total = _solving(res)
    ceiling = _solving(row["true"])[0]
    if who == "true":
        slowest = max((t for _, t, _ in res["solving"]), default=0)
        cells = ["-"] + (["-", "-"] if kind == "numeric" else [])
        note = f"slowest {slowest:.0f} s"
        return (
            f"| {row['domain']} | true domain | {' | '.join(cells)} | {valid}/{total} | "
            f"{invalid} | - | {note} |"
        )
    if "error" in res:
        cells = ["-"] + (["-", "-"] if kind == "numeric" else [])
        return (
            f"| {row['domain']} | {_LABEL[who]} | {' | '.join(cells)} | - | - | - | "
            f"failed: {res['error'][:80]} |"
        )
    cells = [_pr(res, None)]
    if kind == "numeric":
        cells += [_pr(res, "num_pre"), _pr(res, "num_eff")]
    others = [s for s, _, _ in res.get("solving", []) if s not in ("valid", "invalid")]
    note = ", ".join(f"{others.count(s)} {s}" for s in dict.fromkeys(others))
    return (
        f"| {row['domain']} | {_LABEL[who]} | {' | '.join(cells)} | {valid}/{total} "
        f"(ceiling {ceiling}) | {invalid} | {_time(who, res)} | {note} |"
    )


def _summary(rows: list[dict[str, Any]], kind: str) -> None:
    """Print the mean P/R, the valid plans against the ceiling, the invalid ones, the mean time."""
    for who in ("cdi", "sam", "nsam"):
        mine = [r for r in rows if who in r and "syntax" in r[who]]
        if not mine:
            continue
        cells = [_mean_pr([r[who]["syntax"]["all"] for r in mine])]
        if kind == "numeric":
            cells += [_mean_pr([r[who]["syntax"][c] for r in mine]) for c in ("num_pre", "num_eff")]
        valid = sum(_solving(r[who])[0] for r in mine)
        invalid = sum(_solving(r[who])[1] for r in mine)
        ceiling = sum(_solving(r["true"])[0] for r in mine)
        times = [float(t) for r in mine if (t := _time(who, r[who])) != "-"]
        mean_time = f"{sum(times) / len(times):.2f}" if times else "-"
        print(
            f"| **all** | {_LABEL[who]} | {' | '.join(cells)} | {valid} (ceiling {ceiling}) | "
            f"{invalid} | {mean_time} | {len(mine)} domains |"
        )


def _mean_pr(pairs: list[list[float]]) -> str:
    precision = sum(p for p, _ in pairs) / len(pairs)
    return f"{precision:.2f}/{sum(r for _, r in pairs) / len(pairs):.2f}"


def _effects_line(row: dict[str, Any]) -> str:
    res = row["effects"]
    if "error" in res:
        return f"| {row['domain']} | {row['kind']} | failed: {res['error'][:80]} | | | | |"
    statuses = [p[0] for p in res["plans"]]
    found = [s for s in statuses if s in ("realisable", "unrealisable")]
    others = [s for s in statuses if s not in ("realisable", "unrealisable")]
    rest = ", ".join(f"{others.count(s)} {s}" for s in dict.fromkeys(others)) or "-"
    return (
        f"| {row['domain']} | {row['kind']} | {len(found)}/{len(statuses)} | "
        f"{statuses.count('realisable')} | {statuses.count('unrealisable')} | {rest} | "
        f"{res['cli_wall']:.2f} |"
    )


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    ap.add_argument("--kind", nargs="+", default=["classical", "numeric"])
    ap.add_argument("--domains", nargs="+", choices=list(DOMAINS))
    ap.add_argument("--transitions", type=int, default=1000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--timeout", type=float, default=60.0, help="seconds per ENHSP call")
    ap.add_argument("--sam-timeout", type=float, default=900.0)
    ap.add_argument("--probe", default="/tmp/probe/bin/python", help="the n-sam venv's Python")
    ap.add_argument("--work", default="/tmp/bench_ipc")
    ap.add_argument("--json", help="also write the raw results here (after every domain)")
    ap.add_argument("--no-sam", action="store_true", help="skip SAM / N-SAM")
    ap.add_argument("--no-effects", action="store_true", help="skip effects mode")
    ap.add_argument(
        "--no-solve",
        action="store_true",
        help="learn and score P/R only: no planning (the learning times side by side)",
    )
    ap.add_argument(
        "--true-only", action="store_true", help="only walk and solve with the true domain"
    )
    ap.add_argument(
        "--reuse", action="store_true", help="keep the problems and walks already under --work"
    )
    ap.add_argument("--from-json", help="only print the tables of results saved with --json")
    args = ap.parse_args()
    if args.from_json:
        print_tables(json.loads(Path(args.from_json).read_text()))
        return 0
    problem = probe_problem(args.probe)
    if problem:
        print(problem)
        return 2
    compile_cdi()
    names = args.domains or [n for n, s in DOMAINS.items() if s.kind in args.kind]
    print(
        f"# {datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M} UTC, "
        f"{args.transitions} transitions, walk seed {args.seed}, ENHSP timeout {args.timeout:g} s"
    )
    rows = []
    for name in names:
        t = time.perf_counter()
        try:
            rows.append(bench_domain(args, name))
        except RuntimeError as e:
            print(f"{name}: skipped: {e}", flush=True)
            continue
        print(f"{name}: done in {time.perf_counter() - t:.0f} s", file=sys.stderr, flush=True)
        if args.json:
            Path(args.json).write_text(json.dumps(rows, indent=2, default=str))
    for row in rows:
        times = ", ".join(
            f"{status} {seconds:.0f} s" for status, seconds, _ in row["true"]["solving"]
        )
        print(f"- {row['domain']}: walk {row['walk_s']:.0f} s; true domain: {times}")
    print_tables(rows)
    return 0


if __name__ == "__main__":
    sys.exit(main())
