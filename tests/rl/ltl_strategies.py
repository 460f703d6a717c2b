"""Hypothesis strategies and an independent reference semantics for LTLf tests."""

from __future__ import annotations

from collections.abc import Sequence
from itertools import product

from hypothesis import strategies as st

from cdi_plan.model import Atom
from cdi_rl.ltl import (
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
)

A, B, C = Prop(Atom("a")), Prop(Atom("b")), Prop(Atom("c"))
ON = Prop(Atom("on", ("can", "table")))
LOW = Compare(Atom("level", ("tank",)), "<=", 1)

SMALL_ATOMS: tuple[Atomic, ...] = (A, B, C)


def formulas(atoms: Sequence[Formula] = SMALL_ATOMS, max_leaves: int = 8) -> st.SearchStrategy:
    """Return a strategy for formulas over ``atoms`` (and the constants)."""
    leaves = st.sampled_from([*atoms, Const(True), Const(False)])

    def extend(inner: st.SearchStrategy) -> st.SearchStrategy:
        pairs = st.tuples(inner, inner)
        return st.one_of(
            inner.map(Not),
            inner.map(Next),
            inner.map(WeakNext),
            inner.map(Eventually),
            inner.map(Always),
            pairs.map(lambda p: And(p)),
            pairs.map(lambda p: Or(p)),
            st.tuples(inner, inner, inner).map(lambda p: And(p)),
            pairs.map(lambda p: Implies(*p)),
            pairs.map(lambda p: Until(*p)),
        )

    return st.recursive(leaves, extend, max_leaves=max_leaves)


def traces(atoms: Sequence[Atomic] = SMALL_ATOMS, max_len: int = 5) -> st.SearchStrategy:
    """Return a strategy for traces of letters (sets of true atoms)."""
    letter = st.frozensets(st.sampled_from(list(atoms)))
    return st.lists(letter, max_size=max_len)


def all_traces(atoms: Sequence[Atomic], max_len: int = 5):
    """Yield every trace over ``atoms`` of length at most ``max_len``."""
    letters = [
        frozenset(a for a, on in zip(atoms, bits, strict=True) if on)
        for bits in product((False, True), repeat=len(atoms))
    ]
    for n in range(max_len + 1):
        yield from product(letters, repeat=n)


def reference(f: Formula, trace: Sequence[frozenset], i: int = 0) -> bool:
    """Evaluate by the textbook quantifier definitions (position ``len(trace)`` = end)."""
    n = len(trace)
    if isinstance(f, Const):
        return f.value
    if isinstance(f, Prop | Compare):
        return i < n and f in trace[i]
    if isinstance(f, Not):
        return not reference(f.arg, trace, i)
    if isinstance(f, And):
        return all(reference(a, trace, i) for a in f.args)
    if isinstance(f, Or):
        return any(reference(a, trace, i) for a in f.args)
    if isinstance(f, Implies):
        return not reference(f.left, trace, i) or reference(f.right, trace, i)
    if isinstance(f, Next):
        return i + 1 < n and reference(f.arg, trace, i + 1)
    if isinstance(f, WeakNext):
        return i + 1 >= n or reference(f.arg, trace, i + 1)
    if isinstance(f, Eventually):
        return any(reference(f.arg, trace, j) for j in range(i, n))
    if isinstance(f, Always):
        return all(reference(f.arg, trace, j) for j in range(i, n))
    assert isinstance(f, Until)
    return any(
        reference(f.right, trace, j) and all(reference(f.left, trace, k) for k in range(i, j))
        for j in range(i, n)
    )
