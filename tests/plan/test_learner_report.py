"""What the learner reports and writes: mispredicted observations, redundant orientations."""

from __future__ import annotations

from cdi_plan.learn import OperatorLearner
from cdi_plan.model import Atom, State, Transition, parse_atom


def S(*atoms: str) -> State:
    return State(frozenset(parse_atom(a) for a in atoms))


def test_a_conditional_effect_is_reported_as_mispredicted() -> None:
    # toggle(l): on -> off and off -> on; no STRIPS operator does both
    data = [
        Transition(S("(on l)", "(lamp l)"), S("(lamp l)"), Atom("toggle", ("l",))),
        Transition(S("(lamp l)"), S("(on l)", "(lamp l)"), Atom("toggle", ("l",))),
        Transition(S("(on m)", "(lamp m)"), S("(lamp m)"), Atom("toggle", ("m",))),
    ]
    learner = OperatorLearner()
    learner.add_all(data)
    (op,) = learner.report().operators
    # no effect survives both directions: every observation is mispredicted on its lamp
    assert sorted(op.unexplained) == [
        "toggle['l']: mispredicts (on l)",
        "toggle['l']: mispredicts (on l)",
        "toggle['m']: mispredicts (on m)",
    ]


def test_strips_data_is_explained() -> None:
    data = [
        Transition(S("(on l)", "(lamp l)"), S("(lamp l)"), Atom("off", ("l",))),
        Transition(
            S("(on m)", "(lamp m)", "(lamp l)"), S("(lamp m)", "(lamp l)"), Atom("off", ("m",))
        ),
    ]
    learner = OperatorLearner()
    learner.add_all(data)
    (op,) = learner.report().operators
    assert op.unexplained == ()


def _moves(extra: tuple[str, ...] = ()) -> list[Transition]:
    adj = ("(adj a b)", "(adj b a)", "(adj b c)", "(adj c b)", *extra)
    return [
        Transition(S("(at a)", *adj), S("(at b)", *adj), Atom("move", ("a", "b"))),
        Transition(S("(at b)", *adj), S("(at c)", *adj), Atom("move", ("b", "c"))),
        Transition(S("(at c)", *adj), S("(at b)", *adj), Atom("move", ("c", "b"))),
    ]


def test_a_static_symmetric_relation_is_kept_in_one_orientation() -> None:
    learner = OperatorLearner()
    learner.add_all(_moves())
    (op,) = learner.domain().operators
    x, y = op.variables
    assert Atom("adj", (x, y)) in op.precondition
    assert Atom("adj", (y, x)) not in op.precondition
    for t in _moves():  # still sound
        assert t.action is not None and op.applicable(t.state, t.action.args)


def test_a_relation_seen_one_way_keeps_both_orientations() -> None:
    learner = OperatorLearner()
    learner.add_all(_moves(("(adj c d)",)))  # (adj d c) is false: not symmetric
    (op,) = learner.domain().operators
    x, y = op.variables
    assert {Atom("adj", (x, y)), Atom("adj", (y, x))} <= op.precondition


def test_predicate_arguments_take_any_object_but_parameters_keep_their_types() -> None:
    # only ingredients were ever poured into the shot; a later goal may hold a cocktail
    data = [
        Transition(S("(empty s1)"), S("(contains s1 gin)"), Atom("pour", ("gin", "s1"))),
        Transition(S("(empty s2)"), S("(contains s2 rum)"), Atom("pour", ("rum", "s2"))),
    ]
    learner = OperatorLearner()
    learner.declare_objects({"s1": "shot", "s2": "shot", "gin": "ingredient", "rum": "ingredient"})
    learner.add_all(data)
    domain = learner.domain()
    (contains,) = [p for p in domain.predicates if p.name == "contains"]
    assert contains.types == ("object", "object")
    assert [t for _, t in domain.operator("pour").parameters] == ["ingredient", "shot"]
