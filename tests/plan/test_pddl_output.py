from __future__ import annotations

from fractions import Fraction
from pathlib import Path

import pddl
from hypothesis import given, settings
from hypothesis import strategies as st

from cdi_plan.domain import Domain, Operator, Signature
from cdi_plan.io.pddl_names import NameMap
from cdi_plan.io.pddl_write import domain_to_text, format_number
from cdi_plan.learn import OperatorLearner
from cdi_plan.model import Atom, State, Transition, parse_atom

from .random_strips import random_walk


def S(*atoms: str) -> State:
    return State(frozenset(parse_atom(a) for a in atoms))


def robot_domain() -> Domain:
    learner = OperatorLearner()
    learner.declare_objects(
        {
            "gripper": "robot",
            "pick": "location",
            "table": "location",
            "bin": "location",
            "door": "door",
        }
    )
    learner.add_all(
        [
            Transition(
                S("(at_gripper gripper pick)"),
                S("(at_gripper gripper bin)"),
                parse_atom("(reach bin)"),
                cost=12,
            ),
            Transition(
                S("(at_gripper gripper pick)"),
                S("(at_gripper gripper pick)"),
                parse_atom("(reach table)"),
                success=False,
            ),
            Transition(
                S("(at_gripper gripper pick)", "(open door)"),
                S("(at_gripper gripper table)", "(open door)"),
                parse_atom("(reach table)"),
                cost=Fraction(27, 2),
            ),
            Transition(S("(Light.On)"), S(), None, cost=3),
        ]
    )
    return learner.domain()


def test_robot_domain_text(tmp_path: Path) -> None:
    text = domain_to_text(robot_domain())
    assert "(not (= ?location table))" in text
    assert "(:action reach_table" in text and "(open door)" in text
    assert "(increase (total-cost) 13.5)" in text
    assert ":equality" in text and ":action-costs" in text
    path = tmp_path / "d.pddl"
    path.write_text(text)
    parsed = pddl.parse_domain(str(path))
    assert {a.name for a in parsed.actions} == {"reach", "reach_table", "not-light_on"}


def test_unified_planning_reads_the_output(tmp_path: Path) -> None:
    from unified_planning.io import PDDLReader

    path = tmp_path / "d.pddl"
    path.write_text(domain_to_text(robot_domain()))
    problem = PDDLReader().parse_problem(str(path))
    assert {a.name for a in problem.actions} == {"reach", "reach_table", "not-light_on"}


def test_names_are_sanitised_injectively() -> None:
    names = NameMap()
    out = [names("predicate", n) for n in ("Light On", "light_on", "2nd", "and", "ok-name")]
    assert out == ["light_on", "light_on-2", "n2nd", "and_", "ok-name"]
    assert names.renamed()["predicate"]["Light On"] == "light_on"


def test_format_number() -> None:
    assert [format_number(x) for x in (7, Fraction(21, 20), Fraction(1, 3), Fraction(-5, 2))] == [
        "7",
        "1.05",
        "0.333333",
        "-2.5",
    ]


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 10_000))
def test_output_is_deterministic_and_parses(seed: int) -> None:
    data = random_walk(seed)
    a, b = OperatorLearner(), OperatorLearner()
    a.add_all(data)
    b.add_all(reversed(data))
    text = domain_to_text(a.domain())
    assert text == domain_to_text(a.domain())
    assert text == domain_to_text(b.domain())  # order of the data does not matter
    from pddl.parser.domain import DomainParser

    parsed = DomainParser()(text)
    assert len(parsed.actions) == len(a.domain().operators)


def test_empty_preconditions_and_untyped_constants() -> None:
    op = Operator("noop", (), frozenset(), frozenset(), frozenset({Atom("p", ("c",))}))
    text = domain_to_text(
        Domain(
            "d",
            predicates=(Signature("p", ("object",)),),
            constants=(("c", "object"),),
            operators=(op,),
        )
    )
    assert "(:constants c)" in text and ":precondition (and )" in text
    from pddl.parser.domain import DomainParser

    assert DomainParser()(text).name == "d"
