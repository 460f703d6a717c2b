"""The learner's report names the observations its STRIPS effects cannot reproduce."""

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
