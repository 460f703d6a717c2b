"""Formula progression and the simplifying constructors it relies on.

``progress(φ, x)`` is the formula the rest of the trace must satisfy after reading the letter
``x``: for every letter ``x`` and trace ``w``, ``holds(φ, x·w) == holds(progress(φ, x), w)``
(with the end-of-trace value of the empty trace, see :mod:`cdi_rl.ltl.semantics`). Strong next
progresses to ``φ & F true`` ("and the trace goes on"), weak next to ``φ | G false`` ("or the
trace ends here").

:func:`conj`, :func:`disj` and :func:`neg` build simplified formulas: nested ``&``/``|``
flattened, constants folded, duplicates removed, arguments sorted, ``p & !p`` folded to
``false``, negation pushed inwards (``!X φ = WX !φ``, ``!F φ = G !φ``; ``!(φ U ψ)`` stays).
:func:`normal_form` goes further: the minimal disjunctive normal form over *units* (atomic
formulas, their negations and temporal subformulas), contradictory and absorbed cubes removed.
There are finitely many such forms over the finitely many units progression can reach, so
progression to normal forms always terminates.
"""

from __future__ import annotations

from collections.abc import Iterable

from cdi_rl.ltl.ast import (
    FALSE,
    TRUE,
    Always,
    And,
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
)
from cdi_rl.ltl.semantics import Letter, evaluate_atomic
from cdi_rl.ltl.syntax import to_str

__all__ = ["ALIVE", "END", "conj", "disj", "neg", "normal_form", "progress", "simplify"]

ALIVE = Eventually(TRUE)
"""``F true``: the trace has at least one more position."""
END = Always(FALSE)
"""``G false``: the trace has ended."""


def neg(formula: Formula) -> Formula:
    """Return the simplified negation of ``formula``."""
    if isinstance(formula, Const):
        return Const(not formula.value)
    if isinstance(formula, Not):
        return formula.arg
    if isinstance(formula, And):
        return disj(neg(a) for a in formula.args)
    if isinstance(formula, Or):
        return conj(neg(a) for a in formula.args)
    if isinstance(formula, Implies):
        return conj((formula.left, neg(formula.right)))
    if isinstance(formula, Next):
        return WeakNext(neg(formula.arg))
    if isinstance(formula, WeakNext):
        return Next(neg(formula.arg))
    if isinstance(formula, Eventually):
        return Always(neg(formula.arg))
    if isinstance(formula, Always):
        return Eventually(neg(formula.arg))
    return Not(formula)


def conj(args: Iterable[Formula]) -> Formula:
    """Return the simplified conjunction of ``args`` (``true`` when there are none)."""
    return _junction(args, And, absorbing=False)


def disj(args: Iterable[Formula]) -> Formula:
    """Return the simplified disjunction of ``args`` (``false`` when there are none)."""
    return _junction(args, Or, absorbing=True)


def _junction(args: Iterable[Formula], kind: type[And] | type[Or], absorbing: bool) -> Formula:
    flat: dict[Formula, None] = {}
    for arg in args:
        for item in arg.args if isinstance(arg, kind) else (arg,):
            if isinstance(item, Const):
                if item.value is absorbing:
                    return item
                continue
            flat[item] = None
    for item in flat:
        if not isinstance(item, Not) and Not(item) in flat:
            return Const(absorbing)
    if not flat:
        return Const(not absorbing)
    if len(flat) == 1:
        return next(iter(flat))
    return kind(tuple(sorted(flat, key=to_str)))


def simplify(formula: Formula) -> Formula:
    """Return ``formula`` rebuilt with the simplifying constructors (an equivalent formula)."""
    if isinstance(formula, Not):
        return neg(simplify(formula.arg))
    if isinstance(formula, And):
        return conj(simplify(a) for a in formula.args)
    if isinstance(formula, Or):
        return disj(simplify(a) for a in formula.args)
    if isinstance(formula, Implies):
        return disj((neg(simplify(formula.left)), simplify(formula.right)))
    if isinstance(formula, Next | WeakNext | Eventually | Always):
        return type(formula)(simplify(formula.arg))
    if isinstance(formula, Until):
        return Until(simplify(formula.left), simplify(formula.right))
    return formula


def progress(formula: Formula, letter: Letter) -> Formula:
    """Return the formula the rest of the trace must satisfy once ``letter`` has been read."""
    if isinstance(formula, Const):
        return formula
    if isinstance(formula, Prop | Compare):
        return TRUE if evaluate_atomic(formula, letter) else FALSE
    if isinstance(formula, Not):
        return neg(progress(formula.arg, letter))
    if isinstance(formula, And):
        return conj(progress(a, letter) for a in formula.args)
    if isinstance(formula, Or):
        return disj(progress(a, letter) for a in formula.args)
    if isinstance(formula, Implies):
        return disj((neg(progress(formula.left, letter)), progress(formula.right, letter)))
    if isinstance(formula, Next):
        return conj((formula.arg, ALIVE))
    if isinstance(formula, WeakNext):
        return disj((formula.arg, END))
    if isinstance(formula, Eventually):
        return disj((progress(formula.arg, letter), formula))
    if isinstance(formula, Always):
        return conj((progress(formula.arg, letter), formula))
    now = progress(formula.right, letter)
    return disj((now, conj((progress(formula.left, letter), formula))))


_Cube = frozenset[Formula]


def normal_form(formula: Formula) -> Formula:
    """Return an equivalent disjunction of conjunctions of units, canonically ordered.

    Cubes holding a unit and its negation, or both ``F true`` and ``G false``, are dropped;
    a cube that contains another one is absorbed.
    """
    cubes = _dnf(formula)
    kept = [c for c in cubes if not any(other < c for other in cubes)]
    return disj(conj(sorted(c, key=to_str)) for c in kept)


def _dnf(formula: Formula) -> set[_Cube]:
    if isinstance(formula, Const):
        return {frozenset()} if formula.value else set()
    if isinstance(formula, Or):
        return set().union(*(_dnf(a) for a in formula.args))
    if isinstance(formula, And):
        cubes: set[_Cube] = {frozenset()}
        for arg in formula.args:
            cubes = {c | d for c in cubes for d in _dnf(arg) if _consistent(c | d)}
        return cubes
    if isinstance(formula, Implies):
        return _dnf(disj((neg(formula.left), formula.right)))
    if isinstance(formula, Not) and isinstance(formula.arg, Not | And | Or | Implies | Const):
        return _dnf(neg(formula.arg))
    return {frozenset({formula})}


def _consistent(cube: _Cube) -> bool:
    if ALIVE in cube and END in cube:
        return False
    return not any(isinstance(u, Not) and u.arg in cube for u in cube)
