"""Operator learning, side by side: cdi's lifted learner vs SAM (and N-SAM's timing).

For each fixture domain in ``tests/fixtures/domains/<name>/`` this script

1. generates one random walk with ``cdi-walk domain.pddl p01.pddl --problem p02.pddl ...
   -n N --seed S`` (the same transitions for every learner);
2. learns with cdi (``cdi_plan`` APIs, the same read → learn → PDDL text pipeline as
   ``cdi-learn-ops``, timed in this process: file read included, interpreter start excluded);
3. converts the walk into pddl-plus-parser trajectory files (``sam_adapter.py``) and runs SAM
   (``sam_learning.learners.SAMLearner``) and, with ``--nsam``, N-SAM (``NumericSAMLearner``) in a
   subprocess with the separate n-sam venv's interpreter (``--sam-python``, default
   ``/tmp/probe/bin/python``), so this environment never imports n-sam. Their time is trajectory
   parsing + learning + PDDL text, measured inside that subprocess (imports excluded);
4. scores every learned domain with ``cdi_plan.evaluate.evaluate_files`` (AMLGym's syntactic
   precision/recall, macro-averaged over the true operators) and with the solving check: plan the
   ``sNN.pddl`` problems with the learned domain (ENHSP) and validate each plan in the true domain
   (``cdi_plan.planning.solving.solve_check`` when it exists, else unified-planning's
   ``OneshotPlanner('enhsp')`` + ``PlanValidator`` directly, see :func:`_solve_with_up`).

When the n-sam venv is missing or broken the script prints ``SAM not available: <reason>`` and
still shows cdi's rows. Usage::

    python benchmarks/bench_vs_sam.py                      # all 9 domains, n=1000, seed 0
    python benchmarks/bench_vs_sam.py --domains blocksworld rovers --nsam -n 1000 --seed 0
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
FIXTURES = REPO / "tests" / "fixtures" / "domains"
DOMAINS = (
    "blocksworld",
    "depots",
    "ferry",
    "miconic",
    "satellite",
    "rovers",
    "grippers",
    "spanner",
    "transport",
)

sys.path.insert(0, str(HERE))
from sam_adapter import DEFAULT_PYTHON, jsonl_to_trajectories  # noqa: E402


@dataclass
class Row:
    domain: str
    learner: str
    transitions: int = 0
    precision: float | None = None
    recall: float | None = None
    learn_s: float | None = None
    solved: int | None = None
    valid: int | None = None
    problems: int = 0
    note: str = ""
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def rate(self) -> float | None:
        if not self.learn_s or not self.transitions:
            return None
        return self.transitions / self.learn_s


# --------------------------------------------------------------------------------- walks


def _walk(domain_dir: Path, n: int, seed: int, out: Path) -> None:
    exe = shutil.which("cdi-walk")
    cmd = [exe] if exe else [sys.executable, "-m", "cdi_plan.cli.walk"]
    problems = sorted(domain_dir.glob("p[0-9][0-9].pddl"))
    cmd += [str(domain_dir / "domain.pddl"), str(problems[0])]
    for p in problems[1:]:
        cmd += ["--problem", str(p)]
    cmd += ["-n", str(n), "--seed", str(seed), "-o", str(out)]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        raise RuntimeError(f"cdi-walk failed: {proc.stderr.strip()}")


# --------------------------------------------------------------------------------- learners


def _learn_cdi(jsonl: Path, out: Path) -> tuple[float, int]:
    """cdi-learn-ops' pipeline in-process: read + learn + PDDL text + write. Returns (s, n)."""
    from cdi_plan.io.pddl_names import NameMap
    from cdi_plan.io.pddl_write import domain_to_text
    from cdi_plan.io.transitions import iter_records
    from cdi_plan.learn import LearnerConfig, OperatorLearner

    t0 = time.perf_counter()
    learner = OperatorLearner(LearnerConfig("auto", False, "learned"))
    count = 0
    with jsonl.open(encoding="utf-8") as stream:
        for record in iter_records(stream, str(jsonl)):
            learner.declare_objects(record.objects)
            learner.add(record.transition)
            count += 1
    out.write_text(domain_to_text(learner.domain(), NameMap()), encoding="utf-8")
    return time.perf_counter() - t0, count


