"""Check a plan against the domain it came from, and compute the states it goes through.

The engine's answer is never trusted: every step must name an operator of the domain with
objects of the right types, be applicable (preconditions, negative preconditions, exclusions) in
the state reached so far, and the last state must satisfy the goal. States are computed with our
:meth:`~cdi_plan.domain.Operator.apply` (delete, then add), so they are exactly the imaginary
states the RL side builds its reward machine from.
"""

from __future__ import annotations

from collections.abc import Sequence
from fractions import Fraction

from cdi_plan.domain import Domain, Operator, ground
from cdi_plan.exceptions import PlanningError
from cdi_plan.io.pddl_check import is_subtype
from cdi_plan.model import Atom, Number, State
from cdi_plan.problem import Problem

__all__ = ["InvalidPlanError", "plan_cost", "simulate"]


class InvalidPlanError(PlanningError):
    """A plan does not run in its domain or does not reach the goal.

    :ivar step: the 0-based index of the failing step (``len(plan)`` for an unmet goal).
    """

    def __init__(self, message: str, step: int) -> None:
        super().__init__(message)
        self.step = step


def _ground(
    action: Atom,
    index: int,
    operators: dict[str, Operator],
    objects: dict[str, str],
    parents: dict[str, str],
) -> Operator:
    op = operators.get(action.name)
    if op is None:
        raise InvalidPlanError(f"step {index + 1} {action}: no operator {action.name!r}", index)
    if len(op.parameters) != action.arity:
        raise InvalidPlanError(
            f"step {index + 1} {action}: {op.name!r} takes {len(op.parameters)} argument(s)",
            index,
        )
    for arg, (var, typ) in zip(action.args, op.parameters, strict=True):
        have = objects.get(arg)
        if have is None:
            raise InvalidPlanError(f"step {index + 1} {action}: unknown object {arg!r}", index)
        if not is_subtype(have, typ, parents):
            raise InvalidPlanError(
                f"step {index + 1} {action}: {arg!r} is a {have}, but {var} needs a {typ}", index
            )
    return op


def _why_not(op: Operator, state: State, args: tuple[str, ...]) -> str:
    if args in op.excluded:
        return "this grounding is excluded (it failed before)"
    b = op.binding(args)
    same = sorted(f"{x} and {y}" for x, y in op.distinct if b[x] == b[y])
    if same:
        return f"{same[0]} must be different objects"
    missing = sorted(
        str(a) for a in (ground(x, b) for x in op.precondition) if a not in state.facts
    )
    if missing:
        return f"precondition {' '.join(missing)} is false"
    true = sorted(
        str(a) for a in (ground(x, b) for x in op.negative_precondition) if a in state.facts
    )
    if true:
        return f"negative precondition {' '.join(true)} is true"
    return "a numeric precondition is false"


def simulate(domain: Domain, problem: Problem, steps: Sequence[Atom]) -> tuple[State, ...]:
    """Return the state after each step of ``steps`` from the problem's initial state.

    :raises InvalidPlanError: a step is not an applicable grounding, or the goal is not reached.
    """
    operators = {op.name: op for op in domain.operators}
    objects = dict(domain.constants)
    objects.update(problem.objects)
    parents = dict(domain.types)
    state = problem.init
    states: list[State] = []
    for i, action in enumerate(steps):
        op = _ground(action, i, operators, objects, parents)
        if not op.applicable(state, action.args):
            raise InvalidPlanError(
                f"step {i + 1} {action} is not applicable: {_why_not(op, state, action.args)}", i
            )
        state = op.apply(state, action.args)
        states.append(state)
    unmet = problem.goal.unsatisfied(state)
    if unmet:
        raise InvalidPlanError(
            f"the plan does not reach the goal: {' '.join(unmet)} not satisfied", len(steps)
        )
    return tuple(states)


def plan_cost(domain: Domain, steps: Sequence[Atom]) -> Number:
    """Return the exact cost of ``steps``: the sum of operator costs, 1 for an uncosted one."""
    operators = {op.name: op for op in domain.operators}
    total = Fraction(0)
    for action in steps:
        cost = operators[action.name].cost
        total += 1 if cost is None else cost
    return total.numerator if total.denominator == 1 else total
