"""The general translator: any LTLf formula to its minimal DFA, by progression."""

from __future__ import annotations

from itertools import combinations

import numpy as np

from cdi_plan.exceptions import InputError
from cdi_rl.automata.core import Automaton, Edge
from cdi_rl.ltl import (
    Atomic,
    Formula,
    Not,
    atomics,
    conj,
    disj,
    holds_empty,
    normal_form,
    progress,
    simplify,
)

__all__ = ["progression_automaton"]


def progression_automaton(
    formula: Formula, *, max_atoms: int = 12, max_states: int = 10_000, minimize: bool = True
) -> Automaton:
    """Translate any LTLf formula into a DFA by progression.

    States are the formulas :func:`~cdi_rl.ltl.progress` reaches from ``formula``, put in
    :func:`~cdi_rl.ltl.normal_form` and deduplicated; with ``minimize`` they are merged into
    the minimal DFA over letters that are any subset of the formula's atomic formulas.
    Cost: ``O(states · 2^atoms)``.

    :raises InputError: more than ``max_atoms`` atomic formulas or ``max_states`` states.
    """
    atoms = atomics(formula)
    if len(atoms) > max_atoms:
        raise InputError(
            f"{len(atoms)} atomic formulas exceed max_atoms={max_atoms}: the progression "
            "translator enumerates letters; use chain_automaton for plan formulas"
        )
    states, rows = _explore(normal_form(simplify(formula)), atoms, max_states)
    accepting = np.array([holds_empty(s) for s in states], dtype=bool)
    classes = _refine(rows, accepting) if minimize else np.arange(len(states))
    return _build(atoms, states, rows, accepting, classes)


def _explore(
    start: Formula, atoms: tuple[Atomic, ...], max_states: int
) -> tuple[list[Formula], np.ndarray]:
    """Return the reachable progressed formulas and their successor table over ``2^k`` letters."""
    k = len(atoms)
    letters = np.arange(1 << k, dtype=np.int64)
    index = {start: 0}
    states, rows = [start], []
    for psi in states:  # grows while we iterate: breadth first
        own = set(atomics(psi))
        rel = [j for j, a in enumerate(atoms) if a in own]
        targets = []
        for bits in range(1 << len(rel)):
            letter = frozenset(atoms[j] for t, j in enumerate(rel) if bits >> t & 1)
            nxt = normal_form(progress(psi, letter))
            if nxt not in index:
                if len(states) >= max_states:
                    raise InputError(f"progression reached more than max_states={max_states}")
                index[nxt] = len(states)
                states.append(nxt)
            targets.append(index[nxt])
        projected = np.zeros_like(letters)
        for t, j in enumerate(rel):
            projected |= ((letters >> j) & 1) << t
        rows.append(np.asarray(targets, dtype=np.int64)[projected])
    return states, np.stack(rows)


def _refine(rows: np.ndarray, accepting: np.ndarray) -> np.ndarray:
    """Return the Myhill-Nerode class of each state, numbered in order of first state."""
    classes = _renumber(accepting.astype(np.int64))
    while True:
        signature = np.column_stack([classes, classes[rows]])
        _, inverse = np.unique(signature, axis=0, return_inverse=True)
        refined = _renumber(inverse.reshape(-1))
        if refined.max() == classes.max():
            return refined
        classes = refined


def _renumber(labels: np.ndarray) -> np.ndarray:
    first: dict[int, int] = {}
    return np.array([first.setdefault(int(x), len(first)) for x in labels], dtype=np.int64)


def _build(
    atoms: tuple[Atomic, ...],
    states: list[Formula],
    rows: np.ndarray,
    accepting: np.ndarray,
    classes: np.ndarray,
) -> Automaton:
    count = int(classes.max()) + 1
    reps = [int(np.flatnonzero(classes == c)[0]) for c in range(count)]
    edges: list[Edge] = []
    for c, rep in enumerate(reps):
        cubes: dict[int, list[_Cube]] = {}
        _cubes(classes[rows[rep]], atoms, len(atoms) - 1, {}, cubes)
        edges += [Edge(c, t, _guard(cubes[t])) for t in sorted(cubes)]
    accept = frozenset(c for c, rep in enumerate(reps) if accepting[rep])
    return Automaton(atoms, tuple(states[r] for r in reps), 0, accept, tuple(edges))


_Cube = dict[Atomic, bool]


def _cubes(
    row: np.ndarray,
    atoms: tuple[Atomic, ...],
    bit: int,
    path: _Cube,
    out: dict[int, list[_Cube]],
) -> None:
    """Collect, per target, the cubes of a reduced decision tree over the letters of ``row``."""
    if (row == row[0]).all():
        out.setdefault(int(row[0]), []).append(path)
        return
    half = len(row) // 2
    low, high = row[:half], row[half:]
    if np.array_equal(low, high):
        _cubes(low, atoms, bit - 1, path, out)
        return
    _cubes(low, atoms, bit - 1, {**path, atoms[bit]: False}, out)
    _cubes(high, atoms, bit - 1, {**path, atoms[bit]: True}, out)


def _guard(cubes: list[_Cube]) -> Formula:
    """Return the disjunction of disjoint cubes, merging pairs that differ in one literal."""
    merged = True
    while merged:
        merged = False
        for i, j in combinations(range(len(cubes)), 2):
            joined = _join(cubes[i], cubes[j])
            if joined is not None:
                cubes = [c for t, c in enumerate(cubes) if t not in (i, j)] + [joined]
                merged = True
                break
    return disj(conj(a if pos else Not(a) for a, pos in c.items()) for c in cubes)


def _join(a: _Cube, b: _Cube) -> _Cube | None:
    """Return the cube ``a | b`` when the two differ in the polarity of exactly one atom."""
    if a.keys() != b.keys():
        return None
    differ = [x for x in a if a[x] != b[x]]
    if len(differ) != 1:
        return None
    return {x: v for x, v in a.items() if x != differ[0]}
