"""Goal regression: β of a failed step, and what must hold before a repair so the plan goes on."""

from __future__ import annotations

from cdi_plan.model import parse_atom
from cdi_plan.problem import Goal
from cdi_plan.regress import before


def atoms(*names: str) -> frozenset:  # type: ignore[type-arg]
    return frozenset(parse_atom(n) for n in names)


def test_before_a_repair_the_rest_of_the_plan_still_needs_what_the_repair_does_not_give() -> None:
    # β of "move through d2": in east, d2 open, still holding the parcel (drop needs it)
    beta = Goal(
        atoms("in(robot,east)", "open(d2)", "holding(robot,parcel)"), atoms("in(robot,mid)")
    )
    # the confirmed repair: move through d2 works once d2 is not locked
    pre, neg = atoms("in(robot,mid)", "connects(d2,mid,east)"), atoms("locked(d2)")
    add, delete = atoms("in(robot,east)", "open(d2)"), atoms("in(robot,mid)")
    need = before(beta, pre, neg, add, delete)
    assert need.positive == pre | atoms("holding(robot,parcel)")  # not the repair's to give
    assert need.negative == atoms("locked(d2)")  # in(robot,mid) is needed, and deleted after
    assert before(Goal(), pre, neg, add, delete) == Goal(pre, neg)


def test_a_literal_the_step_needs_true_is_not_also_forbidden() -> None:
    goal = Goal(negative=atoms("p"))
    assert before(goal, atoms("p"), frozenset(), frozenset(), atoms("p")) == Goal(atoms("p"))
