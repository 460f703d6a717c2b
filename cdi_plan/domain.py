"""Planning domains as immutable values: signatures, lifted operators, domains.

Lifted atoms reuse :class:`~cdi_plan.model.Atom`; arguments starting with ``?`` are the
operator's parameters, the others are domain constants. :mod:`cdi_plan.io.pddl_write` turns a
:class:`Domain` into PDDL.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field, replace
from fractions import Fraction

from cdi_plan.model import Atom, FluentMap, Number, State, is_variable
from cdi_plan.numeric import NumericCondition, NumericEffect

__all__ = ["OBJECT", "Domain", "Operator", "Signature", "ground", "substitute"]

OBJECT = "object"
"""The root type."""


@dataclass(frozen=True, slots=True, order=True)
class Signature:
    """A predicate or function symbol with the types of its arguments."""

    name: str
    types: tuple[str, ...] = ()

    @property
    def arity(self) -> int:
        """Return the number of arguments."""
        return len(self.types)


@dataclass(frozen=True, slots=True)
class Operator:
    """A lifted STRIPS operator with an optional action cost.

    :ivar name: the operator name.
    :ivar parameters: ``(variable, type)`` pairs; variables start with ``?``.
    :ivar precondition: lifted atoms that must be true.
    :ivar negative_precondition: lifted atoms that must be false.
    :ivar add: lifted atoms made true.
    :ivar delete: lifted atoms made false.
    :ivar cost: the action cost (``None``: no cost, i.e. 1 for a planner).
    :ivar excluded: groundings (one constant per parameter) ruled out by failed executions;
        printed as ``(not (= ?p obj))`` (or a conjunction of equalities for several parameters).
    :ivar numeric_precondition: numeric conditions over lifted fluents.
    :ivar numeric_effect: numeric effects, evaluated in the pre-state.
    :ivar distinct: pairs of parameter variables that must name different objects, printed as
        ``(not (= ?a ?b))`` (each pair sorted).
    """

    name: str
    parameters: tuple[tuple[str, str], ...] = ()
    precondition: frozenset[Atom] = frozenset()
    negative_precondition: frozenset[Atom] = frozenset()
    add: frozenset[Atom] = frozenset()
    delete: frozenset[Atom] = frozenset()
    cost: Number | None = None
    excluded: frozenset[tuple[str, ...]] = field(default_factory=frozenset)
    numeric_precondition: tuple[NumericCondition, ...] = ()
    numeric_effect: tuple[NumericEffect, ...] = ()
    distinct: frozenset[tuple[str, str]] = frozenset()

    @property
    def variables(self) -> tuple[str, ...]:
        """Return the parameter variables in order."""
        return tuple(v for v, _ in self.parameters)

    @property
    def effect_key(self) -> tuple[frozenset[Atom], frozenset[Atom]]:
        """Return ``(add, delete)``: operators with equal keys have identical effects."""
        return self.add, self.delete

    def constants(self) -> frozenset[str]:
        """Return the non-variable terms this operator mentions."""
        terms: set[str] = {c for g in self.excluded for c in g}
        for atoms in (self.precondition, self.negative_precondition, self.add, self.delete):
            for atom in atoms:
                terms.update(a for a in atom.args if not is_variable(a))
        for fluent in self.fluents():
            terms.update(a for a in fluent.args if not is_variable(a))
        return frozenset(terms)

    def fluents(self) -> frozenset[Atom]:
        """Return every lifted fluent of the numeric conditions and effects."""
        out: set[Atom] = set()
        for c in self.numeric_precondition:
            out |= c.expr.fluents()
        for e in self.numeric_effect:
            out |= e.expr.fluents() | {e.fluent}
        return frozenset(out)

    def with_cost(self, cost: Number | None) -> Operator:
        """Return a copy with another cost."""
        return replace(self, cost=cost)

    def exclude(self, grounding: tuple[str, ...]) -> Operator:
        """Return a copy that rules out one grounding."""
        return replace(self, excluded=self.excluded | {grounding})

    def binding(self, args: tuple[str, ...]) -> dict[str, str]:
        """Map the parameters to the given objects."""
        return dict(zip(self.variables, args, strict=True))

    def applicable(self, state: State, args: tuple[str, ...]) -> bool:
        """Return whether the grounding ``args`` is applicable in ``state``."""
        if args in self.excluded:
            return False
        b = self.binding(args)
        if any(b[x] == b[y] for x, y in self.distinct):
            return False
        return (
            all(ground(a, b) in state.facts for a in self.precondition)
            and not any(ground(a, b) in state.facts for a in self.negative_precondition)
            and all(c.substitute(b).holds(state.fluents) for c in self.numeric_precondition)
        )

    def apply(self, state: State, args: tuple[str, ...]) -> State:
        """Return the successor of ``state`` (delete, then add; numeric effects read ``state``).

        A numeric effect whose value is unknown makes its fluent unknown.
        """
        b = self.binding(args)
        facts = (state.facts - {ground(a, b) for a in self.delete}) | {
            ground(a, b) for a in self.add
        }
        if not self.numeric_effect:
            return State(frozenset(facts), state.fluents)
        values: dict[Atom, Number] = dict(state.fluents)
        for effect in self.numeric_effect:
            e = effect.substitute(b)
            new = e.new_value(state.fluents)
            if new is None:
                values.pop(e.fluent, None)
            else:
                values[e.fluent] = new.numerator if new.denominator == 1 else new
        return State(frozenset(facts), FluentMap(values))


def substitute(atom: Atom, mapping: Mapping[str, str]) -> Atom:
    """Replace the terms of ``atom`` found in ``mapping``; keep the others."""
    return Atom(atom.name, tuple(mapping.get(t, t) for t in atom.args))


ground = substitute
"""Ground a lifted atom under a parameter binding (alias of :func:`substitute`)."""


@dataclass(frozen=True, slots=True)
class Domain:
    """A typed STRIPS domain with action costs and numeric function symbols.

    :ivar name: the domain name.
    :ivar types: ``(type, parent)`` pairs; every type not listed has parent ``object``.
    :ivar predicates: the predicate signatures.
    :ivar functions: the numeric function signatures (``total-cost`` is added on output when
        an operator has a cost).
    :ivar constants: ``(name, type)`` pairs.
    :ivar operators: the operators.
    """

    name: str
    types: tuple[tuple[str, str], ...] = ()
    predicates: tuple[Signature, ...] = ()
    functions: tuple[Signature, ...] = ()
    constants: tuple[tuple[str, str], ...] = ()
    operators: tuple[Operator, ...] = ()

    def operator(self, name: str) -> Operator:
        """Return the operator called ``name``.

        :raises KeyError: there is none.
        """
        for op in self.operators:
            if op.name == name:
                return op
        raise KeyError(name)

    def with_operators(self, operators: Iterable[Operator]) -> Domain:
        """Return a copy with other operators."""
        return replace(self, operators=tuple(operators))

    @property
    def has_costs(self) -> bool:
        """Return whether some operator carries a cost."""
        return any(op.cost is not None for op in self.operators)

    @property
    def is_numeric(self) -> bool:
        """Return whether some operator has numeric conditions or effects."""
        return any(op.numeric_precondition or op.numeric_effect for op in self.operators)


def as_fraction(value: Number) -> Fraction:
    """Return ``value`` as a :class:`Fraction`."""
    return Fraction(value)
