from __future__ import annotations

import os
import sys
from collections.abc import Iterator
from dataclasses import replace
from fractions import Fraction
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from cdi_plan.domain import Domain, Operator, Signature
from cdi_plan.exceptions import InputError
from cdi_plan.io.pddl_names import NameMap
from cdi_plan.io.pddl_read import parse_domain_text, parse_problem_text, read_domain, read_problem
from cdi_plan.io.pddl_write import domain_to_text, problem_to_text, write_domain, write_problem
from cdi_plan.model import Atom
from cdi_plan.problem import Comparison, Goal
from tests.plan.planning_strategies import domains, problems

ROOT = Path(__file__).resolve().parents[2]
FIXTURES = ROOT / "tests" / "fixtures" / "domains"
DOMAIN_FILES = sorted(FIXTURES.glob("*/domain.pddl"))
PROBLEM_FILES = sorted(FIXTURES.glob("*/p0*.pddl"))

ROOMS = """(define (domain rooms)
  (:requirements :strips :typing :negative-preconditions :equality :action-costs)
  (:types room - place door)
  (:constants hall - room)
  (:predicates (at ?r - room) (open ?d - door) (link ?d - door ?a - room ?b - room))
  (:functions (total-cost))
  (:action move
    :parameters (?d - door ?a - room ?b - room)
    :precondition (and (at ?a) (link ?d ?a ?b) (not (open ?d)))
    :effect (and (at ?b) (not (at ?a)) (increase (total-cost) 2.5)))
  (:action wait
    :parameters ()
    :effect (increase (total-cost) 1)))
"""

ROOMS_PROBLEM = """(define (problem p1)
  (:domain rooms)
  (:objects r1 r2 - room d1 - door)
  (:init (at r1) (link d1 r1 r2))
  (:goal (and (at r2) (not (at r1))))
  (:metric minimize (total-cost)))
"""


def test_fixture_domains_are_found() -> None:
    assert len(DOMAIN_FILES) >= 5 and len(PROBLEM_FILES) >= 10


@pytest.mark.parametrize("path", DOMAIN_FILES, ids=lambda p: p.parent.name)
def test_fixture_domain_print_parse_round_trip(path: Path) -> None:
    domain = read_domain(path)
    assert domain.operators
    names = NameMap()
    parsed = parse_domain_text(domain_to_text(domain, names))
    # the printer keeps identifiers unique across kinds: a domain named like a type is renamed
    assert parsed.name == names("domain", domain.name)
    assert replace(parsed, name=domain.name) == domain


@pytest.mark.parametrize("path", PROBLEM_FILES, ids=lambda p: f"{p.parent.name}-{p.stem}")
def test_fixture_problem_print_parse_round_trip(path: Path) -> None:
    domain = read_domain(path.parent / "domain.pddl")
    problem = read_problem(path, domain)
    assert problem.init.facts and not problem.goal.empty
    names = NameMap()
    text = domain_to_text(domain, names)
    again = parse_problem_text(problem_to_text(problem, domain, names), parse_domain_text(text))
    assert replace(again, domain_name=domain.name) == problem


def test_reads_the_supported_subset() -> None:
    domain = parse_domain_text(ROOMS)
    move = domain.operator("move")
    assert move.parameters == (("?d", "door"), ("?a", "room"), ("?b", "room"))
    assert move.precondition == {Atom("at", ("?a",)), Atom("link", ("?d", "?a", "?b"))}
    assert move.negative_precondition == {Atom("open", ("?d",))}
    assert move.excluded == frozenset()
    assert move.cost == pytest.approx(2.5) and not isinstance(move.cost, float)
    assert domain.operator("wait").precondition == frozenset()  # missing :precondition is fine
    assert ("room", "place") in domain.types and ("door", "object") in domain.types
    assert domain.constants == (("hall", "room"),)
    problem = parse_problem_text(ROOMS_PROBLEM, domain)
    assert problem.objects == (("d1", "door"), ("r1", "room"), ("r2", "room"))
    assert problem.goal == Goal(frozenset({Atom("at", ("r2",))}), frozenset({Atom("at", ("r1",))}))
    assert problem.metric == "total-cost"


