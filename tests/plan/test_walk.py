"""cdi-walk: random walks simulated by unified-planning, checked against an independent oracle."""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
from collections import Counter
from fractions import Fraction
from pathlib import Path

import pddl
import pytest
from click.testing import CliRunner
from hypothesis import given
from hypothesis import strategies as st

from cdi_plan.exceptions import InputError
from cdi_plan.io.transitions import number_text, transition_to_json
from tests.plan.pddl_oracle import Oracle, initial_atoms
from tests.processes import DEADLINE, holds_open, wait_until

FIXTURES = Path(__file__).parents[1] / "fixtures"
DOMAINS = sorted(p.parent for p in (FIXTURES / "domains").glob("*/domain.pddl"))
WALK = FIXTURES / "walk"
ERROR_LINE = re.compile(r"^cdi-walk: [^\s:]+(:\d+){0,2}: \S.*$")

walk_mod = pytest.importorskip("cdi_plan.planning.walk")
from cdi_plan.cli.walk import main  # noqa: E402


def _walk(domain: Path, problems: list[Path], n: int, **kw: object) -> list[dict[str, object]]:
    records = walk_mod.random_walk(domain, problems, n, **kw)
    return [json.loads(transition_to_json(r.transition, r.objects)) for r in records]


def _true(state: dict[str, object]) -> set[str]:
    return {k for k, v in state.items() if v is True}


def test_fixture_set_is_complete() -> None:
    names = {d.name for d in DOMAINS}
    assert {"blocksworld", "depots", "ferry", "miconic", "satellite", "rovers"} <= names
    assert len(names) >= 7
    for d in DOMAINS:
        assert len(list(d.glob("p*.pddl"))) >= 3
        assert len(list(d.glob("s*.pddl"))) >= (1 if d.name == "rovers" else 3)


@pytest.mark.parametrize("domain", DOMAINS, ids=lambda d: d.name)
def test_fixtures_parse_with_both_readers(domain: Path) -> None:
    from unified_planning.io import PDDLReader

    parsed = pddl.parse_domain(domain / "domain.pddl")
    assert parsed.actions
    texts = {}
    for problem in sorted(domain.glob("[ps]*.pddl")):
        pddl.parse_problem(problem)
        if problem.name == "s01.pddl":  # the walk tests read p*.pddl with UP, solving s*.pddl
            PDDLReader().parse_problem(str(domain / "domain.pddl"), str(problem))
        texts[problem.name] = problem.read_text()
    learning = {t for n, t in texts.items() if n.startswith("p")}
    solving = {t for n, t in texts.items() if n.startswith("s")}
    assert not learning & solving, "solving problems must differ from the learning problems"


@pytest.mark.parametrize("domain", DOMAINS, ids=lambda d: d.name)
def test_walk_agrees_with_independent_strips_semantics(domain: Path) -> None:
    problems = sorted(domain.glob("p*.pddl"))
    oracle = Oracle.load(str(domain / "domain.pddl"))
    records = _walk(domain / "domain.pddl", problems, 60, seed=7, episode_length=12)
    assert len(records) == 60
    objects: dict[str, str] = {}
    episodes = []
    for i, rec in enumerate(records):
        state, nxt = _true(rec["state"]), _true(rec["next_state"])
        first = i == 0 or rec["episode"] != records[i - 1]["episode"]
        assert ("objects" in rec) == first
        if first:
            objects = rec["objects"]
            episodes.append(rec["episode"])
            k = int(rec["episode"]) % len(problems)
            assert state == initial_atoms(str(problems[k]))
        else:
            assert rec["state"] == records[i - 1]["next_state"]
        assert oracle.well_typed(rec["action"], objects)
        assert oracle.applicable(rec["action"], state), rec["action"]
        assert nxt == oracle.successor(rec["action"], state)
        assert all(v is True for v in rec["state"].values())
    assert episodes == [str(k) for k in range(len(episodes))]
    assert len(episodes) >= 60 // 12


