"""Fuzzing the readers: random bytes, random JSON and mutated valid files never raise anything but
an InputError (a CLI: exit 2 with one line), and a clean parse when they do not raise.

Bounded (a few hundred examples in all, deadline off) so that the file runs in seconds.
"""

from __future__ import annotations

import json
import tempfile
from pathlib import Path

from click.testing import CliRunner
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from cdi_plan.cli.learn_ops import main as learn_ops
from cdi_plan.domain import Domain
from cdi_plan.exceptions import InputError
from cdi_plan.io.pddl_read import (
    parse_domain_text,
    parse_pddl_domain,
    parse_pddl_problem,
    parse_problem_text,
)
from cdi_plan.io.transitions import iter_records
from cdi_plan.problem import Problem

FIXTURES = Path(__file__).parents[1] / "fixtures"
ROOT = Path(__file__).resolve().parents[2]
JSONL = (ROOT / "data" / "blocksworld.jsonl").read_text().splitlines()[:3]
DOMAINS = [
    (FIXTURES / "domains" / "blocksworld" / "domain.pddl").read_text(),
    (FIXTURES / "walk" / "tank.pddl").read_text(),
    (ROOT / "domains" / "rooms.pddl").read_text(),
]
ROOMS = parse_domain_text(DOMAINS[2])
ROOMS_PDDL = parse_pddl_domain(DOMAINS[2])
PROBLEMS = [(ROOT / "problems" / f"rooms-{n}.pddl").read_text() for n in ("key", "open")]

FAST = settings(
    max_examples=100, deadline=None, suppress_health_check=[HealthCheck.too_slow], database=None
)
TOKENS = [
    "(",
    ")",
    "((",
    "))",
    ":action",
    ":parameters",
    ":precondition",
    ":effect",
    ":requirements",
    ":types",
    ":durative-action",
    ":objects",
    ":init",
    ":goal",
    "?x",
    "?",
    "-",
    "- object",
    "either",
    "and",
    "or",
    "not",
    "=",
    "forall",
    "when",
    "increase",
    "1.5",
    "-3",
    "1e400",
    ";",
    "\n",
    "\ufeff",
    "\x00",
    "é",
    '"',
    "{",
    "}",
    "[",
    "]",
    ",",
    ":",
    "true",
    "null",
    "NaN",
    "Infinity",
    '"state"',
    '"next_state"',
    '"(p a)"',
    '"objects"',
    '"cost"',
    "1e309",
    "-0",
]


@st.composite
def mutated(draw: st.DrawFn, texts: list[str]) -> str:
    """Return one of ``texts`` with a few random deletions, insertions and duplications."""
    text = draw(st.sampled_from(texts))
    for _ in range(draw(st.integers(1, 4))):
        i = draw(st.integers(0, len(text)))
        j = draw(st.integers(i, min(len(text), i + 40)))
        op = draw(st.sampled_from(["delete", "insert", "duplicate", "truncate"]))
        if op == "delete":
            text = text[:i] + text[j:]
        elif op == "insert":
            text = text[:i] + draw(st.sampled_from(TOKENS) | st.text(max_size=3)) + text[i:]
        elif op == "duplicate":
            text = text[:j] + text[i:j] + text[j:]
        else:
            text = text[:i]
    return text


JSON_VALUES = st.recursive(
    st.none() | st.booleans() | st.integers() | st.floats() | st.text(max_size=8),
    lambda inner: (
        st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=6), inner, max_size=4)
    ),
    max_leaves=12,
)
JSON_OBJECTS = st.fixed_dictionaries(
    {},
    optional={
        "state": JSON_VALUES
        | st.dictionaries(st.sampled_from(["(p a)", "(q)", "f(a,b)", "(r ?x)"]), JSON_VALUES),
        "next_state": JSON_VALUES,
        "action": JSON_VALUES | st.sampled_from(["(pick a)", "pick(a)", "(pick ?x)"]),
        "objects": JSON_VALUES,
        "cost": JSON_VALUES,
        "episode": JSON_VALUES,
        "success": JSON_VALUES,
    },
)