def test_partial_equality_on_a_multi_parameter_action_is_named_unsupported() -> None:
    text = ROOMS.replace("(not (open ?d)))", "(not (open ?d)) (not (= ?b hall)))")
    with pytest.raises(InputError, match="only the exclusion of a whole grounding"):
        parse_domain_text(text, "rooms.pddl")


def test_single_parameter_exclusion_is_read() -> None:
    text = ROOMS.replace(":parameters ()", ":parameters (?r - room)").replace(
        ":effect (increase (total-cost) 1)))", ":precondition (not (= ?r hall)) :effect (and)))"
    )
    assert parse_domain_text(text).operator("wait").excluded == {("hall",)}


def test_whole_grounding_exclusion_is_read() -> None:
    text = ROOMS.replace(
        "(not (open ?d)))", "(not (open ?d)) (not (and (= ?d d9) (= ?a hall) (= ?b hall))))"
    ).replace("(:constants hall - room)", "(:constants hall - room d9 - door)")
    move = parse_domain_text(text).operator("move")
    assert move.excluded == {("d9", "hall", "hall")}


@pytest.mark.parametrize(
    ("fragment", "replacement", "feature"),
    [
        ("(not (open ?d))", "(or (open ?d) (at ?b))", "Or"),
        ("(not (at ?a))", "(when (open ?d) (not (at ?a)))", "When"),
        ("(:functions (total-cost))", "(:functions (total-cost) (fuel))", None),
        (
            "(increase (total-cost) 2.5)",
            "(increase (total-cost) 2.5) (scale-up (total-cost) 2)",
            "ScaleUp",
        ),
        ("(?d - door ?a - room ?b - room)", "(?d - (either door room) ?a - room ?b - room)", None),
    ],
)
def test_unsupported_features_are_named(
    fragment: str, replacement: str, feature: str | None
) -> None:
    extra = ":action-costs :disjunctive-preconditions :conditional-effects :numeric-fluents)"
    text = ROOMS.replace(":action-costs)", extra).replace(fragment, replacement)
    if "(fuel))" in replacement:
        parse_domain_text(text)  # declaring a numeric function is fine
        return
    with pytest.raises(InputError) as info:
        parse_domain_text(text, "rooms.pddl")
    message = str(info.value)
    assert message.startswith("rooms.pddl:")
    assert "unsupported" in message or "either" in message
    if feature:
        assert feature in message


@pytest.fixture
def no_tracebacklimit() -> Iterator[None]:
    """Run with ``sys.tracebacklimit`` unset (other code may have set it), then put it back."""
    saved = sys.__dict__.get("tracebacklimit", _MISSING)
    if hasattr(sys, "tracebacklimit"):
        del sys.tracebacklimit
    try:
        yield
    finally:
        if saved is not _MISSING:
            sys.tracebacklimit = saved  # type: ignore[assignment]
        elif hasattr(sys, "tracebacklimit"):
            del sys.tracebacklimit


_MISSING = object()


def test_syntax_error_has_file_line_column_and_restores_tracebacklimit(
    no_tracebacklimit: None,
) -> None:
    assert not hasattr(sys, "tracebacklimit")
    bad = ROOMS.replace(":parameters ()", ":parameters ( & )")
    line = next(i for i, text in enumerate(bad.splitlines(), 1) if "&" in text)
    with pytest.raises(InputError, match="unexpected character '&'") as info:
        parse_domain_text(bad, "rooms.pddl")
    err = info.value
    assert (err.path, err.line, err.column) == (
        "rooms.pddl",
        line,
        bad.splitlines()[line - 1].index("&") + 1,
    )
    assert str(err).startswith(f"rooms.pddl:{line}:{err.column}: ")
    assert "\n" not in str(err)
    assert not hasattr(sys, "tracebacklimit")  # pddl leaves it at 0; we restore "unset"


