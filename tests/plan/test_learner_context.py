"""Context parameters of effects-mode operators: the objects an effect needs but does not change."""

from __future__ import annotations

import itertools
import random

from hypothesis import given, settings
from hypothesis import strategies as st

from cdi_plan.domain import Operator
from cdi_plan.learn import LearnerConfig, OperatorLearner
from cdi_plan.model import Atom, State, Transition, parse_atom, parse_lifted_atom

from .random_strips import random_steps, reproduced


def S(*atoms: str) -> State:
    return State(frozenset(parse_atom(a) for a in atoms))


def A(text: str) -> Atom:
    return parse_lifted_atom(text)


TYPES = {
    **{f"c{i}": "child" for i in range(4)},
    **{f"s{i}": "sandwich" for i in range(4)},
    **{f"t{i}": "tray" for i in range(3)},
    **{f"table{i}": "place" for i in range(3)},
}


def _serve(child: str, sandwich: str, tray: str, table: str, *extra: str) -> Transition:
    """Serving: the child waits at the table where the tray is (neither changes)."""
    static = (f"(waiting {child} {table})", f"(at {tray} {table})", *extra)
    return Transition(S(f"(ontray {sandwich} {tray})", *static), S(f"(served {child})", *static))


SERVES = [
    _serve("c0", "s0", "t0", "table0", "(at t1 table2)", "(waiting c1 table1)"),
    _serve("c1", "s1", "t1", "table1", "(at t0 table0)", "(waiting c2 table0)"),
    _serve("c2", "s2", "t0", "table2", "(at t1 table1)"),
]


def _learn(data: list[Transition], **config) -> OperatorLearner:
    learner = OperatorLearner(LearnerConfig(mode="effects", **config))
    learner.declare_objects(TYPES)
    learner.add_all(data)
    return learner


def test_the_place_shared_by_the_child_and_the_tray_becomes_a_parameter() -> None:
    (op,) = _learn(SERVES).domain().operators
    assert op.parameters == (
        ("?child", "child"),
        ("?sandwich", "sandwich"),
        ("?tray", "tray"),
        ("?place", "place"),
    )
    assert op.precondition == {
        A("(ontray ?sandwich ?tray)"),
        A("(waiting ?child ?place)"),
        A("(at ?tray ?place)"),
    }


def test_without_context_the_operator_serves_from_anywhere() -> None:
    (op,) = _learn(SERVES, context_depth=0).domain().operators
    assert len(op.parameters) == 3
    assert op.precondition == {A("(ontray ?sandwich ?tray)")}


def test_a_relation_that_holds_only_sometimes_is_dropped() -> None:
    data = [
        *SERVES,
        # the tray is at another table than the child: this serving needs no common place
        Transition(
            S("(ontray s3 t2)", "(waiting c3 table0)", "(at t2 table1)"),
            S("(served c3)", "(waiting c3 table0)", "(at t2 table1)"),
        ),
    ]
    (op,) = _learn(data).domain().operators
    assert op.precondition == {A("(ontray ?sandwich ?tray)")}
    assert len(op.parameters) == 3


def test_a_static_link_to_one_parameter_only_is_no_context() -> None:
    # every cell is next to some cell: "?cell2 is next to ?to" constrains nothing
    def move(a: str, b: str, *nexts: str) -> Transition:
        facts = [f"(next {x} {y})" for x, y in (n.split() for n in nexts)]
        return Transition(S(f"(at r {a})", *facts), S(f"(at r {b})", *facts))

    data = [move("x1", "x2", "x2 x3", "x1 x2"), move("x2", "x3", "x3 x4", "x2 x3")]
    (op,) = _learn(data).domain().operators
    assert {a.name for a in op.precondition} == {"at", "next"}
    assert len(op.parameters) == 3  # the robot and the two cells, no context


def test_a_static_relation_tying_two_effect_objects_is_kept() -> None:
    # logistics: a truck drives between locations of one city
    def drive(truck: str, a: str, b: str, city: str, other: str) -> Transition:
        facts = (f"(in-city {a} {city})", f"(in-city {b} {city})", f"(in-city l9 {other})")
        return Transition(S(f"(at {truck} {a})", *facts), S(f"(at {truck} {b})", *facts))

    data = [drive("k1", "l1", "l2", "city1", "city2"), drive("k2", "l3", "l4", "city2", "city1")]
    (op,) = _learn(data).domain().operators
    names = [v for v, _ in op.parameters]
    assert len(names) == 4
    city = names[3]
    assert A(f"(in-city {names[1]} {city})") in op.precondition
    assert A(f"(in-city {names[2]} {city})") in op.precondition


