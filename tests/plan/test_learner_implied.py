"""What the data implies about labelled preconditions: inequalities, and atoms others imply."""

from __future__ import annotations

import random

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cdi_plan.domain import Domain, Operator
from cdi_plan.io.pddl_read import parse_domain_text
from cdi_plan.io.pddl_write import domain_to_text
from cdi_plan.learn import LearnerConfig, OperatorLearner
from cdi_plan.model import Atom, State, Transition, parse_atom, parse_lifted_atom
from cdi_plan.planning.validate import InvalidPlanError, simulate
from cdi_plan.problem import Goal, Problem

from .random_strips import random_walk


def S(*atoms: str) -> State:
    return State(frozenset(parse_atom(a) for a in atoms))


def T(before: list[str], after: list[str], action: str) -> Transition:
    return Transition(S(*before), S(*after), parse_atom(action))


def A(text: str) -> Atom:
    return parse_lifted_atom(text)


def _learn(data: list[Transition], types: dict[str, str], **config: object) -> Domain:
    learner = OperatorLearner(LearnerConfig(**config))  # type: ignore[arg-type]
    learner.declare_objects(types)
    learner.add_all(data)
    return learner.domain()


# -- reading, writing and applying (not (= ?a ?b))

DOMAIN = """(define (domain d) (:requirements :strips :typing :equality :negative-preconditions)
 (:types place)
 (:predicates (at ?p - place))
 (:action move :parameters (?a ?b - place)
  :precondition (and (at ?a) (not (= ?a ?b)))
  :effect (and (at ?b) (not (at ?a)))))
"""


def test_an_inequality_of_two_parameters_is_read_applied_and_written_back() -> None:
    domain = parse_domain_text(DOMAIN)
    (op,) = domain.operators
    assert op.distinct == {("?a", "?b")}
    state = S("(at x)")
    assert op.applicable(state, ("x", "y"))
    assert not op.applicable(state, ("x", "x"))
    text = domain_to_text(domain)
    assert "(not (= ?a ?b))" in text and ":equality" in text
    assert parse_domain_text(text).operators == domain.operators


def test_a_plan_that_binds_one_object_twice_is_refused_with_the_reason() -> None:
    domain = parse_domain_text(DOMAIN)
    goal = Goal(frozenset({parse_atom("(at x)")}))
    problem = Problem("p", "d", (("x", "place"),), S("(at x)"), goal)
    with pytest.raises(InvalidPlanError, match="must be different objects"):
        simulate(domain, problem, [parse_atom("(move x x)")])


# -- learning inequalities


def _drive(driver: str, passenger: str, a: str, b: str, *rest: str) -> Transition:
    """hiking's drive_passenger: the car moves two people, who must be two."""
    road = f"(road {a} {b})"  # irreflexive: it keeps the places apart
    before = S(f"(at {driver} {a})", f"(at {passenger} {a})", road, *rest)
    after = S(f"(at {driver} {b})", f"(at {passenger} {b})", road, *rest)
    return Transition(before, after, Atom("drive", (driver, passenger, a, b)))


PEOPLE = {"ann": "person", "bob": "person", "cy": "person", "h": "place", "k": "place"}
DRIVES = [
    _drive("ann", "bob", "h", "k"),
    _drive("bob", "cy", "k", "h"),
    _drive("cy", "ann", "h", "k"),
]


def test_two_parameters_never_seen_as_one_object_get_an_inequality() -> None:
    op = _learn(DRIVES, PEOPLE).operator("drive")
    assert op.distinct == {("?person1", "?person2")}  # not the places: (road ?a ?b)
    assert "(not (= ?person1 ?person2))" in domain_to_text(_learn(DRIVES, PEOPLE))


def test_one_object_in_both_places_once_means_no_inequality() -> None:
    alone = T(["(at ann h)", "(road h k)"], ["(at ann k)", "(road h k)"], "(drive ann ann h k)")
    assert _learn([*DRIVES, alone], PEOPLE).operator("drive").distinct == frozenset()


def test_inequalities_can_be_turned_off() -> None:
    assert _learn(DRIVES, PEOPLE, inequalities=False).operator("drive").distinct == frozenset()


def test_parameters_of_disjoint_types_need_no_inequality() -> None:
    types = {"ann": "person", "bob": "person", "car": "car", "h": "place", "k": "place"}
    data = [
        Transition(
            S(f"(at {who} h)", "(at car h)"),
            S(f"(at {who} k)", "(at car k)"),
            Atom("ride", (who, "car", "h", "k")),
        )
        for who in ("ann", "bob")
    ]
    op = _learn(data, types).operator("ride")
    assert ("?person", "?car") not in op.distinct and ("?car", "?person") not in op.distinct


def _step(a: str, b: str) -> Transition:
    return T([f"(at {a})", f"(link {a} {b})"], [f"(at {b})", f"(link {a} {b})"], f"(step {a} {b})")


def test_an_irreflexive_precondition_already_keeps_two_parameters_apart() -> None:
    data = [_step("x", "y"), _step("y", "z"), _step("z", "x")]
    op = _learn(data, dict.fromkeys("xyz", "cell")).operator("step")
    assert A("(link ?cell1 ?cell2)") in op.precondition
    assert op.distinct == frozenset()
    # once some (link c c) was seen, the link no longer says the two differ
    loop = T(["(at w)", "(link w w)"], ["(at w)", "(link w w)", "(seen w)"], "(look w)")
    op = _learn([loop, *data], dict.fromkeys("xyzw", "cell")).operator("step")
    assert op.distinct == {("?cell1", "?cell2")}


