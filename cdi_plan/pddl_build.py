"""Build `pddl` library objects from :class:`~cdi_plan.domain.Domain` values, and back.

This is the only module that constructs objects of the ``pddl`` package. Printing is canonical:
the same domain always gives the same text, and names are sanitised into valid PDDL identifiers
(``[a-z][-_a-z0-9]*``, lower case since PDDL is case-insensitive; clashes get a numeric suffix).
"""

from __future__ import annotations

import re
from collections.abc import Iterable
from fractions import Fraction

from pddl.action import Action
from pddl.core import Domain as PddlDomain
from pddl.logic import Constant, Predicate, Variable
from pddl.logic.base import And, Formula, Not
from pddl.logic.functions import (
    Assign,
    Decrease,
    FunctionExpression,
    GreaterEqualThan,
    GreaterThan,
    Increase,
    LesserEqualThan,
    LesserThan,
    NumericFunction,
    NumericValue,
    Plus,
    Times,
)
from pddl.logic.functions import EqualTo as NumericEqualTo
from pddl.logic.predicates import EqualTo
from pddl.requirements import Requirements

from cdi_plan.domain import OBJECT, Domain, Operator, Signature
from cdi_plan.model import Atom, Number, is_variable
from cdi_plan.numeric import Expr, NumericCondition, NumericEffect

__all__ = ["NameMap", "domain_to_pddl", "domain_to_text", "format_number"]

_VALID = re.compile(r"^[a-z][-_a-z0-9]*$")
_RESERVED = frozenset(
    {
        "and",
        "or",
        "not",
        "imply",
        "forall",
        "exists",
        "when",
        "either",
        "define",
        "domain",
        "problem",
        "increase",
        "decrease",
        "assign",
        "scale-up",
        "scale-down",
        "total-cost",
        "number",
        "object",
    }
)
TOTAL_COST = "total-cost"
ROOT_TYPE = "entity"
"""The declared root type of typed domains, parent of every other type."""
_COMPARATORS = {
    ">=": GreaterEqualThan,
    ">": GreaterThan,
    "<=": LesserEqualThan,
    "<": LesserThan,
    "=": NumericEqualTo,
}


class NameMap:
    """An injective map from arbitrary names to valid PDDL identifiers.

    Each kind of name (``type``, ``predicate``, ``object``, ...) maps its names on its own, but
    the identifiers are unique across kinds (variables excepted), since unified-planning refuses
    a type and an object of the same name. A name keeps its identifier once given, so callers
    register the names users see most (objects, predicates, actions) before types.
    """

    def __init__(self) -> None:
        self._maps: dict[str, dict[str, str]] = {}
        self._used: dict[str, set[str]] = {"variable": set(), "": {OBJECT}}
        self.root: str = OBJECT
        """The identifier of the root type: ``object``, or a declared ``entity`` in a typed
        domain (the ``pddl`` parser rejects ``?x - object``, and an untyped variable in a typed
        list would take the next variable's type)."""

    def __call__(self, kind: str, name: str) -> str:
        """Return the identifier of ``name`` in namespace ``kind``."""
        table = self._maps.setdefault(kind, {})
        if name in table:
            return table[name]
        if kind == "type" and name == OBJECT:
            return self.root
        if kind == "function" and name == TOTAL_COST:
            return TOTAL_COST  # the action-costs fluent keeps its name: problems set it
        used = self._used["variable" if kind == "variable" else ""]
        base = _sanitise(name)
        if base in _RESERVED and kind != "variable":
            base += "_"
        candidate, i = base, 1
        while candidate in used:
            i += 1
            candidate = f"{base}-{i}" if kind != "type" else f"{base}-type{'' if i == 2 else i}"
        table[name] = candidate
        used.add(candidate)
        return candidate

    def declare_root(self) -> str:
        """Make the root type a declared ``entity`` type (once) and return its identifier."""
        if self.root == OBJECT:
            self.root = self("type", ROOT_TYPE)
        return self.root

    def renamed(self) -> dict[str, dict[str, str]]:
        """Return, per namespace, the names that had to change."""
        return {
            kind: {k: v for k, v in table.items() if k != v}
            for kind, table in self._maps.items()
            if any(k != v for k, v in table.items())
        }


def _sanitise(name: str) -> str:
    text = name.lower()
    if _VALID.match(text):
        return text
    text = re.sub(r"[^-_a-z0-9]", "_", text)
    if not text or not text[0].isalpha():
        text = "n" + text
    return text


def format_number(value: Number) -> str:
    """Print an exact number: integers plainly, others as a decimal with up to 6 places."""
    frac = Fraction(value)
    if frac.denominator == 1:
        return str(frac.numerator)
    text = f"{float(frac):.6f}".rstrip("0").rstrip(".")
    return text if text not in ("-0", "") else "0"