def _drive(a: str, b: str, links: str, *extra: str) -> Transition:
    """A truck drives from ``a`` to ``b`` on a road map (``links``: "x y" pairs, both ways)."""
    pairs = [p.split() for p in links.split(",")]
    facts = [f"(link {x} {y})" for x, y in pairs] + [f"(link {y} {x})" for x, y in pairs]
    facts += extra
    return Transition(S(f"(at k {a})", *facts), S(f"(at k {b})", *facts))


def test_a_static_witness_of_several_objects_is_no_context() -> None:
    # on small maps some third location is linked to both ends of every drive; on the second
    # map two are (x1 and x4 for the drive x2 -> x3): "a location linked to both" is a witness
    # of the data's maps, not a role like the city of both ends
    triangle = "x1 x2,x2 x3,x1 x3"
    data = [_drive("x1", "x2", triangle), _drive("x2", "x3", triangle + ",x2 x4,x3 x4")]
    (op,) = _learn(data).domain().operators
    assert len(op.parameters) == 3  # the truck and the two ends
    assert {a.name for a in op.precondition} == {"at", "link"}


def test_a_changing_relation_tied_to_no_parameter_must_name_one_object() -> None:
    # "some truck is empty" held at every drive, but another truck would have done as well
    empty = ("(empty k2)", "(empty k3)", "(at k2 x1)", "(at k3 x3)")
    data = [_drive("x1", "x2", "x1 x2", *empty), _drive("x2", "x1", "x1 x2", *empty)]
    data.append(Transition(S("(empty k2)"), S()))  # a truck gets loaded: (empty) changes
    ops = _learn(data).domain().operators
    drive = next(op for op in ops if any(a.name == "at" for a in op.add))
    assert len(drive.parameters) == 3
    assert "empty" not in {a.name for a in drive.precondition}


# -- the law: with context parameters, every training transition is still some grounding's


def _hidden(rng: random.Random, name: str) -> Operator:
    """An operator over ``?0 ?1 ?2`` whose effect names ``?0`` (and ``?1``) only."""
    variables = ["?0", "?1", "?2"]
    pre = {Atom("q", (a, b)) for a, b in itertools.permutations(variables, 2) if rng.random() < 0.4}
    pre |= {Atom("p", (v,)) for v in variables if rng.random() < 0.4}
    pre.add(Atom("q", ("?0", "?2")))  # ?2 is context: related to ?0, never changed
    add = {Atom("r", ("?0", "?1"))} if rng.random() < 0.5 else {Atom("p", ("?1",))}
    delete = {Atom("p", ("?0",))} if Atom("p", ("?0",)) in pre else set()
    return Operator(
        name,
        tuple((v, "object") for v in variables),
        frozenset(pre),
        frozenset(),
        frozenset(add),
        frozenset(delete - add),
    )


def _walk(seed: int) -> list[Transition]:
    rng = random.Random(seed)
    ops = [_hidden(rng, f"a{i}") for i in range(2)]
    objects = [f"o{i}" for i in range(4)]
    ground = [Atom("p", (o,)) for o in objects]
    ground += [Atom("q", (a, b)) for a, b in itertools.permutations(objects, 2)]
    ground += [Atom("r", (a, b)) for a, b in itertools.permutations(objects, 2)]
    steps = random_steps(rng, ops, ground, 40, lambda _: itertools.permutations(objects, 3))
    return [Transition(s, s2) for _, _, s, s2 in steps]


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 10_000), st.integers(1, 3))
def test_context_operators_reproduce_their_training_data(seed: int, depth: int) -> None:
    data = _walk(seed)
    ops = _learn(data, context_depth=depth).domain().operators
    for t in data:
        assert not (t.added or t.deleted) or reproduced(ops, t), t


@settings(max_examples=20, deadline=None)
@given(st.integers(0, 10_000))
def test_batch_and_incremental_context_learning_agree(seed: int) -> None:
    data = _walk(seed)
    whole = _learn(data).domain()
    parts = OperatorLearner(LearnerConfig(mode="effects"))
    parts.declare_objects(TYPES)
    for t in data:
        parts.add(t)
        parts.domain()
    assert parts.domain() == whole