def test_choice_is_uniform_over_applicable_groundings() -> None:
    domain = FIXTURES / "domains" / "satellite"
    problem = domain / "p01.pddl"
    records = _walk(domain / "domain.pddl", [problem], 900, seed=1, episode_length=1)
    oracle = Oracle.load(str(domain / "domain.pddl"))
    objects = records[0]["objects"]
    expected = oracle.applicable_groundings(initial_atoms(str(problem)), objects)
    counts = Counter(r["action"] for r in records)
    assert set(counts) == expected and len(expected) == 9
    mean = len(records) / len(expected)
    chi2 = sum((counts[a] - mean) ** 2 / mean for a in expected)
    # 99.9% quantile of chi-square with 8 degrees of freedom: 26.12. A walk that favoured the
    # first applicable grounding in a fixed order would give chi2 in the thousands.
    assert chi2 < 26.12, counts


def test_same_seed_same_bytes_other_seed_other_walk() -> None:
    domain = FIXTURES / "domains" / "ferry"
    args = [str(domain / "domain.pddl"), str(domain / "p01.pddl"), "-n", "40"]
    runner = CliRunner()
    a = runner.invoke(main, [*args, "--seed", "5"])
    b = runner.invoke(main, [*args, "--seed", "5"])
    c = runner.invoke(main, [*args, "--seed", "6"])
    assert a.exit_code == b.exit_code == c.exit_code == 0
    assert a.stdout == b.stdout and a.stdout != c.stdout
    assert len(a.stdout.splitlines()) == 40


def test_dead_ends_reset_and_stuck_problems_are_skipped() -> None:
    domain, p01, stuck = WALK / "chain.pddl", WALK / "chain-p01.pddl", WALK / "chain-stuck.pddl"
    records = _walk(domain, [stuck, p01], 7, episode_length=10)
    actions = [r["action"] for r in records]
    assert actions == ["(move l1 l2)", "(move l2 l3)"] * 3 + ["(move l1 l2)"]
    assert [r["episode"] for r in records] == ["0", "0", "1", "1", "2", "2", "3"]
    with pytest.raises(InputError, match="no action is applicable in the initial state"):
        _walk(domain, [stuck], 3)


def test_episode_length_bounds_episodes() -> None:
    domain = FIXTURES / "domains" / "miconic"
    problems = sorted(domain.glob("p*.pddl"))
    records = _walk(domain / "domain.pddl", problems, 50, episode_length=4)
    sizes = Counter(r["episode"] for r in records)
    assert set(sizes.values()) <= {1, 2, 3, 4} and max(sizes.values()) == 4
    firsts = [r for r in records if "objects" in r]
    assert len(firsts) == len(sizes)
    names = [{str(o.name).lower() for o in pddl.parse_problem(p).objects} for p in problems]
    for k, rec in enumerate(firsts):  # episode k walks problem k mod 3
        assert set(rec["objects"]) == names[k % len(problems)]
        assert rec["episode"] == str(k)


def test_numbers_are_exact_and_costs_come_from_the_metric() -> None:
    runner = CliRunner()
    res = runner.invoke(main, [str(WALK / "tank.pddl"), str(WALK / "tank-p01.pddl"), "-n", "60"])
    assert res.exit_code == 0, res.output
    lines = res.stdout.splitlines()
    assert '"(level main-tank)": 1,' in lines[0] and "1.0" not in lines[0]
    costs = {"open-valve": 1, "fill": 3, "drain": 2}
    seen = set()
    for line in lines:
        rec = json.loads(line, parse_float=Fraction)
        name = rec["action"].strip("()").split()[0]
        assert rec["cost"] == costs[name] and isinstance(rec["cost"], int)
        before = rec["state"]
        after = rec["next_state"]
        tank = rec["action"].strip("()").split()[1]
        delta = after[f"(level {tank})"] - before[f"(level {tank})"]
        assert delta == {"open-valve": 0, "fill": Fraction(1, 2), "drain": Fraction(-1, 4)}[name]
        assert "(total-cost)" not in after
        seen.add(name)
        for v in after.values():
            assert v is True or isinstance(v, int | Fraction)
    assert seen == set(costs)
    assert re.search(r'"\(level \w+(-\w+)?\)": \d+\.\d*[1-9],', res.stdout)