def test_tracebacklimit_value_is_kept(no_tracebacklimit: None) -> None:
    sys.tracebacklimit = 7
    with pytest.raises(InputError):
        parse_problem_text("(define (problem", None, "p.pddl")
    assert sys.tracebacklimit == 7


def test_unexpected_end_of_file() -> None:
    with pytest.raises(InputError, match=r"^p.pddl:\d+:\d+: unexpected end of file"):
        parse_problem_text(ROOMS_PROBLEM[:-3], None, "p.pddl")


@pytest.mark.parametrize(
    ("old", "new", "token", "message"),
    [
        ("(at r1) (link", "(at r1) (lnk d1 r1 r2) (link", "lnk", "predicate 'lnk'"),
        ("(at r2)", "(at r2 r1)", "at", "takes 1"),
        ("(not (at r1))", "(not (at r9))", "r9", "unknown object 'r9'"),
        ("(at r1) (link", "(at d1) (link", "d1", "of type 'door', not 'room'"),
        ("d1 - door", "d1 - portal", "portal", "type 'portal'"),
        (
            "(:domain rooms)\n  (:objects r1 r2 - room d1 - door)\n  (:init (at r1)",
            "(:domain houses)\n  (:objects r1 r2 - room d1 - door)\n  (:init (at r1 r2)",
            "at",
            "for domain 'houses', not 'rooms', and does not fit it: .* takes 1",
        ),
    ],
)
def test_problem_must_fit_the_domain(old: str, new: str, token: str, message: str) -> None:
    domain = parse_domain_text(ROOMS)
    text = ROOMS_PROBLEM.replace(old, new)
    with pytest.raises(InputError, match=message) as info:
        parse_problem_text(text, domain, "p.pddl")
    err = info.value
    assert err.path == "p.pddl" and err.line is not None and err.column is not None
    line = text.splitlines()[err.line - 1]
    assert line[err.column - 1 :].lower().startswith(token)


def test_a_problem_naming_another_domain_is_read_when_it_fits() -> None:
    # a learned domain is called 'learned'; the problems it plans name the true domain
    domain = parse_domain_text(ROOMS.replace("(domain rooms)", "(domain learned)"))
    problem = parse_problem_text(ROOMS_PROBLEM, domain, "p.pddl")
    assert problem.domain_name == "rooms"
    with pytest.raises(InputError, match=r"is for domain 'rooms', not 'learned'.*'lnk'"):
        parse_problem_text(ROOMS_PROBLEM.replace("(link", "(lnk", 1), domain, "p.pddl")


def test_domain_actions_must_use_declared_symbols() -> None:
    with pytest.raises(InputError, match="predicate 'opn'") as info:
        parse_domain_text(ROOMS.replace("(not (open ?d))", "(not (opn ?d))"), "d.pddl")
    assert info.value.line == 9
    with pytest.raises(InputError, match=r"\?z, which is not a parameter"):
        parse_domain_text(ROOMS.replace("(at ?b) (not", "(at ?z) (not"))


def test_missing_file_is_an_input_error(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="cannot read the file") as info:
        read_domain(tmp_path / "nope.pddl")
    assert info.value.path == str(tmp_path / "nope.pddl")


def test_numeric_goals_and_fluents_round_trip() -> None:
    text = ROOMS.replace(":action-costs)", ":action-costs :numeric-fluents)")
    text = text.replace("(:functions (total-cost))", "(:functions (total-cost) (charge ?r - room))")
    domain = parse_domain_text(text)
    assert domain.functions == (Signature("charge", ("room",)),)
    ptext = ROOMS_PROBLEM.replace("(link d1 r1 r2))", "(link d1 r1 r2) (= (charge r1) 2.5))")
    ptext = ptext.replace("(:goal (and", "(:goal (and (>= (charge r1) 1) (< 3 (charge r1))")
    problem = parse_problem_text(ptext, domain)
    assert problem.init.value(Atom("charge", ("r1",))) == pytest.approx(2.5)
    assert problem.goal.numeric == (
        Comparison(Atom("charge", ("r1",)), ">", 3),
        Comparison(Atom("charge", ("r1",)), ">=", 1),
    )
    names = NameMap()
    dtext = domain_to_text(domain, names)
    assert parse_problem_text(problem_to_text(problem, domain, names), domain) == problem
    assert parse_domain_text(dtext) == domain