def _numeric_value(value: Number) -> NumericValue:
    frac = Fraction(value)
    if frac.denominator == 1 or abs(frac) >= 10**6:  # a float that large prints as 1e+16
        return NumericValue(round(frac))
    return NumericValue(float(format_number(frac)))


class _Builder:
    """Translate one domain, sharing a :class:`NameMap` and the type of every constant."""

    def __init__(self, domain: Domain, names: NameMap) -> None:
        self.domain = domain
        self.names = names
        self.constant_types = dict(domain.constants)
        self.typed = bool(_used_types(domain))
        if self.typed:
            names.declare_root()

    def type_name(self, t: str) -> str:
        return self.names("type", t)

    def term(self, term: str, var_types: dict[str, str]) -> Variable | Constant:
        if is_variable(term):
            ident = self.names("variable", term[1:])
            return Variable(ident, self._tags(var_types.get(term, OBJECT)))
        ctype = self.constant_types.get(term, OBJECT)
        tags = self._tags(ctype)
        return Constant(self.names("object", term), tags[0] if tags else None)

    def _tags(self, t: str) -> list[str]:
        """Return the type tags of type ``t``.

        The root type is the declared ``entity`` in a typed domain (see :attr:`NameMap.root`) and
        left out in an untyped one.
        """
        if t == OBJECT:
            return [self.names.root] if self.typed else []
        return [self.type_name(t)]

    def atom(self, atom: Atom, var_types: dict[str, str]) -> Predicate:
        terms = [self.term(t, var_types) for t in atom.args]
        return Predicate(self.names("predicate", atom.name), *terms)

    def signature(self, sig: Signature, kind: str) -> Predicate | NumericFunction:
        terms = [
            Variable(f"x{i}" if t == OBJECT else f"{self.type_name(t)}{i}", self._tags(t))
            for i, t in enumerate(sig.types, 1)
        ]
        name = self.names(kind, sig.name)
        return Predicate(name, *terms) if kind == "predicate" else NumericFunction(name, *terms)

    def fluent(self, atom: Atom, var_types: dict[str, str]) -> NumericFunction:
        terms = [self.term(t, var_types) for t in atom.args]
        return NumericFunction(self.names("function", atom.name), *terms)

    def expr(self, expr: Expr, vt: dict[str, str]) -> FunctionExpression:
        """Return the PDDL expression of ``expr`` (``0`` when empty)."""
        parts: list[FunctionExpression] = []
        for mono, coef in sorted(expr.terms, key=lambda t: (not t[0], t[0])):  # constant last
            factors: list[FunctionExpression] = [self.fluent(f, vt) for f in mono]
            if not factors or coef != 1:
                factors.insert(0, _numeric_value(coef))
            parts.append(factors[0] if len(factors) == 1 else Times(*factors))
        if not parts:
            return _numeric_value(0)
        return parts[0] if len(parts) == 1 else Plus(*parts)

    def condition(self, cond: NumericCondition, vt: dict[str, str]) -> Formula:
        """Print ``expr OP 0`` as ``(OP positive-terms negated-negative-terms)``."""
        left = Expr(tuple((m, c) for m, c in cond.expr.terms if c > 0))
        right = Expr(tuple((m, -c) for m, c in cond.expr.terms if c < 0))
        cls = _COMPARATORS[cond.op]
        return cls(self.expr(left, vt), self.expr(right, vt))

    def effect(self, eff: NumericEffect, vt: dict[str, str]) -> Formula:
        """Print an effect, as ``decrease`` when every coefficient of an increase is negative."""
        target, expr, kind = self.fluent(eff.fluent, vt), eff.expr, eff.kind
        if kind != "assign" and expr.terms and all(c < 0 for _, c in expr.terms):
            expr, kind = -expr, "decrease" if kind == "increase" else "increase"
        cls = {"increase": Increase, "decrease": Decrease, "assign": Assign}[kind]
        return cls(target, self.expr(expr, vt))

    def exclusion(self, op: Operator, grounding: tuple[str, ...], vt: dict[str, str]) -> Formula:
        eqs = [
            EqualTo(self.term(v, vt), self.term(c, vt))
            for v, c in zip(op.variables, grounding, strict=True)
        ]
        return Not(eqs[0] if len(eqs) == 1 else And(*eqs))

    def action(self, op: Operator) -> Action:
        vt = dict(op.parameters)
        params = [self.term(v, vt) for v, _ in op.parameters]
        pre: list[Formula] = [self.atom(a, vt) for a in sorted(op.precondition)]
        pre += [Not(self.atom(a, vt)) for a in sorted(op.negative_precondition)]
        pre += [self.condition(c, vt) for c in sorted(op.numeric_precondition, key=str)]
        pre += [self.exclusion(op, g, vt) for g in sorted(op.excluded) if g]
        eff: list[Formula] = [self.atom(a, vt) for a in sorted(op.add)]
        eff += [Not(self.atom(a, vt)) for a in sorted(op.delete - op.add)]
        eff += [self.effect(e, vt) for e in sorted(op.numeric_effect, key=str)]
        if self.domain.has_costs and not _counts_cost(op):
            cost = op.cost if op.cost is not None else 1
            eff.append(Increase(NumericFunction(TOTAL_COST), _numeric_value(cost)))
        return Action(
            self.names("action", op.name),
            params,
            precondition=And(*pre) if len(pre) != 1 else pre[0],
            effect=And(*eff) if len(eff) != 1 else eff[0],
        )