def test_no_action_leaves_out_the_action_key() -> None:
    domain = FIXTURES / "domains" / "blocksworld"
    args = [str(domain / "domain.pddl"), str(domain / "p01.pddl"), "-n", "5", "--no-action"]
    res = CliRunner().invoke(main, args)
    assert res.exit_code == 0
    for line in res.stdout.splitlines():
        rec = json.loads(line)
        assert "action" not in rec and set(rec) <= {
            "state",
            "next_state",
            "objects",
            "episode",
            "success",
        }


def test_output_file_is_readable_by_the_transition_reader(tmp_path: Path) -> None:
    transitions = pytest.importorskip("cdi_plan.io.transitions")
    domain = FIXTURES / "domains" / "depots"
    out = tmp_path / "walk.jsonl"
    args = [str(domain / "domain.pddl"), str(domain / "p01.pddl"), "-n", "30", "-o", str(out)]
    args += ["--problem", str(domain / "p02.pddl"), "--episode-length", "10", "--seed", "3"]
    res = CliRunner().invoke(main, args)
    assert res.exit_code == 0, res.output
    assert res.stderr == f"cdi-walk: wrote 30 transitions to {out}\n"
    with out.open() as f:
        records = list(transitions.iter_records(f, str(out)))
    assert len(records) == 30
    assert [r.transition.episode for r in records[::10]] == ["0", "1", "2"]
    assert records[0].objects != records[10].objects  # p01, then p02
    assert [p.name for p in tmp_path.iterdir()] == ["walk.jsonl"]


# ---- bad input: exit 2, one line FILE[:LINE[:COL]]: message, no traceback, no partial output


def _bad(tmp_path: Path, domain_text: str | None, problem_text: str | None) -> tuple[Path, Path]:
    bw = FIXTURES / "domains" / "blocksworld"
    domain, problem = bw / "domain.pddl", bw / "p01.pddl"
    if domain_text is not None:
        domain = tmp_path / "domain.pddl"
        domain.write_text(domain_text)
    if problem_text is not None:
        problem = tmp_path / "problem.pddl"
        problem.write_text(problem_text)
    return domain, problem


BW_DOMAIN = (FIXTURES / "domains" / "blocksworld" / "domain.pddl").read_text()
BW_P01 = (FIXTURES / "domains" / "blocksworld" / "p01.pddl").read_text()
NUMERIC = """(define (domain d) (:requirements :numeric-fluents)
  (:predicates (p)) (:functions (fuel))
  (:action a :parameters () :precondition (p) :effect (increase (fuel) 1)))"""
DURATIVE = """(define (domain d) (:requirements :durative-actions) (:predicates (p))
  (:durative-action a :parameters () :duration (= ?duration 1)
   :condition (at start (p)) :effect (at end (not (p)))))"""
SMALL_PROBLEM = "(define (problem q) (:domain d) (:init (p)) (:goal (not (p))))"

BAD_CASES = {
    "domain syntax": (
        BW_DOMAIN.replace("(:action stack", "(:action stack ("),
        None,
        r"domain\.pddl:\d+:\d+: unexpected",
    ),
    "unknown predicate in problem": (
        None,
        BW_P01.replace("(ontable b1)", "(on-table b1)"),
        r"problem\.pddl:\d+:\d+: \(on-table b1\) uses predicate 'on-table', which the domain",
    ),
    "wrong arity in the domain": (
        BW_DOMAIN.replace("(not (on ?x ?y))", "(not (on ?x))"),
        None,
        r"domain\.pddl:\d+:\d+: \(on \?x\) has 1 argument\(s\) but predicate 'on' takes 2",
    ),
    "a problem of another domain": (
        None,
        (FIXTURES / "walk" / "chain-p01.pddl").read_text(),
        r"problem\.pddl:\d+:\d+: the problem is for domain 'chain', not 'blocksworld', and does",
    ),
    "unbalanced problem": (None, BW_P01 + ")\n(", r"problem\.pddl(:\d+){0,2}: "),
    "durative actions": (
        DURATIVE,
        SMALL_PROBLEM,
        r"domain\.pddl:1:\d+: requirement ':durative-actions' is not supported",
    ),
    "durative actions undeclared": (
        DURATIVE.replace(":durative-actions", ":strips"),
        SMALL_PROBLEM,
        r"domain\.pddl:2:\d+: unexpected ':durative-action'",
    ),
    "undefined numeric": (NUMERIC, SMALL_PROBLEM, r"problem\.pddl: numeric fluent \(fuel\)"),
}


