"""The exact translator for plan formulas: the minimal chain DFA, and literal satisfiability."""

from __future__ import annotations

from collections.abc import Sequence
from fractions import Fraction

from cdi_plan.exceptions import InputError
from cdi_rl.automata.core import Automaton, Edge
from cdi_rl.ltl import FALSE, TRUE, And, Atomic, Compare, Formula, Not, Or, Prop, to_str
from cdi_rl.ltl.plan import PlanFormula, chain_suffixes

__all__ = ["chain_automaton", "plan_automaton", "satisfiable_literals"]


def plan_automaton(plan: PlanFormula) -> Automaton:
    """Return the minimal DFA of a plan formula; see :func:`chain_automaton`."""
    return chain_automaton(plan.checkpoints, plan.invariant)


def chain_automaton(checkpoints: Sequence[Formula], invariant: Formula = TRUE) -> Automaton:
    """Return the minimal DFA of ``chain_formula(checkpoints, invariant)``.

    State ``i`` (``0 ≤ i ≤ k``) means the first ``i`` checkpoints are reached; from ``i < k`` a
    letter satisfying the invariant and ``l_{i+1}`` advances to ``i + 1``, one satisfying the
    invariant but not ``l_{i+1}`` stays; state ``k`` accepts and stays while the invariant holds.
    With an invariant, a letter violating it leads to the rejecting sink ``k + 1``. The earliest
    match is always safe (a subsequence matched greedily), so the DFA is exact; it is minimal
    because every checkpoint is satisfiable together with the invariant.

    :param checkpoints: conjunctions of literals (atomic formulas and their negations).
    :param invariant: ``true`` or a conjunction of literals.
    :raises InputError: a checkpoint or the invariant is not a conjunction of literals, or a
        checkpoint cannot hold together with the invariant.
    """
    inv, labels = _checked_literals(checkpoints, invariant)
    k = len(checkpoints)
    order: dict[Atomic, None] = dict.fromkeys(a for a, _ in inv)
    for lits in labels:
        order.update(dict.fromkeys(a for a, _ in lits))
    states = chain_suffixes(checkpoints, invariant)
    keep = [_formula(lit) for lit in inv]
    broken = _disjunction([_formula((a, not pos)) for a, pos in inv])
    sink = k + 1 if inv else None
    edges: list[Edge] = []
    for i, lits in enumerate(labels):
        missed = _disjunction([_formula((a, not pos)) for a, pos in lits])
        edges.append(Edge(i, i, _conjunction([*keep, missed])))
        edges.append(Edge(i, i + 1, _conjunction([*keep, *map(_formula, lits)])))
        if sink is not None:
            edges.append(Edge(i, sink, broken))
    edges.append(Edge(k, k, _conjunction(keep)))
    if sink is not None:
        states.append(FALSE)
        edges += [Edge(k, sink, broken), Edge(sink, sink, TRUE)]
    return Automaton(tuple(order), tuple(states), 0, frozenset({k}), tuple(edges))


def _checked_literals(
    checkpoints: Sequence[Formula], invariant: Formula
) -> tuple[list[_Literal], list[list[_Literal]]]:
    """Return the literals of the invariant and of each checkpoint, each satisfiable with it."""
    inv = _literals(invariant, "the invariant")
    labels = [_literals(label, f"checkpoint {i}") for i, label in enumerate(checkpoints, 1)]
    for i, lits in enumerate(labels, 1):
        if not satisfiable_literals(inv + lits):
            label = to_str(checkpoints[i - 1])
            raise InputError(f"checkpoint {i} ({label}) can never hold with the invariant")
    return inv, labels


def _formula(literal: tuple[Atomic, bool]) -> Formula:
    return literal[0] if literal[1] else Not(literal[0])


def _conjunction(items: list[Formula]) -> Formula:
    unique = tuple(dict.fromkeys(items))
    return TRUE if not unique else unique[0] if len(unique) == 1 else And(unique)


def _disjunction(items: list[Formula]) -> Formula:
    unique = tuple(dict.fromkeys(items))
    return FALSE if not unique else unique[0] if len(unique) == 1 else Or(unique)


_Literal = tuple[Atomic, bool]


def _literals(formula: Formula, what: str) -> list[_Literal]:
    """Return ``formula`` as a list of literals, or raise when it is not a conjunction of them."""
    if formula == TRUE:
        return []
    items = formula.args if isinstance(formula, And) else (formula,)
    out: list[_Literal] = []
    for item in items:
        if isinstance(item, Prop | Compare):
            out.append((item, True))
        elif isinstance(item, Not) and isinstance(item.arg, Prop | Compare):
            out.append((item.arg, False))
        else:
            raise InputError(f"{what} must be a conjunction of literals, not {to_str(formula)}")
    return out


def satisfiable_literals(literals: Sequence[_Literal]) -> bool:
    """Return whether some symbolic state satisfies every ``(atomic, positive)`` literal.

    Exact over the rationals: a fluent with no positive comparison can be unknown (which makes
    every comparison on it false); otherwise its value must lie in the intersection of the
    constraints, negated comparisons read as their complements.
    """
    polarity: dict[Prop, bool] = {}
    bounds: dict[object, list[tuple[str, Fraction]]] = {}
    positive_fluents = {a.fluent for a, pos in literals if isinstance(a, Compare) and pos}
    for atomic, positive in literals:
        if isinstance(atomic, Prop):
            if polarity.setdefault(atomic, positive) != positive:
                return False
        elif atomic.fluent in positive_fluents:
            op = atomic.op if positive else _COMPLEMENT[atomic.op]
            bounds.setdefault(atomic.fluent, []).append((op, Fraction(atomic.value)))
    return all(_feasible(constraints) for constraints in bounds.values())


_COMPLEMENT = {"<": ">=", "<=": ">", "=": "!=", "!=": "=", ">=": "<", ">": "<="}


def _feasible(constraints: list[tuple[str, Fraction]]) -> bool:
    lo: tuple[Fraction, bool] | None = None  # (value, strict)
    hi: tuple[Fraction, bool] | None = None
    holes = {v for op, v in constraints if op == "!="}
    for op, v in constraints:
        if op in (">", ">=", "=") and (lo is None or v > lo[0] or (v == lo[0] and op == ">")):
            lo = (v, op == ">")
        if op in ("<", "<=", "=") and (hi is None or v < hi[0] or (v == hi[0] and op == "<")):
            hi = (v, op == "<")
    if lo is None or hi is None:
        return True  # unbounded on a side: infinitely many values avoid the finite holes
    if lo[0] > hi[0] or (lo[0] == hi[0] and (lo[1] or hi[1])):
        return False
    return lo[0] != hi[0] or lo[0] not in holes
