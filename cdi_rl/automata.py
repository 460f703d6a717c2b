"""Deterministic finite automata for LTLf formulas.

Two translators produce the same :class:`Automaton` type:

- :func:`chain_automaton` (and :func:`plan_automaton`): the exact, minimal DFA of a plan formula
  ``G(c) & F(l_1 & X F(… X F(l_k)))``: state ``i`` means "the first ``i`` checkpoints are
  reached", plus a rejecting sink when there is an invariant. Linear in the plan; no LTL tool.
- :func:`progression_automaton`: any formula, by progression; states are the progressed
  formulas, simplified and deduplicated, then merged by partition refinement (Moore) into the
  minimal DFA over the formula's atomic formulas.

A state is labelled by the formula the rest of the trace must satisfy; it accepts when that
formula holds on the empty trace. Edges carry propositional guards over the automaton's atomic
formulas; the guards out of a state are mutually exclusive and cover every letter.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass
from fractions import Fraction
from itertools import combinations

import numpy as np

from cdi_plan.exceptions import InputError
from cdi_rl.ltl import (
    FALSE,
    TRUE,
    And,
    Atomic,
    Compare,
    Formula,
    Letter,
    Not,
    Or,
    Prop,
    atomics,
    conj,
    disj,
    evaluate_now,
    holds_empty,
    normal_form,
    progress,
    simplify,
    to_str,
)
from cdi_rl.plan_ltl import PlanFormula, chain_suffixes

__all__ = [
    "Automaton",
    "Edge",
    "chain_automaton",
    "check_deterministic",
    "plan_automaton",
    "progression_automaton",
    "satisfiable_literals",
]


@dataclass(frozen=True, slots=True)
class Edge:
    """A transition ``source → target`` taken on letters that satisfy ``guard``."""

    source: int
    target: int
    guard: Formula


@dataclass(frozen=True, slots=True)
class Automaton:
    """A complete DFA over letters (symbolic states, or sets of true atomic formulas).

    :ivar atoms: the atomic formulas the guards read, in a fixed order (checked when a
        :class:`~cdi_rl.reward_machine.RewardMachine` compiles the guards).
    :ivar states: for each state, the formula the rest of the trace must satisfy.
    :ivar initial: the initial state.
    :ivar accepting: the accepting states.
    :ivar edges: the transitions, grouped by source state.
    """

    atoms: tuple[Atomic, ...]
    states: tuple[Formula, ...]
    initial: int
    accepting: frozenset[int]
    edges: tuple[Edge, ...]

    def __post_init__(self) -> None:
        n = len(self.states)
        if not 0 <= self.initial < n or any(not 0 <= u < n for u in self.accepting):
            raise ValueError("initial and accepting states must be state indices")
        for edge in self.edges:
            if not (0 <= edge.source < n and 0 <= edge.target < n):
                raise ValueError(f"edge {edge.source} -> {edge.target} leaves the automaton")

    @property
    def formula(self) -> Formula:
        """Return the formula the automaton recognises (its initial state's)."""
        return self.states[self.initial]

    def outgoing(self, state: int) -> tuple[Edge, ...]:
        """Return the edges leaving ``state``."""
        return tuple(e for e in self.edges if e.source == state)

    def successor(self, state: int, letter: Letter) -> int:
        """Return the state reached from ``state`` on ``letter``.

        :raises ValueError: no guard holds (the automaton is not complete).
        """
        for edge in self.outgoing(state):
            if evaluate_now(edge.guard, letter):
                return edge.target
        raise ValueError(f"no edge out of state {state} accepts the letter")

    def run(self, trace: Sequence[Letter]) -> list[int]:
        """Return the states visited on ``trace``, the initial state first."""
        visited = [self.initial]
        for letter in trace:
            visited.append(self.successor(visited[-1], letter))
        return visited

    def accepts(self, trace: Sequence[Letter]) -> bool:
        """Return whether the automaton accepts ``trace``."""
        return self.run(trace)[-1] in self.accepting

    def distances(self) -> tuple[int | None, ...]:
        """Return, per state, the fewest edges to an accepting state (``None``: unreachable)."""
        into: dict[int, list[int]] = {}
        for edge in self.edges:
            if edge.guard != FALSE:
                into.setdefault(edge.target, []).append(edge.source)
        dist: list[int | None] = [None] * len(self.states)
        queue = deque(sorted(self.accepting))
        for u in queue:
            dist[u] = 0
        while queue:
            v = queue.popleft()
            for u in into.get(v, ()):
                if dist[u] is None:
                    dist[u] = dist[v] + 1  # type: ignore[operator]
                    queue.append(u)
        return tuple(dist)

    def dead(self) -> frozenset[int]:
        """Return the states from which no accepting state can be reached."""
        return frozenset(u for u, d in enumerate(self.distances()) if d is None)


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
    inv = _literals(invariant, "the invariant")
    labels = [_literals(label, f"checkpoint {i}") for i, label in enumerate(checkpoints, 1)]
    for i, lits in enumerate(labels, 1):
        if not satisfiable_literals(inv + lits):
            label = to_str(checkpoints[i - 1])
            raise InputError(f"checkpoint {i} ({label}) can never hold with the invariant")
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


def check_deterministic(automaton: Automaton, max_atoms: int = 16) -> None:
    """Check that exactly one guard out of each state holds on every letter.

    Letters are the subsets of the atomic formulas each state's guards read.

    :raises ValueError: a letter satisfies no guard or several.
    """
    for u in range(len(automaton.states)):
        out = automaton.outgoing(u)
        own = sorted({a for e in out for a in atomics(e.guard)}, key=to_str)
        if len(own) > max_atoms:
            raise ValueError(f"state {u} reads {len(own)} atoms: more than max_atoms")
        for bits in range(1 << len(own)):
            letter = frozenset(a for t, a in enumerate(own) if bits >> t & 1)
            hits = [e.target for e in out if evaluate_now(e.guard, letter)]
            if len(hits) != 1:
                raise ValueError(f"state {u}: letter {set(map(to_str, letter))} -> {hits}")