def test_an_object_whose_coordinates_the_agent_shares_is_a_context_parameter() -> None:
    from cdi_plan.numeric import Expr, NumericCondition

    from .test_learner_guards import watering_walk

    data = [Transition(t.state, t.next_state) for t in watering_walk(0)]
    learner = OperatorLearner(LearnerConfig(mode="effects"))
    learner.declare_objects({"a": "agent", "tap": "tap", **{f"p{i}": "plant" for i in range(3)}})
    learner.add_all(data)
    (load,) = [op for op in learner.domain().operators if op.name.startswith("increase-carrying")]
    assert [t for _, t in load.parameters] == ["agent", "tap"]  # the tap changes in no effect
    agent, tap = load.variables

    def same(axis: str) -> NumericCondition:
        return NumericCondition(
            Expr.of([((Atom(axis, (agent,)),), 1), ((Atom(axis, (tap,)),), -1)]), "="
        )

    conditions = {(c.expr, c.op) for c in load.numeric_precondition}
    for axis in ("x", "y"):
        c = same(axis)
        assert (c.expr, "=") in conditions or (-c.expr, "=") in conditions, conditions
    for t in data:  # still every training transition
        assert not (t.added or t.deleted or t.state != t.next_state) or reproduced(
            learner.domain().operators, t
        )


def test_an_effect_of_two_actions_is_split_by_the_kinds_of_their_objects() -> None:
    # untyped logistics: trucks drive within a city, airplanes fly between airports
    static = (
        "(truck k)",
        "(airplane a)",
        "(airport l1)",
        "(airport l3)",
        "(in-city l1 c1)",
        "(in-city l2 c1)",
        "(in-city l3 c2)",
    )

    def move(v: str, x: str, y: str) -> Transition:
        return Transition(S(f"(at {v} {x})", *static), S(f"(at {v} {y})", *static))

    data = [move("k", "l1", "l2"), move("a", "l1", "l3"), move("k", "l2", "l1")]
    data += [move("a", "l3", "l1")]
    merged = OperatorLearner(LearnerConfig(mode="effects"))  # off by default in the API
    merged.add_all(data)
    assert len(merged.domain().operators) == 1
    learner = OperatorLearner(LearnerConfig(mode="effects", split_kinds=True))
    learner.add_all(data)
    ops = learner.domain().operators
    assert len(ops) == 2
    drive = next(op for op in ops if any(a.name == "truck" for a in op.precondition))
    fly = next(op for op in ops if any(a.name == "airplane" for a in op.precondition))
    assert any(a.name == "in-city" for a in drive.precondition)  # the city: context
    assert {a.name for a in fly.precondition} >= {"airport", "airplane", "at"}
    for t in data:
        assert reproduced(ops, t)


def test_a_kind_merely_lost_merges() -> None:
    # a truck drove from an airport once: the same operator, without (airport ?from)
    static = ("(truck k)", "(airport l1)", "(in-city l1 c1)", "(in-city l2 c1)")

    def move(x: str, y: str) -> Transition:
        return Transition(S(f"(at k {x})", *static), S(f"(at k {y})", *static))

    learner = OperatorLearner(LearnerConfig(mode="effects", split_kinds=True))
    learner.add_all([move("l1", "l2"), move("l2", "l1")])
    assert len(learner.domain().operators) == 1


def test_a_static_relation_in_the_other_orientation_is_another_operator() -> None:
    # expedition: move forwards along is_next, and backwards against it
    nexts = ("(is_next w1 w2)", "(is_next w2 w3)")

    def move(x: str, y: str) -> Transition:
        return Transition(S(f"(at s {x})", *nexts), S(f"(at s {y})", *nexts))

    learner = OperatorLearner(LearnerConfig(mode="effects", split_kinds=True))
    learner.add_all([move("w1", "w2"), move("w2", "w3"), move("w3", "w2"), move("w2", "w1")])
    ops = learner.domain().operators
    assert len(ops) == 2
    for op in ops:
        _, to, frm = op.variables  # the sled, where it goes, where it was
        assert {Atom("is_next", (frm, to)), Atom("is_next", (to, frm))} & op.precondition