@pytest.mark.parametrize("case", sorted(BAD_CASES))
def test_bad_input_exits_2_with_one_located_line(tmp_path: Path, case: str) -> None:
    domain_text, problem_text, pattern = BAD_CASES[case]
    domain, problem = _bad(tmp_path, domain_text, problem_text)
    out = tmp_path / "out.jsonl"
    out.write_text("precious\n")
    res = CliRunner().invoke(main, [str(domain), str(problem), "-n", "5", "-o", str(out)])
    assert res.exit_code == 2, res.output
    assert res.stdout == ""
    lines = res.stderr.splitlines()
    assert len(lines) == 1 and ERROR_LINE.match(lines[0]), res.stderr
    assert re.search(pattern, lines[0]), lines[0]
    assert "Traceback" not in res.stderr
    assert out.read_text() == "precious\n"
    assert sorted(p.name for p in tmp_path.iterdir() if p.name.startswith(".")) == []


def test_missing_file_and_bad_options(tmp_path: Path) -> None:
    runner = CliRunner()
    res = runner.invoke(main, [str(tmp_path / "nope.pddl"), str(tmp_path / "p.pddl")])
    assert res.exit_code == 2
    assert (
        res.stderr
        == f"cdi-walk: {tmp_path / 'nope.pddl'}: cannot read the file: No such file or directory\n"
    )
    bw = FIXTURES / "domains" / "blocksworld"
    res = runner.invoke(main, [str(bw / "domain.pddl"), str(bw / "p01.pddl"), "-n", "-3"])
    assert res.exit_code == 2 and res.stderr.startswith("cdi-walk: invalid value for '-n'")
    assert res.stderr.count("\n") == 1
    res = runner.invoke(
        main, [str(bw / "domain.pddl"), str(bw / "p01.pddl"), "-o", str(tmp_path / "no" / "x")]
    )
    assert res.exit_code == 2
    assert (
        res.stderr
        == f"cdi-walk: {tmp_path / 'no' / 'x'}: the folder '{tmp_path / 'no'}' does not exist\n"
    )


def test_console_script_runs_without_traceback(tmp_path: Path) -> None:
    bw = FIXTURES / "domains" / "blocksworld"
    cmd = [sys.executable, "-c", "from cdi_plan.cli.walk import main; main()"]
    ok = subprocess.run(
        [*cmd, str(bw / "domain.pddl"), str(bw / "p01.pddl"), "-n", "3"],
        capture_output=True,
        text=True,
        check=False,
    )
    assert ok.returncode == 0 and len(ok.stdout.splitlines()) == 3 and ok.stderr == ""
    bad = subprocess.run(
        [*cmd, str(tmp_path / "x.pddl"), str(bw / "p01.pddl")],
        capture_output=True,
        text=True,
        check=False,
    )
    assert bad.returncode == 2
    assert (
        bad.stderr
        == f"cdi-walk: {tmp_path / 'x.pddl'}: cannot read the file: No such file or directory\n"
    )


