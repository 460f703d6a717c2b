"""Constrain operators that failed: rule out the failing grounding.

When an executor of ``reach(?l)`` fails for ``reach(table)``, the lifted operator gets
``(not (= ?l table))`` until a successful ``reach(table)`` is experienced; the learner then adds
a grounded operator with the preconditions actually experienced.
"""

from __future__ import annotations

from collections.abc import Mapping

from cdi_plan.domain import OBJECT, Domain
from cdi_plan.exceptions import LearningError
from cdi_plan.model import Atom

__all__ = ["constrain"]


def constrain(
    domain: Domain, failed_action: Atom, object_types: Mapping[str, str] | None = None
) -> Domain:
    """Return ``domain`` with the grounding ``failed_action`` ruled out of its operator.

    The objects of the grounding become constants of the domain (typed from ``object_types``,
    else from the operator's parameter types).

    :raises LearningError: the domain has no operator of that name and arity.
    """
    try:
        op = domain.operator(failed_action.name)
    except KeyError:
        raise LearningError(
            f"cannot constrain {failed_action}: the domain has no operator {failed_action.name!r}"
        ) from None
    if len(op.parameters) != failed_action.arity:
        raise LearningError(
            f"cannot constrain {failed_action}: {op.name!r} takes {len(op.parameters)} "
            f"parameter(s), not {failed_action.arity}"
        )
    if not op.parameters:
        raise LearningError(
            f"cannot constrain {failed_action}: a nullary operator has one grounding only; "
            "remove it from the domain instead"
        )
    types = object_types or {}
    known = dict(domain.constants)
    for obj, (_, ptype) in zip(failed_action.args, op.parameters, strict=True):
        known.setdefault(obj, types.get(obj, ptype or OBJECT))
    operators = tuple(
        o.exclude(failed_action.args) if o.name == op.name else o for o in domain.operators
    )
    return Domain(
        domain.name,
        domain.types,
        domain.predicates,
        domain.functions,
        tuple(sorted(known.items())),
        operators,
    )
