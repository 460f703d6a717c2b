"""Finite-trace (LTLf) semantics.

A trace is a sequence of letters; a letter is a symbolic :class:`~cdi_plan.model.State` or a set
of the atomic formulas that are true. On a trace ``π = π_0 … π_{n-1}``, at position ``i < n``
(De Giacomo & Vardi, 2013): ``X φ`` needs ``i + 1 < n`` and ``φ`` at ``i + 1``; ``WX φ`` needs
``i + 1 = n`` or ``φ`` at ``i + 1``; ``F``, ``G`` and ``U`` quantify over ``i … n-1``.

The empty trace is given the value of the *end of a trace* (position ``n``): atomic formulas,
``X``, ``F`` and ``U`` are false there, ``WX`` and ``G`` true, and ``!``, ``&``, ``|``, ``->``
classical. With it, a formula holds on ``x·w`` exactly when its progression through ``x`` holds
on ``w`` (see :mod:`cdi_rl.ltl.progression`), so an automaton state accepts when its formula
holds on the empty trace.
"""

from __future__ import annotations

from collections.abc import Sequence, Set

from cdi_plan.model import State
from cdi_rl.ltl.ast import (
    COMPARISONS,
    Always,
    And,
    Atomic,
    Compare,
    Const,
    Eventually,
    Formula,
    Implies,
    Next,
    Not,
    Or,
    Prop,
    Until,
    WeakNext,
    subformulas,
)

__all__ = ["Letter", "evaluate_atomic", "evaluate_now", "holds", "holds_empty"]

Letter = State | Set[Atomic]
"""One position of a trace: a symbolic state, or the set of atomic formulas true there."""


def evaluate_atomic(atomic: Atomic, letter: Letter) -> bool:
    """Return whether an atomic formula is true in one letter.

    A comparison on a fluent the state does not know is false (and so is its value in a letter
    given as a set that does not contain it).
    """
    if not isinstance(letter, State):
        return atomic in letter
    if isinstance(atomic, Prop):
        return atomic.atom in letter.facts
    value = letter.fluents.get(atomic.fluent)
    return value is not None and COMPARISONS[atomic.op](value, atomic.value)


def evaluate_now(formula: Formula, letter: Letter) -> bool:
    """Evaluate a propositional formula (no temporal operator) in one letter.

    :raises ValueError: ``formula`` has a temporal operator.
    """
    if isinstance(formula, Const):
        return formula.value
    if isinstance(formula, Prop | Compare):
        return evaluate_atomic(formula, letter)
    if isinstance(formula, Not):
        return not evaluate_now(formula.arg, letter)
    if isinstance(formula, And):
        return all(evaluate_now(a, letter) for a in formula.args)
    if isinstance(formula, Or):
        return any(evaluate_now(a, letter) for a in formula.args)
    if isinstance(formula, Implies):
        return not evaluate_now(formula.left, letter) or evaluate_now(formula.right, letter)
    raise ValueError(f"{type(formula).__name__} is temporal: a guard must be propositional")


def holds_empty(formula: Formula) -> bool:
    """Return whether ``formula`` holds on the empty trace (at the end of a trace)."""
    if isinstance(formula, Const):
        return formula.value
    if isinstance(formula, Not):
        return not holds_empty(formula.arg)
    if isinstance(formula, And):
        return all(holds_empty(a) for a in formula.args)
    if isinstance(formula, Or):
        return any(holds_empty(a) for a in formula.args)
    if isinstance(formula, Implies):
        return not holds_empty(formula.left) or holds_empty(formula.right)
    return isinstance(formula, WeakNext | Always)


def holds(formula: Formula, trace: Sequence[Letter], position: int = 0) -> bool:
    """Return whether ``formula`` holds on ``trace`` from ``position`` on.

    Each subformula is evaluated once per position, backwards: ``O(|formula| · len(trace))``.

    :param formula: any LTLf formula.
    :param trace: the letters; an empty trace (or ``position == len(trace)``) is the end of a
        trace, see the module documentation.
    :param position: where to evaluate, ``0 ≤ position ≤ len(trace)``.
    :raises ValueError: ``position`` is out of range.
    """
    n = len(trace)
    if not 0 <= position <= n:
        raise ValueError(f"position {position} is outside a trace of length {n}")
    values: dict[Formula, list[bool]] = {}
    for sub in subformulas(formula):
        if sub not in values:
            values[sub] = _column(sub, trace, values)
    return values[formula][position]


def _column(sub: Formula, trace: Sequence[Letter], values: dict[Formula, list[bool]]) -> list[bool]:
    """Return the truth of ``sub`` at positions ``0 … n`` (``n`` is the end of the trace)."""
    n = len(trace)
    if isinstance(sub, Prop | Compare):
        return [evaluate_atomic(sub, letter) for letter in trace] + [False]
    if isinstance(sub, Const):
        return [sub.value] * (n + 1)
    if isinstance(sub, Not):
        return [not v for v in values[sub.arg]]
    if isinstance(sub, And):
        return [all(col) for col in zip(*(values[a] for a in sub.args), strict=True)]
    if isinstance(sub, Or):
        return [any(col) for col in zip(*(values[a] for a in sub.args), strict=True)]
    if isinstance(sub, Implies):
        left, right = values[sub.left], values[sub.right]
        return [not a or b for a, b in zip(left, right, strict=True)]
    return _temporal_column(sub, n, values)


def _temporal_column(sub: Formula, n: int, values: dict[Formula, list[bool]]) -> list[bool]:
    out = [isinstance(sub, WeakNext | Always)] * (n + 1)  # the value at the end of a trace
    if isinstance(sub, Next | WeakNext):
        arg = values[sub.arg]
        for i in range(n):
            out[i] = arg[i + 1] if i + 1 < n else isinstance(sub, WeakNext)
    elif isinstance(sub, Eventually | Always):
        arg, want_all = values[sub.arg], isinstance(sub, Always)
        for i in range(n - 1, -1, -1):
            out[i] = (arg[i] and out[i + 1]) if want_all else (arg[i] or out[i + 1])
    elif isinstance(sub, Until):
        left, right = values[sub.left], values[sub.right]
        for i in range(n - 1, -1, -1):
            out[i] = right[i] or (left[i] and out[i + 1])
    return out