def test_write_is_atomic_and_round_trips(tmp_path: Path) -> None:
    domain = parse_domain_text(ROOMS)
    problem = parse_problem_text(ROOMS_PROBLEM, domain)
    names = write_domain(tmp_path / "d.pddl", domain)
    write_problem(tmp_path / "p.pddl", problem, domain, names)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["d.pddl", "p.pddl"]
    again = read_domain(tmp_path / "d.pddl")
    assert again == domain
    assert read_problem(tmp_path / "p.pddl", again) == problem


def test_sanitised_names_map_consistently() -> None:
    domain = Domain(
        "Shop",
        predicates=(Signature("At_Place", ("object",)),),
        operators=(
            Operator("Go", (("?x", "object"),), add=frozenset({Atom("At_Place", ("?x",))})),
        ),
    )
    names = NameMap()
    dtext = domain_to_text(domain, names)
    parsed = parse_domain_text(dtext)
    assert parsed.operators[0].name == names("action", "Go") == "go"


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(domains())
def test_parse_print_is_identity_on_domains(domain: Domain) -> None:
    assert parse_domain_text(domain_to_text(domain)) == domain


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.data())
def test_parse_print_is_identity_on_problems(data: st.DataObject) -> None:
    domain = data.draw(domains())
    problem = data.draw(problems(domain))
    names = NameMap()
    parsed_domain = parse_domain_text(domain_to_text(domain, names))
    text = problem_to_text(problem, domain, names)
    assert parse_problem_text(text, parsed_domain) == problem


def test_grammar_cache_is_used_and_can_be_disabled(tmp_path: Path) -> None:
    import subprocess

    code = (
        "from cdi_plan.io.pddl_read import read_domain, read_problem\n"
        f"d = read_domain({str(ROOT / 'domains' / 'rooms.pddl')!r})\n"
        f"p = read_problem({str(ROOT / 'problems' / 'rooms-key.pddl')!r}, d)\n"
        "print(len(d.operators), len(p.objects))"
    )
    for _ in range(2):  # the second run loads what the first stored
        env = {**os.environ, "CDI_CACHE_DIR": str(tmp_path / "c")}
        out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)
        assert out.returncode == 0 and out.stdout.split() == ["4", "6"], out.stderr
    assert sorted(p.name.split("-")[-1] for p in (tmp_path / "c").iterdir()) == [
        "domain.grammar",
        "problem.grammar",
    ]
    env = {**os.environ, "CDI_CACHE_DIR": ""}
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)
    assert out.returncode == 0 and out.stdout.split() == ["4", "6"]


def test_explicit_object_type_is_read_although_pddl_rejects_it() -> None:
    text = ROOMS.replace("(open ?d - door)", "(open ?d - door) (seen ?x - object ?r - room)")
    text = text.replace(":parameters ()", ":parameters (?x - object)")
    domain = parse_domain_text(text)
    assert Signature("seen", ("object", "room")) in domain.predicates
    assert domain.operator("wait").parameters == (("?x", "object"),)
    assert all(t != "object--cdi" for t, _ in domain.types)
    problem = parse_problem_text(
        ROOMS_PROBLEM.replace("d1 - door)", "d1 - door thing - object)"), domain
    )
    assert ("thing", "object") in problem.objects


def test_printed_root_type_reads_back_as_object_but_a_real_entity_type_stays() -> None:
    text = ROOMS.replace(
        "(:types room - place door)",
        "(:types entity - object room - place door - entity place - entity)",
    )
    text = text.replace("(open ?d - door)", "(open ?d - door) (seen ?x - entity)")
    domain = parse_domain_text(text)  # entity is the root of every type: it is 'object'
    assert "entity" not in dict(domain.types)
    assert Signature("seen", ("object",)) in domain.predicates
    problem = parse_problem_text(
        ROOMS_PROBLEM.replace("d1 - door)", "d1 - door x - entity)"), domain
    )
    assert ("x", "object") in problem.objects
    kept = ROOMS.replace("(:types room - place door)", "(:types room - place door entity)")
    kept = kept.replace("(open ?d - door)", "(open ?d - door) (seen ?x - entity)")
    assert ("entity", "object") in parse_domain_text(kept).types  # door is not under it


