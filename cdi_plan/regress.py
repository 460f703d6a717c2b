"""Symbolic goal regression: what the rest of a plan needs of the state after one of its steps.

When a plan step ``o_f`` fails, the condition it should have established (the Stretch-IPT's
``β``) is not only its own effects: the steps after it need their preconditions, and the task
its goal. :func:`regress` regresses the goal through the rest of the plan, then keeps what
``o_f``'s effects do not undo.
"""

from __future__ import annotations

from collections.abc import Sequence

from cdi_plan.domain import Domain, Operator, ground
from cdi_plan.model import Atom
from cdi_plan.problem import Goal

__all__ = ["before", "ground_effects", "regress"]


def ground_effects(
    op: Operator, action: Atom
) -> tuple[frozenset[Atom], frozenset[Atom], frozenset[Atom], frozenset[Atom]]:
    """Return ``op``'s positive and negative preconditions, add and delete lists on ``action``.

    An atom both added and deleted counts as added (add-after-delete semantics).
    """
    b = op.binding(action.args)
    pre = frozenset(ground(a, b) for a in op.precondition)
    neg = frozenset(ground(a, b) for a in op.negative_precondition)
    add = frozenset(ground(a, b) for a in op.add)
    delete = frozenset(ground(a, b) for a in op.delete) - add
    return pre, neg, add, delete


def before(
    goal: Goal,
    pre: frozenset[Atom],
    neg: frozenset[Atom],
    add: frozenset[Atom],
    delete: frozenset[Atom],
) -> Goal:
    """Return what must hold before a ground step so that ``goal`` holds after it.

    The step's preconditions (``pre``, ``neg`` false), and what of ``goal`` the step's effects
    (``add``, ``delete``) do not make so themselves.
    """
    positive = (goal.positive - add) | pre
    negative = (goal.negative - delete) | neg
    return Goal(frozenset(positive), frozenset(negative - positive))


def regress(domain: Domain, failed: Atom, rest: Sequence[Atom], goal: Goal) -> Goal:
    """Return ``β`` for ``failed``: its effects and what ``rest`` needs to reach ``goal``.

    :param domain: the domain the plan was made in (``failed`` and ``rest`` are its actions).
    :param rest: the plan's steps after ``failed``.
    :param goal: the task's goal (its boolean part is regressed).
    """
    need, forbid = set(goal.positive), set(goal.negative)
    for action in reversed(rest):
        pre, neg, add, delete = ground_effects(domain.operator(action.name), action)
        need = (need - add) | pre
        forbid = (forbid - delete) | neg
    _, _, add, delete = ground_effects(domain.operator(failed.name), failed)
    positive = add | (need - delete)
    negative = delete | (forbid - add)
    return Goal(frozenset(positive), frozenset(negative - positive))
