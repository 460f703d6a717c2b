"""Compile propositional guards into fast tests on label bit masks.

A guard is put in disjunctive normal form; each cube becomes a pair ``(must, must_not)`` of bit
masks, and the guard holds on a mask ``m`` when some cube has ``m & must == must`` and
``m & must_not == 0``.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from cdi_rl.ltl import And, Atomic, Compare, Const, Formula, Implies, Not, Or, Prop, neg, to_str

__all__ = [
    "CompiledGuard",
    "CubeTable",
    "Cubes",
    "compile_cubes",
    "compile_guard",
    "dnf_masks",
    "guard_cubes",
]

CompiledGuard = Callable[[int], bool]
"""A guard as a test on a label bit mask."""


def dnf_masks(guard: Formula, index: Mapping[Atomic, int]) -> list[tuple[int, int]]:
    """Return the cubes of ``guard`` as ``(must, must_not)`` masks, contradictory ones dropped.

    :raises ValueError: ``guard`` is temporal or reads an atom missing from ``index``.
    """
    if isinstance(guard, Const):
        return [(0, 0)] if guard.value else []
    if isinstance(guard, Prop | Compare):
        if guard not in index:
            raise ValueError(f"guard atom {to_str(guard)} is not one of the machine's atoms")
        return [(1 << index[guard], 0)]
    if isinstance(guard, Not):
        if isinstance(guard.arg, Prop | Compare):
            return [(0, must) for must, _ in dnf_masks(guard.arg, index)]
        return dnf_masks(neg(guard.arg), index)
    if isinstance(guard, Or):
        return [c for arg in guard.args for c in dnf_masks(arg, index)]
    if isinstance(guard, Implies):
        return dnf_masks(Or((neg(guard.left), guard.right)), index)
    if isinstance(guard, And):
        cubes = [(0, 0)]
        for arg in guard.args:
            cubes = [
                (p1 | p2, n1 | n2)
                for p1, n1 in cubes
                for p2, n2 in dnf_masks(arg, index)
                if not (p1 | p2) & (n1 | n2)
            ]
        return cubes
    raise ValueError(f"{type(guard).__name__} is temporal: a guard must be propositional")


Cubes = tuple[tuple[int, int], ...]
"""A guard in disjunctive normal form: ``(must, must_not)`` mask pairs."""


def guard_cubes(guard: Formula, index: Mapping[Atomic, int]) -> Cubes:
    """Return the cubes of ``guard`` (literal-only guards take a fast path)."""
    return tuple(_literal_cubes(guard, index) or dnf_masks(guard, index))


def compile_cubes(cubes: Cubes) -> CompiledGuard:
    """Return a test on label masks that holds when some cube does."""
    if cubes == ((0, 0),):
        return lambda mask: True
    if len(cubes) == 1:
        must, must_not = cubes[0]
        return lambda mask: mask & must == must and not mask & must_not
    return lambda mask: any(mask & p == p and not mask & n for p, n in cubes)


def compile_guard(guard: Formula, index: Mapping[Atomic, int]) -> CompiledGuard:
    """Return a test on label masks equivalent to ``guard``."""
    return compile_cubes(guard_cubes(guard, index))


def _literal_cubes(guard: Formula, index: Mapping[Atomic, int]) -> list[tuple[int, int]] | None:
    """Return the cubes of a conjunction or disjunction of literals directly, else ``None``."""
    items = guard.args if isinstance(guard, And | Or) else (guard,)
    if isinstance(guard, And) and isinstance(items[-1], Or):  # a chain's "stay" guard
        head = _literal_cubes(And(items[:-1]) if len(items) > 2 else items[0], index)
        tail = _literal_cubes(items[-1], index)
        if head is None or tail is None or len(head) != 1:
            return None
        p, n = head[0]
        return [(p | p2, n | n2) for p2, n2 in tail if not (p | p2) & (n | n2)]
    must = must_not = 0
    cubes: list[tuple[int, int]] = []
    for item in items:
        positive = not isinstance(item, Not)
        atomic = item if positive else item.arg  # type: ignore[union-attr]
        bit = index.get(atomic) if isinstance(atomic, Prop | Compare) else None
        if bit is None:
            return None
        if positive:
            must |= 1 << bit
        else:
            must_not |= 1 << bit
        cubes.append((1 << bit, 0) if positive else (0, 1 << bit))
    if isinstance(guard, Or):
        return cubes
    return [] if must & must_not else [(must, must_not)]


@dataclass(frozen=True, slots=True)
class CubeTable:
    """Every guard of a machine as arrays, to step a batch of label masks at once with numpy.

    :ivar must: per cube row, the bits that must be set.
    :ivar must_not: per cube row, the bits that must be clear.
    :ivar starts: per edge, its first cube row (edges ordered by state).
    :ivar spans: per state, the range of its edges.
    :ivar targets: per edge, its target state.
    :ivar rewards: per edge, its reward.
    """

    must: np.ndarray
    must_not: np.ndarray
    starts: np.ndarray
    spans: tuple[tuple[int, int], ...]
    targets: np.ndarray
    rewards: np.ndarray

    @classmethod
    def build(cls, edges_per_state: Sequence[Sequence[tuple[Cubes, int, float]]]) -> CubeTable:
        """Lay out ``(cubes, target, reward)`` edges, grouped by source state (masks ≤ 62 bits)."""
        must: list[int] = []
        must_not: list[int] = []
        starts: list[int] = []
        spans: list[tuple[int, int]] = []
        for edges in edges_per_state:
            spans.append((len(starts), len(starts) + len(edges)))
            for cubes, _, _ in edges:
                starts.append(len(must))
                for p, n in cubes or ((1, 1),):  # (1, 1) never holds: a false guard
                    must.append(p)
                    must_not.append(n)
        flat = [e for edges in edges_per_state for e in edges]
        return cls(
            np.array(must, dtype=np.int64),
            np.array(must_not, dtype=np.int64),
            np.array(starts, dtype=np.intp),
            tuple(spans),
            np.array([t for _, t, _ in flat], dtype=np.int64),
            np.array([r for _, _, r in flat], dtype=np.float32),
        )

    def evaluate(self, masks: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Return next states and rewards, ``(n_states, batch)``, taking each state's first edge.

        :raises ValueError: some label satisfies no edge out of some state.
        """
        m = masks.astype(np.int64)[None, :]
        hits = ((m & self.must[:, None]) == self.must[:, None]) & (
            (m & self.must_not[:, None]) == 0
        )
        edge_hits = np.logical_or.reduceat(hits, self.starts, axis=0)
        nxt = np.empty((len(self.spans), len(masks)), dtype=np.int64)
        rew = np.empty((len(self.spans), len(masks)), dtype=np.float32)
        columns = np.arange(len(masks))
        for u, (lo, hi) in enumerate(self.spans):
            rows = edge_hits[lo:hi]
            first = rows.argmax(axis=0)  # the first edge that holds, as in a single step
            if not rows[first, columns].all():
                raise ValueError(f"no edge out of machine state {u} accepts some label")
            nxt[u] = self.targets[lo:hi][first]
            rew[u] = self.rewards[lo:hi][first]
        return nxt, rew
