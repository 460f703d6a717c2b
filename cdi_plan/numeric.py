"""Numeric expressions, conditions and effects over fluents: exact, immutable values.

An expression is a sum of monomials with rational coefficients; a monomial is a product of at
most two fluent atoms (none: the constant term). Lifted fluents have ``?variables``.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from fractions import Fraction
from typing import Literal

from cdi_plan.model import Atom, Number

__all__ = ["Comparator", "Expr", "Monomial", "NumericCondition", "NumericEffect"]

Monomial = tuple[Atom, ...]
"""A product of fluents, sorted; ``()`` is the constant 1."""
Comparator = Literal[">=", ">", "<=", "<", "="]
EffectKind = Literal["increase", "decrease", "assign"]

_HOLDS = {
    ">=": lambda v: v >= 0,
    ">": lambda v: v > 0,
    "<=": lambda v: v <= 0,
    "<": lambda v: v < 0,
    "=": lambda v: v == 0,
}


@dataclass(frozen=True, slots=True)
class Expr:
    """``sum(coefficient * product of fluents)``, canonical: sorted, no zero coefficients."""

    terms: tuple[tuple[Monomial, Fraction], ...] = ()

    @staticmethod
    def of(items: Iterable[tuple[Monomial, Number]]) -> Expr:
        """Build a canonical expression, adding up equal monomials."""
        acc: dict[Monomial, Fraction] = {}
        for mono, coef in items:
            key = tuple(sorted(mono))
            acc[key] = acc.get(key, Fraction(0)) + Fraction(coef)
        return Expr(tuple(sorted((m, c) for m, c in acc.items() if c != 0)))

    @staticmethod
    def constant(value: Number) -> Expr:
        """Return the constant expression ``value``."""
        return Expr.of([((), value)])

    def evaluate(self, values: Mapping[Atom, Number]) -> Fraction | None:
        """Return the value, or ``None`` when a fluent is unknown."""
        total = Fraction(0)
        for mono, coef in self.terms:
            product = Fraction(coef)
            for f in mono:
                v = values.get(f)
                if v is None:
                    return None
                product *= v
            total += product
        return total

    def fluents(self) -> frozenset[Atom]:
        """Return every fluent the expression mentions."""
        return frozenset(f for mono, _ in self.terms for f in mono)

    def substitute(self, mapping: Mapping[str, str]) -> Expr:
        """Rename terms of the fluents (ground a lifted expression, or lift a ground one)."""
        return Expr.of(
            (tuple(Atom(f.name, tuple(mapping.get(a, a) for a in f.args)) for f in mono), c)
            for mono, c in self.terms
        )

    def scaled(self, factor: Number) -> Expr:
        """Return ``factor * self``."""
        return Expr.of((m, c * factor) for m, c in self.terms)

    def __add__(self, other: Expr) -> Expr:
        return Expr.of([*self.terms, *other.terms])

    def __neg__(self) -> Expr:
        return self.scaled(-1)

    def __bool__(self) -> bool:
        return bool(self.terms)

    def __str__(self) -> str:
        return " + ".join(f"{c}*{'*'.join(map(str, m)) or '1'}" for m, c in self.terms) or "0"


@dataclass(frozen=True, slots=True, order=True)
class NumericCondition:
    """``expr OP 0``, e.g. ``value(?c) + 1 - max_int <= 0``."""

    expr: Expr
    op: Comparator

    def holds(self, values: Mapping[Atom, Number]) -> bool:
        """Return whether the condition holds (false when a fluent is unknown)."""
        v = self.expr.evaluate(values)
        return v is not None and bool(_HOLDS[self.op](v))

    def substitute(self, mapping: Mapping[str, str]) -> NumericCondition:
        """Rename the terms of its fluents."""
        return NumericCondition(self.expr.substitute(mapping), self.op)

    def __str__(self) -> str:
        return f"{self.expr} {self.op} 0"


@dataclass(frozen=True, slots=True, order=True)
class NumericEffect:
    """``(increase f expr)``, ``(decrease f expr)`` or ``(assign f expr)``.

    ``expr`` is evaluated in the pre-state.
    """

    fluent: Atom
    kind: EffectKind
    expr: Expr

    def new_value(self, values: Mapping[Atom, Number]) -> Fraction | None:
        """Return the fluent's value after the effect, or ``None`` if something is unknown."""
        v = self.expr.evaluate(values)
        if v is None:
            return None
        if self.kind == "assign":
            return v
        old = values.get(self.fluent)
        if old is None:
            return None
        return old + v if self.kind == "increase" else old - v

    def substitute(self, mapping: Mapping[str, str]) -> NumericEffect:
        """Rename the terms of its fluents."""
        f = self.fluent
        return NumericEffect(
            Atom(f.name, tuple(mapping.get(a, a) for a in f.args)),
            self.kind,
            self.expr.substitute(mapping),
        )

    def __str__(self) -> str:
        return f"({self.kind} {self.fluent} {self.expr})"
