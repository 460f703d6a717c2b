"""Print :class:`~cdi_plan.domain.Domain` and :class:`~cdi_plan.problem.Problem` values as PDDL.

The only module that constructs objects of the ``pddl`` package. Printing is canonical: the same
domain always gives the same text, and names go through a :class:`~cdi_plan.io.pddl_names.NameMap`
(valid, lower-case PDDL identifiers; clashes get a numeric suffix). A problem printed with the map
its domain was printed with refers to the same identifiers; objects, facts and fluents are sorted.
Reading what is printed here (:mod:`cdi_plan.io.pddl_read`) gives back an equal value.
"""

from __future__ import annotations

import os
import re
from fractions import Fraction

from pddl.action import Action
from pddl.core import Domain as PddlDomain
from pddl.logic import Constant, Predicate, Variable
from pddl.logic.base import And, Formula, Not
from pddl.logic.functions import (
    Assign,
    Decrease,
    FunctionExpression,
    Increase,
    NumericFunction,
    NumericValue,
    Plus,
    Times,
)
from pddl.logic.predicates import EqualTo
from pddl.requirements import Requirements

from cdi_plan.domain import OBJECT, Domain, Operator, Signature
from cdi_plan.io.files import write_text_atomic
from cdi_plan.io.pddl_names import TOTAL_COST, NameMap
from cdi_plan.io.pddl_numeric import COMPARISONS
from cdi_plan.model import Atom, Number, is_variable
from cdi_plan.numeric import Expr, NumericCondition, NumericEffect
from cdi_plan.problem import Problem

__all__ = [
    "domain_to_pddl",
    "domain_to_text",
    "format_number",
    "problem_to_text",
    "write_domain",
    "write_problem",
]

_COMPARATORS = {op: cls for cls, op in COMPARISONS.items()}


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
        pre += [Not(EqualTo(self.term(a, vt), self.term(b, vt))) for a, b in sorted(op.distinct)]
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
    if any(op.excluded or op.distinct for op in ops):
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


# ---- problems


def _ground_atom(atom: Atom, names: NameMap, kind: str = "predicate") -> str:
    parts = [names(kind, atom.name), *(names("object", a) for a in atom.args)]
    return f"({' '.join(parts)})"


def _problem_objects(problem: Problem, domain: Domain, names: NameMap) -> list[str]:
    constants = {c for c, _ in domain.constants}
    by_type: dict[str, list[str]] = {}
    for obj, typ in problem.objects:
        if obj not in constants:
            by_type.setdefault(typ, []).append(names("object", obj))
    lines = []
    for typ in sorted(by_type):
        objs = " ".join(sorted(by_type[typ]))
        printed = names("type", typ)  # 'object' prints as the domain's declared root, if any
        lines.append(f"{objs} - {printed}" if printed != OBJECT else objs)
    return lines


def _goal(problem: Problem, names: NameMap) -> str:
    goal = problem.goal
    parts = [_ground_atom(a, names) for a in sorted(goal.positive)]
    parts += [f"(not {_ground_atom(a, names)})" for a in sorted(goal.negative)]
    parts += [
        f"({c.op} {_ground_atom(c.fluent, names, 'function')} {format_number(c.value)})"
        for c in goal.numeric
    ]
    if len(parts) == 1:
        return parts[0]
    return f"(and {' '.join(parts)})"


def problem_to_text(problem: Problem, domain: Domain, names: NameMap | None = None) -> str:
    """Return the canonical PDDL text of ``problem`` for ``domain``, ending with a newline.

    When the domain has action costs the initial state sets ``(total-cost)`` to 0 and the metric
    is ``(:metric minimize (total-cost))``.
    """
    names = names if names is not None else NameMap()
    init = sorted(_ground_atom(a, names) for a in problem.init.facts)
    init += sorted(
        f"(= {_ground_atom(f, names, 'function')} {format_number(v)})"
        for f, v in problem.init.fluents.items()
    )
    costs = domain.has_costs or problem.metric == TOTAL_COST
    if costs:
        init.append(f"(= ({TOTAL_COST}) 0)")
    lines = [
        f"(define (problem {names('problem', problem.name)})",
        f"    (:domain {names('domain', domain.name)})",
    ]
    objects = _problem_objects(problem, domain, names)
    if objects:
        lines.append("    (:objects " + "\n        ".join(objects) + ")")
    lines.append("    (:init " + "\n        ".join(init) + ")" if init else "    (:init)")
    lines.append(f"    (:goal {_goal(problem, names)})")
    if costs:
        lines.append(f"    (:metric minimize ({TOTAL_COST}))")
    lines.append(")")
    return "\n".join(lines) + "\n"


def write_domain(
    path: str | os.PathLike[str], domain: Domain, names: NameMap | None = None
) -> NameMap:
    """Write ``domain`` as canonical PDDL, atomically; return the name map (pass it to problems).

    :raises InputError: the path cannot be written (:func:`~cdi_plan.io.files.write_text_atomic`).
    """
    names = names if names is not None else NameMap()
    write_text_atomic(path, domain_to_text(domain, names))
    return names


def write_problem(
    path: str | os.PathLike[str],
    problem: Problem,
    domain: Domain,
    names: NameMap | None = None,
) -> NameMap:
    """Write ``problem`` (for ``domain``) as canonical PDDL, atomically; return the name map."""
    names = names if names is not None else NameMap()
    write_text_atomic(path, problem_to_text(problem, domain, names))
    return names
