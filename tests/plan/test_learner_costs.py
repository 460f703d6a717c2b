"""Action costs in learned domains: ``(total-cost)``, ``:action-costs`` and their effects."""

from __future__ import annotations

from pathlib import Path

from cdi_plan.io.pddl_write import domain_to_text
from cdi_plan.learn import OperatorLearner
from cdi_plan.model import Atom, FluentMap, State, Transition

TOTAL = Atom("total-cost")


def _move(a: str, b: str, cost: int) -> Transition:
    def state(at: str) -> State:
        return State(frozenset({Atom("at", (at,))}))

    return Transition(state(a), state(b), Atom("go", (a, b)), cost=cost)


PROBLEM = """(define (problem p) (:domain learned)
  (:objects a b c - object)
  (:init (at a) (= (total-cost) 0))
  (:goal (at c))
  (:metric minimize (total-cost)))
"""


def _read(tmp_path: Path, text: str):  # type: ignore[no-untyped-def]
    from unified_planning.io import PDDLReader

    (tmp_path / "d.pddl").write_text(text)
    (tmp_path / "p.pddl").write_text(PROBLEM)
    return PDDLReader().parse_problem(str(tmp_path / "d.pddl"), str(tmp_path / "p.pddl"))


def test_a_total_cost_fluent_of_the_states_is_declared_with_action_costs(tmp_path: Path) -> None:
    # the states carry the accumulator, the lines no cost: the effect is fitted from the data
    learner = OperatorLearner()
    data = [
        Transition(
            State(frozenset({Atom("at", ("a",))}), FluentMap({TOTAL: 3})),
            State(frozenset({Atom("at", ("b",))}), FluentMap({TOTAL: 5})),
            Atom("go", ("a", "b")),
        ),
        Transition(
            State(frozenset({Atom("at", ("b",))}), FluentMap({TOTAL: 5})),
            State(frozenset({Atom("at", ("c",))}), FluentMap({TOTAL: 7})),
            Atom("go", ("b", "c")),
        ),
    ]
    learner.add_all(data)
    text = domain_to_text(learner.domain())
    assert ":action-costs" in text
    assert "(total-cost)" in text.split("(:functions", 1)[1].split(")", 1)[0] + ")"
    assert "(increase (total-cost) 2)" in text
    assert text.count("(increase (total-cost)") == 1  # not once more from a cost key
    problem = _read(tmp_path, text)
    assert len(problem.quality_metrics) == 1


def test_costs_of_the_lines_become_action_costs(tmp_path: Path) -> None:
    learner = OperatorLearner()
    learner.add_all([_move("a", "b", 4), _move("b", "c", 2)])
    text = domain_to_text(learner.domain())
    assert ":action-costs" in text and "(increase (total-cost) 2)" in text
    problem = _read(tmp_path, text)
    assert len(problem.quality_metrics) == 1
