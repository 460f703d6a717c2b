"""Convert parsed ``pddl`` library objects into our ``Domain`` and ``Problem`` values.

Supported: ``:strips``, ``:typing``, ``:negative-preconditions``, ``:equality`` (only as the
exclusion ``(not (= ?p obj))`` of a whole grounding), ``:action-costs`` (``(increase
(total-cost) n)``), ``:numeric-fluents`` (function declarations and values; polynomial action
conditions and ``increase``/``decrease``/``assign`` effects, :mod:`cdi_plan.io.pddl_numeric`),
numeric goal comparisons of a fluent with a constant. Everything else raises
:class:`UnsupportedFeature` naming the feature.
"""

from __future__ import annotations

from collections.abc import Iterable
from fractions import Fraction
from typing import Any

from pddl.action import Action
from pddl.core import Domain as PddlDomain
from pddl.core import Problem as PddlProblem
from pddl.logic import Constant, Predicate, Variable
from pddl.logic.base import And, Formula, Not
from pddl.logic.functions import EqualTo as NumEqualTo
from pddl.logic.functions import Increase, NumericFunction, NumericValue
from pddl.logic.predicates import EqualTo

from cdi_plan.domain import OBJECT, Domain, Operator, Signature
from cdi_plan.io.pddl_names import TOTAL_COST
from cdi_plan.io.pddl_numeric import (
    COMPARISONS,
    NumericReadError,
    is_numeric_condition,
    is_numeric_effect,
    read_condition,
    read_effect,
)
from cdi_plan.model import Atom, FluentMap, Number, State
from cdi_plan.numeric import NumericCondition, NumericEffect
from cdi_plan.problem import Comparator, Comparison, Goal, Metric, Problem

__all__ = ["UnsupportedFeature", "convert_domain", "convert_problem"]

_MIRROR: dict[Comparator, Comparator] = {"<": ">", "<=": ">=", ">": "<", ">=": "<=", "=": "="}


class UnsupportedFeature(Exception):
    """A PDDL construct the symbolic model cannot represent; the message names it."""


def _feature(what: object) -> str:
    return type(what).__name__


def _type_of(tags: Iterable[str], where: str) -> str:
    names = sorted(str(t) for t in tags)
    if len(names) > 1:
        raise UnsupportedFeature(f"'either' types ({' '.join(names)}) in {where}")
    return names[0] if names else OBJECT


def _term(term: Any) -> str:
    if isinstance(term, Variable):
        return f"?{term.name}"
    if isinstance(term, Constant):
        return str(term.name)
    raise UnsupportedFeature(f"term {term} ({_feature(term)})")


def _atom(pred: Predicate | NumericFunction) -> Atom:
    return Atom(str(pred.name), tuple(_term(t) for t in pred.terms))


def _conjuncts(formula: Formula | None) -> list[Formula]:
    if formula is None:
        return []
    if isinstance(formula, And):
        return [f for op in formula.operands for f in _conjuncts(op)]
    return [formula]


def _number(value: NumericValue) -> Number:
    raw = value.value
    frac = Fraction(str(raw)) if isinstance(raw, float) else Fraction(raw)
    return frac.numerator if frac.denominator == 1 else frac


