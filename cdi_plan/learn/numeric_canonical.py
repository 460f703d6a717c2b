"""Learned numeric preconditions in canonical form: one orientation, two bounds as an equality.

``e >= 0`` and ``-e <= 0`` are the same condition (:func:`orientation_key`); a lower and an
upper bound on the same expression are one equality (:func:`merge_equalities`), e.g.
``(= (x ?a) (x ?t))``.
"""

from __future__ import annotations

from cdi_plan.numeric import Expr, NumericCondition

__all__ = ["merge_equalities", "orientation_key"]


def merge_equalities(conds: list[NumericCondition]) -> list[NumericCondition]:
    """Merge ``e >= 0`` and ``e <= 0`` into ``e = 0`` (``(= (x ?a) (x ?t))``)."""
    upper = {orientation_key(c)[0] for c in conds if orientation_key(c)[1] == "<="}
    lower = {orientation_key(c)[0] for c in conds if orientation_key(c)[1] == ">="}
    both = upper & lower
    out = [c for c in conds if orientation_key(c)[0] not in both]
    for expr in sorted(both, key=str):
        out.append(NumericCondition(expr, "="))
    return out


def orientation_key(cond: NumericCondition) -> tuple[Expr, str]:
    """Identify ``e >= 0`` with ``-e <= 0``."""
    flip = {">=": "<=", "<=": ">=", ">": "<", "<": ">", "=": "="}
    neg = (-cond.expr, flip[cond.op])
    return min((cond.expr, cond.op), neg, key=lambda k: (str(k[0]), k[1]))
