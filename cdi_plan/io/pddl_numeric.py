"""Read numeric conditions and effects of ``pddl`` actions as exact :mod:`cdi_plan.numeric` values.

The inverse of the numeric printing of :mod:`cdi_plan.io.pddl_write`: a comparison
``(OP left right)`` becomes ``left - right OP 0``; ``(increase f e)``, ``(decrease f e)`` and
``(assign f e)`` become effects, a ``decrease`` read as an ``increase`` by ``-e`` (the printer
writes an all-negative increase as a decrease). Expressions are sums of products of fluents and
numbers; division only by a constant. Numbers are exact (``0.1`` is ``1/10``).
"""

from __future__ import annotations

from collections.abc import Callable
from fractions import Fraction
from typing import Any

from pddl.logic.base import Not
from pddl.logic.functions import (
    Assign,
    Decrease,
    Divide,
    GreaterEqualThan,
    GreaterThan,
    Increase,
    LesserEqualThan,
    LesserThan,
    Minus,
    NumericFunction,
    NumericValue,
    Plus,
    Times,
    UnaryMinus,
)
from pddl.logic.functions import EqualTo as NumEqualTo

from cdi_plan.model import Atom
from cdi_plan.numeric import Comparator, Expr, NumericCondition, NumericEffect

__all__ = [
    "COMPARISONS",
    "NumericReadError",
    "is_numeric_condition",
    "is_numeric_effect",
    "read_condition",
    "read_effect",
]

COMPARISONS: dict[type, Comparator] = {
    GreaterEqualThan: ">=",
    GreaterThan: ">",
    LesserEqualThan: "<=",
    LesserThan: "<",
    NumEqualTo: "=",
}
"""The ``pddl`` comparison classes and the comparator each one stands for."""
_NEGATED: dict[Comparator, Comparator] = {">=": "<", ">": "<=", "<=": ">", "<": ">="}


class NumericReadError(Exception):
    """A numeric construct outside what the model represents; the message names it."""


def _fluent(f: NumericFunction, term: Any, name: Callable[[str], str] = str) -> Atom:
    return Atom(name(str(f.name)), tuple(term(t) for t in f.terms))


def _times(a: Expr, b: Expr) -> Expr:
    return Expr.of((ma + mb, ca * cb) for ma, ca in a.terms for mb, cb in b.terms)


def read_expr(e: Any, term: Any, name: Callable[[str], str] = str) -> Expr:
    """Return the exact sum of monomials of a ``pddl`` numeric expression.

    :param term: maps a ``pddl`` term to our string (``?x`` or an object).
    :param name: maps a function name to ours (the evaluator lower-cases).
    :raises NumericReadError: a construct that is not a polynomial (division by a fluent).
    """
    if isinstance(e, NumericValue):
        return Expr.constant(Fraction(str(e.value)))
    if isinstance(e, NumericFunction):
        return Expr.of([((_fluent(e, term, name),), 1)])
    if isinstance(e, UnaryMinus):
        return -read_expr(e.operand, term, name)
    if not isinstance(e, Plus | Minus | Times | Divide):
        raise NumericReadError(f"numeric expression {e} ({type(e).__name__})")
    parts = [read_expr(x, term, name) for x in e.operands]
    if isinstance(e, Plus):
        return Expr.of(t for p in parts for t in p.terms)
    if isinstance(e, Minus):
        if len(parts) == 1:
            return -parts[0]
        return parts[0] + Expr.of(t for p in parts[1:] for t in (-p).terms)
    if isinstance(e, Times):
        product = Expr.constant(1)
        for p in parts:
            product = _times(product, p)
        return product
    result = parts[0]
    for p in parts[1:]:
        if len(p.terms) != 1 or p.terms[0][0] != ():
            raise NumericReadError(f"division by a non-constant in {e}")
        result = result.scaled(1 / p.terms[0][1])
    return result


def is_numeric_condition(cond: Any) -> bool:
    """Return whether ``cond`` is a numeric comparison, possibly negated."""
    inner = cond.argument if isinstance(cond, Not) else cond
    return type(inner) in COMPARISONS


def read_condition(cond: Any, term: Any) -> NumericCondition:
    """Return ``left - right OP 0`` for ``(OP left right)`` or its negation.

    :raises NumericReadError: ``(not (= ...))`` (a disequality is not a conjunction of
        comparisons), or a non-polynomial expression.
    """
    negated = isinstance(cond, Not)
    comparison = cond.argument if negated else cond
    op = COMPARISONS[type(comparison)]
    if negated:
        if op == "=":
            raise NumericReadError(f"numeric disequality {cond}")
        op = _NEGATED[op]
    left, right = (read_expr(x, term) for x in comparison.operands)
    return NumericCondition(left + -right, op)


def is_numeric_effect(eff: Any) -> bool:
    """Return whether ``eff`` is an ``increase``, ``decrease`` or ``assign`` effect."""
    return isinstance(eff, Increase | Decrease | Assign)


def read_effect(eff: Any, term: Any) -> NumericEffect:
    """Return the numeric effect of ``(increase|decrease|assign f e)``.

    :raises NumericReadError: the target is not a fluent, or ``e`` is not a polynomial.
    """
    target, value = eff.operands
    if not isinstance(target, NumericFunction):
        raise NumericReadError(f"numeric effect {eff} on a non-fluent")
    expr = read_expr(value, term)
    fluent = _fluent(target, term)
    if isinstance(eff, Decrease):
        return NumericEffect(fluent, "increase", -expr)
    return NumericEffect(fluent, "increase" if isinstance(eff, Increase) else "assign", expr)