class _ActionReader:
    """Read one ``:action`` into an :class:`Operator`."""

    def __init__(self, action: Action) -> None:
        self.action = action
        self.where = f"action {action.name!r}"
        self.params = tuple(
            (f"?{v.name}", _type_of(v.type_tags, self.where)) for v in action.parameters
        )
        self.pre: set[Atom] = set()
        self.neg: set[Atom] = set()
        self.excluded: set[tuple[str, ...]] = set()
        self.distinct: set[tuple[str, str]] = set()
        self.add: set[Atom] = set()
        self.delete: set[Atom] = set()
        self.cost: Number | None = None
        self.numeric_pre: list[NumericCondition] = []
        self.numeric_eff: list[NumericEffect] = []

    def operator(self) -> Operator:
        for cond in _conjuncts(self.action.precondition):
            self.condition(cond)
        for eff in _conjuncts(self.action.effect):
            self.effect(eff)
        return Operator(
            str(self.action.name),
            self.params,
            frozenset(self.pre),
            frozenset(self.neg),
            frozenset(self.add),
            frozenset(self.delete - self.add),  # delete-then-add: an added atom stays true
            self.cost,
            frozenset(self.excluded),
            numeric_precondition=tuple(sorted(self.numeric_pre, key=str)),
            numeric_effect=tuple(sorted(self.numeric_eff, key=str)),
            distinct=frozenset(self.distinct),
        )

    def condition(self, cond: Formula) -> None:
        if isinstance(cond, Predicate):
            self.pre.add(_atom(cond))
        elif isinstance(cond, Not) and isinstance(cond.argument, Predicate):
            self.neg.add(_atom(cond.argument))
        elif (
            isinstance(cond, Not)
            and isinstance(cond.argument, EqualTo)
            and self.between(cond.argument)
        ):
            pair = sorted((_term(cond.argument.left), _term(cond.argument.right)))
            self.distinct.add((pair[0], pair[1]))
        elif isinstance(cond, Not) and isinstance(cond.argument, EqualTo | And):
            self.excluded.add(self.exclusion(cond.argument))
        elif is_numeric_condition(cond):
            self.numeric_pre.append(self.numeric(read_condition, cond))
        else:
            raise UnsupportedFeature(f"precondition {cond} ({_feature(cond)}) in {self.where}")

    def between(self, eq: EqualTo) -> bool:
        """Return whether ``eq`` equates two parameters (``(= ?a ?b)``)."""
        variables = {v for v, _ in self.params}
        return _term(eq.left) in variables and _term(eq.right) in variables

    def exclusion(self, formula: Formula) -> tuple[str, ...]:
        """Read ``(= ?p obj)`` or a conjunction of one equality per parameter."""
        eqs = _conjuncts(formula)
        binding: dict[str, str] = {}
        for eq in eqs:
            if not isinstance(eq, EqualTo):
                break
            var, const = (_term(eq.left), _term(eq.right))
            if not var.startswith("?"):
                var, const = const, var
            if not var.startswith("?") or const.startswith("?"):
                break
            binding[var] = const
        variables = [v for v, _ in self.params]
        if len(binding) != len(eqs) or sorted(binding) != sorted(variables):
            raise UnsupportedFeature(
                f"equality (not {formula}) in {self.where}: only the exclusion of a whole "
                "grounding, (not (= ?p obj)) or (not (and (= ?p1 o1) ...)) over every "
                "parameter, or of two parameters, (not (= ?a ?b)), is supported"
            )
        return tuple(binding[v] for v in variables)

    def effect(self, eff: Any) -> None:
        if isinstance(eff, Predicate):
            self.add.add(_atom(eff))
        elif isinstance(eff, Not) and isinstance(eff.argument, Predicate):
            self.delete.add(_atom(eff.argument))
        elif self.is_cost(eff):
            self.cost = (self.cost or 0) + _number(eff.operands[1])
        elif is_numeric_effect(eff) and eff.operands[0].name != TOTAL_COST:
            self.numeric_eff.append(self.numeric(read_effect, eff))
        else:
            raise UnsupportedFeature(f"effect {eff} ({_feature(eff)}) in {self.where}")

    def numeric(self, read: Any, item: Any) -> Any:
        try:
            return read(item, _term)
        except NumericReadError as e:
            raise UnsupportedFeature(f"{e} in {self.where}") from e

    @staticmethod
    def is_cost(eff: Any) -> bool:
        if not isinstance(eff, Increase):
            return False
        target, amount = eff.operands
        return (
            isinstance(target, NumericFunction)
            and target.name == TOTAL_COST
            and isinstance(amount, NumericValue)
        )


def _signature(pred: Predicate | NumericFunction, kind: str) -> Signature:
    where = f"{kind} {pred.name!r}"
    types = []
    for t in pred.terms:
        types.append(_type_of(t.type_tags, where) if isinstance(t, Variable) else OBJECT)
    return Signature(str(pred.name), tuple(types))