def _counts_cost(op: Operator) -> bool:
    """Return whether ``op`` has its own numeric effect on ``total-cost`` (a fluent of the data)."""
    return any(e.fluent.name == TOTAL_COST and not e.fluent.args for e in op.numeric_effect)


def _declares_cost(domain: Domain) -> bool:
    """Return whether the domain needs ``(total-cost)``: action costs or a ``total-cost`` fluent."""
    return domain.has_costs or any(f.name == TOTAL_COST and not f.types for f in domain.functions)


def _requirements(domain: Domain) -> set[Requirements]:
    reqs = {Requirements.STRIPS, Requirements.TYPING}
    ops = domain.operators
    if any(op.negative_precondition for op in ops):
        reqs.add(Requirements.NEG_PRECONDITION)
    if any(op.excluded for op in ops):
        reqs |= {Requirements.EQUALITY, Requirements.NEG_PRECONDITION}
    if _declares_cost(domain):
        reqs.add(Requirements.ACTION_COSTS)
    if domain.functions or domain.is_numeric:
        reqs.add(Requirements.NUMERIC_FLUENTS)
    return reqs


def domain_to_pddl(domain: Domain, names: NameMap | None = None) -> PddlDomain:
    """Return the ``pddl`` library object of ``domain`` (names sanitised through ``names``)."""
    names = names if names is not None else NameMap()
    _register(domain, names)
    b = _Builder(domain, names)
    used_types = _used_types(domain)
    parents = dict(domain.types)
    types: dict[str, str | None] = {
        b.type_name(t): b.type_name(parents.get(t, OBJECT))
        for t in sorted(used_types | set(parents))
        if t != OBJECT
    }
    if types:
        types[names.root] = None
    functions: dict[NumericFunction, None] = {
        b.signature(f, "function"): None for f in domain.functions if f.name != TOTAL_COST
    }
    if _declares_cost(domain):
        functions[NumericFunction(TOTAL_COST)] = None
    actions = [b.action(op) for op in sorted(domain.operators, key=lambda o: o.name)]
    return PddlDomain(
        names("domain", domain.name),
        requirements=_requirements(domain),
        types=types,
        constants=[b.term(c, {}) for c, _ in sorted(domain.constants)],
        predicates=[b.signature(p, "predicate") for p in domain.predicates],
        functions=functions,
        actions=actions,
    )


def _register(domain: Domain, names: NameMap) -> None:
    """Give constants, predicates, functions and actions their names before types."""
    for c, _ in sorted(domain.constants):
        names("object", c)
    for sig in domain.predicates:
        names("predicate", sig.name)
    for sig in domain.functions:
        names("function", sig.name)
    for op in sorted(domain.operators, key=lambda o: o.name):
        names("action", op.name)


def _used_types(domain: Domain) -> set[str]:
    used: set[str] = set()
    for sig in (*domain.predicates, *domain.functions):
        used.update(sig.types)
    for op in domain.operators:
        used.update(t for _, t in op.parameters)
    used.update(t for _, t in domain.constants)
    for t, parent in domain.types:
        used.update((t, parent))
    used.discard(OBJECT)
    return used


def domain_to_text(domain: Domain, names: NameMap | None = None) -> str:
    """Return the canonical PDDL text of ``domain``, ending with a newline."""
    return tidy(str(domain_to_pddl(domain, names)))


def tidy(text: str) -> str:
    """Even out the spacing of the ``pddl`` formatter's output; end with a newline."""
    text = re.sub(r"\) {2,}\(", ") (", text)
    text = re.sub(r"^\s+\(:action", "    (:action", text, flags=re.M)
    return "\n".join(line.rstrip() for line in text.splitlines()) + "\n"


def atoms_text(atoms: Iterable[Atom]) -> list[str]:
    """Return the PDDL strings of ``atoms``, sorted."""
    return sorted(str(a) for a in atoms)