NUMERIC = """(define (domain rover)
  (:requirements :strips :typing :numeric-fluents)
  (:types place)
  (:predicates (at ?p - place) (link ?a - place ?b - place))
  (:functions (charge) (dist ?a - place ?b - place) (trips))
  (:action go
    :parameters (?a - place ?b - place)
    :precondition (and (at ?a) (link ?a ?b) (>= (charge) (* 2 (dist ?a ?b))) (not (< (trips) 0)))
    :effect (and (at ?b) (not (at ?a)) (decrease (charge) (* 2 (dist ?a ?b)))
                 (increase (trips) 1)))
  (:action recharge
    :parameters (?a - place)
    :precondition (and (at ?a) (<= (- (charge) 1.5) 8))
    :effect (assign (charge) (+ 10 (/ (trips) 2)))))
"""


def test_numeric_conditions_and_effects_are_read_exactly() -> None:
    from cdi_plan.numeric import Expr, NumericCondition, NumericEffect

    domain = parse_domain_text(NUMERIC)
    go = domain.operator("go")
    charge, trips = Atom("charge"), Atom("trips")
    dist = Atom("dist", ("?a", "?b"))
    assert set(go.numeric_precondition) == {
        NumericCondition(Expr.of([((charge,), 1), ((dist,), -2)]), ">="),
        NumericCondition(Expr.of([((trips,), 1)]), ">="),  # (not (< x 0)) is x >= 0
    }
    assert set(go.numeric_effect) == {
        NumericEffect(charge, "increase", Expr.of([((dist,), -2)])),  # decrease: increase by -e
        NumericEffect(trips, "increase", Expr.constant(1)),
    }
    recharge = domain.operator("recharge")
    assert recharge.numeric_precondition == (
        NumericCondition(Expr.of([((charge,), 1), ((), Fraction(-19, 2))]), "<="),
    )
    assert recharge.numeric_effect == (
        NumericEffect(charge, "assign", Expr.of([((), 10), ((trips,), Fraction(1, 2))])),
    )
    assert parse_domain_text(domain_to_text(domain)) == domain


def test_non_polynomial_numeric_expressions_are_named() -> None:
    text = NUMERIC.replace("(/ (trips) 2)", "(/ 2 (trips))")
    with pytest.raises(InputError, match="division by a non-constant"):
        parse_domain_text(text, "n.pddl")
    with pytest.raises(InputError, match="numeric disequality"):
        parse_domain_text(NUMERIC.replace("(not (< (trips) 0))", "(not (= (trips) 0))"))


def test_a_file_is_never_read_with_the_names_of_the_file_read_before() -> None:
    # pddl's transformer kept the last domain's constants: 'foo' was found in the second file
    first = """(define (domain a) (:requirements :strips) (:constants foo) (:predicates (p ?x))
      (:action x :parameters () :precondition (p foo) :effect (not (p foo))))"""
    second = first.replace("(:constants foo) ", "").replace("(domain a)", "(domain b)")
    parse_domain_text(first)
    with pytest.raises(InputError, match=r"^b\.pddl:2:\d+: invalid PDDL domain: Constant 'foo'"):
        parse_domain_text(second, "b.pddl")


def test_a_byte_that_is_not_utf8_names_its_line_and_column(tmp_path: Path) -> None:
    path = tmp_path / "d.pddl"
    path.write_bytes(b"(define (domain d)\n  ; caf\xe9\n  (:predicates (p)))\n")
    with pytest.raises(InputError) as info:
        read_domain(path)
    assert str(info.value) == (
        f"{path}:2:8: not UTF-8 text: byte 0xe9 (invalid continuation byte); save the file as UTF-8"
    )