def convert_domain(pd: PddlDomain) -> Domain:
    """Return our :class:`Domain` of a parsed ``pddl`` domain.

    :raises UnsupportedFeature: it uses a construct the model cannot represent.
    """
    if pd.derived_predicates:
        raise UnsupportedFeature(":derived predicates")
    parents = {str(t): str(parent) if parent else OBJECT for t, parent in pd.types.items()}
    for parent in list(parents.values()):
        parents.setdefault(parent, OBJECT)  # a parent used but not declared itself
    parents.pop(OBJECT, None)
    types = tuple(sorted(parents.items()))
    constants = tuple(
        sorted((str(c.name), str(c.type_tag) if c.type_tag else OBJECT) for c in pd.constants)
    )
    predicates = tuple(sorted(_signature(p, "predicate") for p in pd.predicates))
    functions = tuple(
        sorted(_signature(f, "function") for f in pd.functions if f.name != TOTAL_COST)
    )
    operators = tuple(
        sorted((_ActionReader(a).operator() for a in pd.actions), key=lambda o: o.name)
    )
    return Domain(str(pd.name), types, predicates, functions, constants, operators)


def _init_item(item: Any, facts: set[Atom], fluents: dict[Atom, Number]) -> None:
    if isinstance(item, Predicate):
        facts.add(_atom(item))
        return
    if isinstance(item, NumEqualTo):
        target, value = item.operands
        if isinstance(target, NumericFunction) and isinstance(value, NumericValue):
            if target.name != TOTAL_COST:
                fluents[_atom(target)] = _number(value)
            return
    raise UnsupportedFeature(f"initial-state element {item} ({_feature(item)})")


def _goal_item(item: Formula, pos: set[Atom], neg: set[Atom], numeric: list[Comparison]) -> None:
    if isinstance(item, Predicate):
        pos.add(_atom(item))
    elif isinstance(item, Not) and isinstance(item.argument, Predicate):
        neg.add(_atom(item.argument))
    elif type(item) in COMPARISONS:
        left, right = item.operands
        op = COMPARISONS[type(item)]
        if isinstance(left, NumericValue) and isinstance(right, NumericFunction):
            left, right = right, left
            op = _MIRROR[op]
        if not (isinstance(left, NumericFunction) and isinstance(right, NumericValue)):
            raise UnsupportedFeature(
                f"goal {item}: only a comparison of a fluent with a number is supported"
            )
        numeric.append(Comparison(_atom(left), op, _number(right)))
    else:
        raise UnsupportedFeature(f"goal {item} ({_feature(item)})")


def _metric(pp: PddlProblem) -> Metric | None:
    metric = pp.metric
    if metric is None:
        return None
    expr = metric.expression
    if metric.optimization == "minimize" and isinstance(expr, NumericFunction):
        if expr.name == TOTAL_COST:
            return "total-cost"
    raise UnsupportedFeature(f"metric {metric}: only (:metric minimize (total-cost)) is supported")


def convert_problem(pp: PddlProblem) -> Problem:
    """Return our :class:`Problem` of a parsed ``pddl`` problem.

    :raises UnsupportedFeature: it uses a construct the model cannot represent.
    """
    objects = [(str(o.name), str(o.type_tag) if o.type_tag else OBJECT) for o in pp.objects]
    facts: set[Atom] = set()
    fluents: dict[Atom, Number] = {}
    for item in pp.init:
        _init_item(item, facts, fluents)
    pos: set[Atom] = set()
    neg: set[Atom] = set()
    numeric: list[Comparison] = []
    for item in _conjuncts(pp.goal):
        _goal_item(item, pos, neg, numeric)
    goal = Goal(frozenset(pos), frozenset(neg), tuple(sorted(numeric)))
    init = State(frozenset(facts), FluentMap(fluents))
    return Problem.build(str(pp.name), str(pp.domain_name), objects, init, goal, _metric(pp))