def test_importing_cdi_plan_does_not_import_unified_planning() -> None:
    code = (
        "import sys, cdi_plan, cdi_plan.planning, cdi_plan.cli.walk, cdi_plan.evaluate\n"
        "import cdi_plan.cli.evaluate, cdi_plan.planning.retype\n"
        "bad = [m for m in ('unified_planning', 'up_enhsp', 'torch') if m in sys.modules]\n"
        "assert not bad, bad"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


@given(st.fractions(), st.integers(0, 6), st.integers(0, 6))
def test_format_number_is_exact_for_finite_decimals(f: Fraction, twos: int, fives: int) -> None:
    value = Fraction(f.numerator, 2**twos * 5**fives)
    text = number_text(value)
    assert Fraction(text) == value
    assert ("." in text) == (value.denominator != 1)
    assert number_text(7) == "7" and number_text(Fraction(-6, 3)) == "-2"
    assert float(number_text(Fraction(1, 3))) == 1 / 3


# ---- issue 22: outputs never destroy an input, and no exit leaves a temporary file


def _bw_args() -> list[str]:
    bw = FIXTURES / "domains" / "blocksworld"
    return [str(bw / "domain.pddl"), str(bw / "p01.pddl")]


def test_an_output_that_is_an_input_is_refused(tmp_path: Path) -> None:
    bw = FIXTURES / "domains" / "blocksworld"
    domain, problem = tmp_path / "d.pddl", tmp_path / "p.pddl"
    domain.write_text((bw / "domain.pddl").read_text())
    problem.write_text((bw / "p01.pddl").read_text())
    for out in (domain, problem):
        res = CliRunner().invoke(main, [str(domain), str(problem), "-n", "3", "-o", str(out)])
        assert res.exit_code == 2 and "writing it would destroy the input" in res.stderr
    assert domain.read_text() == (bw / "domain.pddl").read_text()
    assert problem.read_text() == (bw / "p01.pddl").read_text()


def test_a_fifo_output_is_refused(tmp_path: Path) -> None:
    fifo = tmp_path / "out.jsonl"
    os.mkfifo(fifo)
    res = CliRunner().invoke(main, [*_bw_args(), "-n", "3", "-o", str(fifo)])
    assert (
        res.exit_code == 2
        and res.stderr
        == f"cdi-walk: {fifo}: is a FIFO, not a regular file: cdi writes regular files\n"
    )


def _walk_process(out: Path) -> subprocess.Popen[str]:
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[2])}
    return subprocess.Popen(
        [sys.executable, "-m", "cdi_plan.cli.walk", *_bw_args(), "-n", "10000000", "-o", str(out)],
        stderr=subprocess.PIPE,
        text=True,
        env=env,
    )


def _wait_for_the_walk(proc: subprocess.Popen[str], out: Path) -> None:
    """Wait until the walk writes its output (its temporary file in the output's folder)."""
    wait_until(lambda: holds_open(proc, out.parent), proc, "the walk wrote its output")


@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGINT, signal.SIGTERM])
def test_a_killed_walk_keeps_the_old_output_and_leaves_no_temporary(
    tmp_path: Path, sig: int
) -> None:
    out = tmp_path / "walk.jsonl"
    out.write_text("precious\n")
    proc = _walk_process(out)
    _wait_for_the_walk(proc, out)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=DEADLINE)  # unwinding on a loaded machine
    expected = {signal.SIGKILL: -9, signal.SIGINT: 130, signal.SIGTERM: 143}[sig]
    assert proc.returncode == expected, err
    if sig != signal.SIGKILL:
        assert (
            err
            == {signal.SIGINT: "cdi-walk: interrupted\n", signal.SIGTERM: "cdi-walk: terminated\n"}[
                sig
            ]
        )
    assert out.read_text() == "precious\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["walk.jsonl"]


def test_a_disjunctive_goal_the_domain_does_not_declare_is_read(tmp_path: Path) -> None:
    out = tmp_path / "walk.jsonl"
    args = [str(WALK / "chain.pddl"), str(WALK / "chain-or-goal.pddl"), "-n", "3", "-o", str(out)]
    res = CliRunner().invoke(main, args)
    assert res.exit_code == 0, res.output
    assert len(out.read_text().splitlines()) == 3


def test_an_object_named_like_a_type_is_read_without_a_warning(tmp_path: Path) -> None:
    out = tmp_path / "walk.jsonl"
    args = [str(WALK / "named.pddl"), str(WALK / "named-p01.pddl"), "-n", "4", "-o", str(out)]
    res = CliRunner().invoke(main, args)
    assert res.exit_code == 0, res.output
    assert res.stderr == f"cdi-walk: wrote 4 transitions to {out}\n"
    assert '"(at cart l2)": true' in out.read_text()