def _pass(h1: str, h2: str, x: str) -> Transition:
    """barman-like: a hand that holds something is never empty."""
    before = S(f"(holding {h1} {x})", f"(handempty {h2})")
    after = S(f"(holding {h2} {x})", f"(handempty {h1})")
    return Transition(before, after, Atom("pass", (h1, h2, x)))


def test_preconditions_that_never_hold_of_one_object_keep_two_parameters_apart() -> None:
    data = [_pass("l", "r", "c1"), _pass("r", "l", "c1"), _pass("l", "r", "c2")]
    types = {"l": "hand", "r": "hand", "c1": "cup", "c2": "cup"}
    op = _learn(data, types).operator("pass")
    # (holding ?h1 ?x) and (handempty ?h2) never hold of one hand in any state seen
    assert op.distinct == frozenset()
    # a state where one hand holds a cup and is empty (as the preconditions with ?h1 = ?h2
    # require) is evidence that they do not keep the two apart
    odd_state = ["(holding l c1)", "(handempty l)"]
    odd = T(odd_state, [*odd_state, "(odd)"], "(mark)")
    assert _learn([odd, *data], types).operator("pass").distinct == {("?hand1", "?hand2")}


# -- implied atoms


def _mine(a: str, b: str, extra: tuple[str, ...] = ()) -> Transition:
    """goldminer's move: the robot stands on a clear cell (``(clear ?x)`` is implied)."""
    before = S(f"(robot-at {a})", f"(clear {a})", f"(clear {b})", f"(next {a} {b})", *extra)
    after = S(f"(robot-at {b})", f"(clear {a})", f"(clear {b})", f"(next {a} {b})", *extra)
    return Transition(before, after, Atom("move", (a, b)))


def _tour(n: int) -> list[Transition]:
    cells = [f"c{i}" for i in range(n)]
    return [_mine(cells[i], cells[(i + 1) % n]) for i in range(n)]


def _cells(n: int) -> dict[str, str]:
    return {f"c{i}": "cell" for i in range(n)}


BLAST = T(
    ["(robot-at c0)", "(clear c0)", "(clear c1)"], ["(robot-at c0)", "(clear c0)"], "(blast c1)"
)
"""A transition that changes ``(clear ...)``: so it is no type."""


def test_a_changing_atom_the_others_imply_everywhere_is_left_out() -> None:
    types = _cells(12)
    move = _learn([*_tour(12), BLAST], types).operator("move")
    assert A("(robot-at ?cell1)") in move.precondition
    assert A("(clear ?cell1)") not in move.precondition  # implied by (robot-at ?cell1)
    assert A("(clear ?cell2)") in move.precondition  # nothing implies it
    kept = _learn([*_tour(12), BLAST], types, implied=False).operator("move")
    assert A("(clear ?cell1)") in kept.precondition


def test_an_implication_seen_in_few_states_or_broken_once_is_not_trusted() -> None:
    types = _cells(12)
    few = _learn([*_tour(4), BLAST], _cells(4)).operator("move")
    assert A("(clear ?cell1)") in few.precondition  # 5 states: under the 10 matches needed
    # the robot once stood on a cell that was not clear (in some state seen, not a pre-state)
    stand = Transition(S("(robot-at c5)"), S("(robot-at c5)", "(lit)"), Atom("light", ()))
    broken = _learn([*_tour(12), BLAST, stand], types).operator("move")
    assert A("(clear ?cell1)") in broken.precondition


def test_a_type_written_as_a_predicate_is_never_left_out() -> None:
    # (cell ?x) never changes: implied or not, it stays (authors write types either way)
    cells = frozenset(parse_atom(f"(cell c{i})") for i in range(12))
    data = [
        Transition(State(t.state.facts | cells), State(t.next_state.facts | cells), t.action)
        for t in _tour(12)
    ]
    move = _learn(data, _cells(12)).operator("move")
    assert A("(cell ?cell1)") in move.precondition


# -- the law: the learned model still reproduces every training transition


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 10_000))
def test_the_learned_operators_apply_to_every_training_transition(seed: int) -> None:
    data = random_walk(seed, steps=80)  # groundings repeat objects: ?0 = ?1 happens
    learner = OperatorLearner(LearnerConfig(mode="labelled"))
    learner.add_all(data)
    domain = learner.domain()
    for t in data:
        assert t.action is not None
        op: Operator = domain.operator(t.action.name)
        assert op.applicable(t.state, t.action.args), (op, t)
        assert op.apply(t.state, t.action.args) == t.next_state


def test_inequalities_are_learned_from_random_walks_where_they_hold() -> None:
    # a hidden operator that needs two distinct objects is learned with the inequality
    rng = random.Random(0)
    objects = [f"o{i}" for i in range(5)]
    data = []
    for _ in range(60):
        a, b = rng.sample(objects, 2)
        data.append(
            Transition(
                S(f"(p {a})", f"(p {b})"),
                S(f"(q {a} {b})", f"(p {a})", f"(p {b})"),
                Atom("join", (a, b)),
            )
        )
    op = _learn(data, dict.fromkeys(objects, "thing")).operator("join")
    assert op.distinct == {("?thing1", "?thing2")}