def probe_sam(python: str) -> str | None:
    """None when n-sam can be imported by ``python``, else the reason it cannot."""
    if not Path(python).exists():
        return f"{python} does not exist (the n-sam venv; see docs/benchmarks.md)"
    code = "import sam_learning.learners, pddl_plus_parser.lisp_parsers"
    try:
        proc = subprocess.run([python, "-c", code], capture_output=True, text=True, timeout=120)
    except (OSError, subprocess.TimeoutExpired) as e:
        return f"cannot run {python}: {e}"
    if proc.returncode != 0:
        last = (proc.stderr.strip().splitlines() or ["import failed"])[-1]
        return f"{python} cannot import n-sam ({last})"
    return None


def _learn_sam(
    python: str, algorithm: str, domain: Path, trajectories: list[Path], out: Path, timeout: float
) -> dict[str, Any]:
    cmd = [
        python,
        str(HERE / "sam_adapter.py"),
        "learn",
        "--domain",
        str(domain),
        "--output",
        str(out),
        "--algorithm",
        algorithm,
        *map(str, trajectories),
    ]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    if proc.returncode != 0:
        last = (proc.stderr.strip().splitlines() or ["no message"])[-1]
        raise RuntimeError(f"{algorithm} failed: {last}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


# --------------------------------------------------------------------------------- scoring


def _score(learned: Path, true: Path) -> tuple[float, float]:
    from cdi_plan.evaluate import evaluate_files

    report = evaluate_files(str(learned), str(true))
    return report.precision, report.recall


def _solve(
    learned: Path, true: Path, problems: list[Path], timeout: float, workdir: Path
) -> tuple[int, int, str]:
    try:
        from cdi_plan.planning.solving import solve_check  # type: ignore[import-not-found]
    except ImportError:
        return _solve_with_up(learned, true, problems, timeout, workdir)
    report = solve_check(
        str(learned), str(true), [str(p) for p in problems], engine="enhsp", timeout=timeout
    )
    notes = []
    for p, res in zip(problems, report.results, strict=True):
        if res.status != "valid":
            notes.append(f"{p.stem}: {res.status} ({res.message[:90]})")
    return report.solved, report.valid, "; ".join(notes)


def _retyped_problem(problem: Path, true_domain: Path, learned_domain: Path) -> str:
    """``problem`` rewritten for the learned domain (the convention of docs/evaluation.md).

    An object whose type the learned domain lacks gets its nearest ancestor (in the true domain's
    hierarchy) that the learned domain declares, else ``object``; constants of the learned domain
    are dropped from ``:objects``; init and goal are unchanged.
    """
    import pddl

    with contextlib.redirect_stderr(io.StringIO()):
        true_d = pddl.parse_domain(str(true_domain))
        learned_d = pddl.parse_domain(str(learned_domain))
        prob = pddl.parse_problem(str(problem))
    parents = {str(k): (str(v) if v is not None else None) for k, v in true_d.types.items()}
    known = {str(t) for t in learned_d.types}
    constants = {str(c.name) for c in learned_d.constants}

    def retype(t: str | None) -> str:
        while t is not None and t not in known:
            t = parents.get(t)
        return t or "object"

    objects = []
    for obj in sorted(prob.objects, key=lambda o: str(o.name)):
        if str(obj.name) in constants:
            continue
        tag = next(iter(obj.type_tags), None) if obj.type_tags else None
        objects.append(f"{obj.name} - {retype(str(tag) if tag else None)}")
    init = " ".join(sorted(str(a) for a in prob.init))
    return (
        f"(define (problem {prob.name}) (:domain {learned_d.name})\n"
        f"(:objects {' '.join(objects)})\n(:init {init})\n(:goal {prob.goal}))\n"
    )


def _solve_with_up(
    learned: Path, true: Path, problems: list[Path], timeout: float, workdir: Path
) -> tuple[int, int, str]:
    """Plan each problem with the learned domain (ENHSP), validate the plan in the true one."""
    import unified_planning.shortcuts as ups
    from unified_planning.engines import PlanGenerationResultStatus, ValidationResultStatus
    from unified_planning.io import PDDLReader
    from unified_planning.plans import ActionInstance, SequentialPlan

    env = ups.get_environment()
    env.credits_stream = None
    env.error_used_name = False
    solved = valid = 0
    notes: list[str] = []
    for prob in problems:
        text = _retyped_problem(prob, true, learned)
        retyped = workdir / f"retyped_{learned.stem}_{prob.name}"
        retyped.write_text(text, encoding="utf-8")
        try:
            up_learned = PDDLReader(env).parse_problem(str(learned), str(retyped))
            up_true = PDDLReader(env).parse_problem(str(true), str(prob))
        except Exception as e:  # a learned domain UP cannot read counts as unsolved
            notes.append(f"{prob.stem}: unreadable ({type(e).__name__}: {str(e)[:90]})")
            continue
        with ups.OneshotPlanner(name="enhsp") as planner:
            result = planner.solve(up_learned, timeout=timeout)
        ok = (
            PlanGenerationResultStatus.SOLVED_SATISFICING,
            PlanGenerationResultStatus.SOLVED_OPTIMALLY,
        )
        if result.status not in ok or result.plan is None:
            continue
        solved += 1
        try:
            steps = [
                ActionInstance(
                    up_true.action(ai.action.name),
                    tuple(up_true.object(str(p)) for p in ai.actual_parameters),
                )
                for ai in result.plan.actions
            ]
        except Exception:  # an action/object the true problem lacks: invalid
            continue
        with ups.PlanValidator(name="sequential_plan_validator") as validator:
            check = validator.validate(up_true, SequentialPlan(steps))
        if check.status == ValidationResultStatus.VALID:
            valid += 1
    return solved, valid, "; ".join(notes)


# --------------------------------------------------------------------------------- table


def _fmt(value: float | None, spec: str) -> str:
    return "-" if value is None else format(value, spec)


def render(rows: list[Row], learners: list[str]) -> str:
    head = (
        "| domain | learner | precision | recall | learn (s) | transitions/s | solved/valid "
        "| note |"
    )
    lines = [head, "|---|---|---:|---:|---:|---:|---:|---|"]
    for r in rows:
        sv = "-" if r.solved is None else f"{r.solved}/{r.valid} of {r.problems}"
        lines.append(
            f"| {r.domain} | {r.learner} | {_fmt(r.precision, '.3f')} | {_fmt(r.recall, '.3f')} "
            f"| {_fmt(r.learn_s, '.3f')} | {_fmt(r.rate, ',.0f')} | {sv} | {r.note} |"
        )
    for learner in learners:
        mine = [r for r in rows if r.learner == learner]
        if not mine:
            continue

        def mean(xs: list[float]) -> float | None:
            return sum(xs) / len(xs) if xs else None

        p = mean([r.precision for r in mine if r.precision is not None])
        rc = mean([r.recall for r in mine if r.recall is not None])
        ls = mean([r.learn_s for r in mine if r.learn_s is not None])
        rates = [r.rate for r in mine if r.rate is not None]
        solved = [r for r in mine if r.solved is not None]
        sv = (
            f"{sum(r.solved or 0 for r in solved)}/{sum(r.valid or 0 for r in solved)} of "
            f"{sum(r.problems for r in solved)}"
            if solved
            else "-"
        )
        lines.append(
            f"| **mean** | {learner} | {_fmt(p, '.3f')} | {_fmt(rc, '.3f')} | {_fmt(ls, '.3f')} "
            f"| {_fmt(mean(rates), ',.0f')} | {sv} | |"
        )
    return "\n".join(lines)


# --------------------------------------------------------------------------------- main


def _run_sam(
    name: str, args: argparse.Namespace, learners: list[str], walk: Path, work: Path, n_probs: int
) -> tuple[list[tuple[Row, Path]], list[Row]]:
    """SAM (and N-SAM) on one walk: (rows to score with their domains, rows that failed)."""
    true = FIXTURES / name / "domain.pddl"
    t0 = time.perf_counter()
    trajs, n_conv = jsonl_to_trajectories(walk, work / "trajectories")
    conv_s = time.perf_counter() - t0
    learned: list[tuple[Row, Path]] = []
    failed: list[Row] = []
    for learner, algo in (("SAM", "sam"), ("N-SAM", "nsam")):
        if learner not in learners:
            continue
        row = Row(name, learner, problems=n_probs)
        out = work / f"{algo}.pddl"
        try:
            info = _learn_sam(args.sam_python, algo, true, trajs, out, args.sam_timeout)
        except (RuntimeError, subprocess.TimeoutExpired) as e:
            row.note = str(e).splitlines()[0][:120]
            failed.append(row)
            continue
        row.transitions = info["transitions"]
        row.learn_s = info["parse_s"] + info["learn_s"]
        row.extra = {**info, "convert_s": conv_s, "converted": n_conv}
        if info.get("skipped_duplicate_args"):
            row.note = f"skipped {info['skipped_duplicate_args']} step(s) with a repeated object"
        learned.append((row, out))
    return learned, failed


def _run_domain(name: str, args: argparse.Namespace, learners: list[str], root: Path) -> list[Row]:
    ddir = FIXTURES / name
    true = ddir / "domain.pddl"
    solving = sorted(ddir.glob("s[0-9][0-9].pddl"))
    work = root / name
    work.mkdir(exist_ok=True)
    walk = work / "walk.jsonl"
    _walk(ddir, args.transitions, args.seed, walk)

    row = Row(name, "cdi", problems=len(solving))
    out = work / "cdi.pddl"
    row.learn_s, row.transitions = _learn_cdi(walk, out)
    learned, rows = [(row, out)], []
    if len(learners) > 1:
        more, rows = _run_sam(name, args, learners, walk, work, len(solving))
        learned += more

    for row, out in learned:
        try:
            row.precision, row.recall = _score(out, true)
        except Exception as e:  # a learned file the evaluator refuses: say so, keep going
            row.note = _join(row.note, f"evaluator failed: {_first_line(e)}")
        if not args.no_solve and solving:
            try:
                row.solved, row.valid, why = _solve(out, true, solving, args.plan_timeout, work)
            except Exception as e:  # the solving check itself failed (not a planning failure)
                why = f"solving check failed: {_first_line(e)}"
                row.note = _join(row.note, why)
            row.extra["solving_notes"] = why
            if why:
                print(f"{name} {row.learner}: {why}", file=sys.stderr, flush=True)
        rows.append(row)
        print(
            f"{name:12s} {row.learner:6s} P={_fmt(row.precision, '.3f')} "
            f"R={_fmt(row.recall, '.3f')} learn={_fmt(row.learn_s, '.3f')}s "
            f"solved/valid={row.solved}/{row.valid}",
            file=sys.stderr,
            flush=True,
        )
    return rows


def _first_line(e: BaseException) -> str:
    return (str(e).strip().splitlines() or [type(e).__name__])[0][:160]


def _join(a: str, b: str) -> str:
    return f"{a}; {b}" if a else b


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description="cdi vs SAM on the fixture domains.")
    ap.add_argument("--domains", nargs="+", default=list(DOMAINS), choices=DOMAINS)
    ap.add_argument("-n", "--transitions", type=int, default=1000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--sam-python", default=os.environ.get("SAM_PYTHON", DEFAULT_PYTHON))
    ap.add_argument("--nsam", action="store_true", help="also run (and time) N-SAM")
    ap.add_argument("--no-solve", action="store_true", help="skip the solving check")
    ap.add_argument("--plan-timeout", type=float, default=30.0, help="seconds per ENHSP call")
    ap.add_argument("--sam-timeout", type=float, default=600.0, help="seconds per SAM run")
    ap.add_argument("--keep", metavar="DIR", help="keep walks and learned domains here")
    ap.add_argument("--json", metavar="FILE", help="also write the rows as JSON")
    args = ap.parse_args(argv)

    reason = probe_sam(args.sam_python)
    if reason is not None:
        print(f"SAM not available: {reason}", flush=True)
    learners = ["cdi"] + ([] if reason else ["SAM"] + (["N-SAM"] if args.nsam else []))

    root = Path(args.keep) if args.keep else Path(tempfile.mkdtemp(prefix="bench_vs_sam_"))
    root.mkdir(parents=True, exist_ok=True)
    rows: list[Row] = []
    try:
        for name in args.domains:
            rows += _run_domain(name, args, learners, root)
    finally:
        if not args.keep:
            shutil.rmtree(root, ignore_errors=True)

    rows.sort(key=lambda r: (args.domains.index(r.domain), learners.index(r.learner)))
    print(render(rows, learners))
    if args.json:
        Path(args.json).write_text(
            json.dumps([{**r.__dict__, "rate": r.rate} for r in rows], indent=2) + "\n",
            encoding="utf-8",
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