def _read_jsonl(lines: list[str] | list[bytes]) -> None:
    try:
        records = list(iter_records(lines, "fuzz.jsonl"))
    except InputError as e:
        assert e.path == "fuzz.jsonl" and e.line is not None and "\n" not in str(e)
        return
    for record in records:
        assert record.line >= 1


@FAST
@given(st.lists(st.binary(max_size=80), min_size=1, max_size=4))
def test_jsonl_random_bytes(lines: list[bytes]) -> None:
    _read_jsonl([line + b"\n" for line in lines])


@FAST
@given(st.lists(JSON_OBJECTS | JSON_VALUES, min_size=1, max_size=3))
def test_jsonl_random_json(values: list[object]) -> None:
    _read_jsonl([json.dumps(v, allow_nan=True) + "\n" for v in values])


@FAST
@given(st.lists(mutated(JSONL), min_size=1, max_size=3))
def test_jsonl_mutated_lines(lines: list[str]) -> None:
    _read_jsonl([line.replace("\n", " ") + "\n" for line in lines])


def _read_domain(text: str) -> None:
    try:
        domain = parse_domain_text(text, "fuzz.pddl")
    except InputError as e:
        assert e.path == "fuzz.pddl" and "\n" not in str(e)
    else:
        assert isinstance(domain, Domain)
    try:
        parse_pddl_domain(text, "fuzz.pddl")
    except InputError as e:
        assert e.path == "fuzz.pddl" and "\n" not in str(e)


def _read_problem(text: str) -> None:
    for read in (
        lambda: parse_problem_text(text, ROOMS, "p.pddl"),
        lambda: parse_pddl_problem(text, ROOMS_PDDL, "p.pddl"),
    ):
        try:
            problem = read()
        except InputError as e:
            assert e.path == "p.pddl" and "\n" not in str(e)
        else:
            assert problem is not None
    try:
        assert isinstance(parse_problem_text(text, None, "p.pddl"), Problem)
    except InputError:
        pass


@FAST
@given(st.binary(max_size=200))
def test_pddl_random_bytes(data: bytes) -> None:
    text = data.decode("utf-8", errors="replace")
    _read_domain(text)
    _read_problem(text)


@FAST
@given(mutated(DOMAINS))
def test_pddl_mutated_domains(text: str) -> None:
    _read_domain(text)


@FAST
@given(mutated(PROBLEMS))
def test_pddl_mutated_problems(text: str) -> None:
    _read_problem(text)


@settings(max_examples=30, deadline=None, database=None)
@given(
    st.lists(
        mutated(JSONL) | st.binary(max_size=40).map(lambda b: b.decode("latin-1")),
        min_size=1,
        max_size=3,
    )
)
def test_the_cli_exits_0_or_2_with_one_line(lines: list[str]) -> None:
    data = "".join(line.replace("\n", " ") + "\n" for line in lines).encode("utf-8", "replace")
    res = CliRunner().invoke(learn_ops, ["-"], input=data)
    assert isinstance(res.exception, SystemExit) or res.exception is None, res.exception
    assert res.exit_code in (0, 2)
    if res.exit_code == 2:
        assert res.stderr.startswith("cdi-learn-ops: <stdin>") and res.stderr.count("\n") == 1


@settings(max_examples=30, deadline=None, database=None)
@given(mutated(DOMAINS))
def test_cdi_eval_exits_0_or_2_with_one_line_on_any_domain(text: str) -> None:
    from cdi_plan.cli.evaluate import main as evaluate

    with tempfile.TemporaryDirectory() as folder:
        learned = Path(folder) / "learned.pddl"
        learned.write_text(text, encoding="utf-8", errors="replace")
        true = FIXTURES / "domains" / "blocksworld" / "domain.pddl"
        res = CliRunner().invoke(evaluate, [str(learned), str(true)])
    assert isinstance(res.exception, SystemExit) or res.exception is None, res.exception
    assert res.exit_code in (0, 2)
    if res.exit_code == 2:
        assert res.stderr.startswith(f"cdi-eval: {learned}") and res.stderr.count("\n") == 1
