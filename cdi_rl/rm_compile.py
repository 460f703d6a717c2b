"""Compile propositional guards into fast tests on label bit masks.

A guard is put in disjunctive normal form; each cube becomes a pair ``(must, must_not)`` of bit
masks, and the guard holds on a mask ``m`` when some cube has ``m & must == must`` and
``m & must_not == 0``.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping

from cdi_rl.ltl import And, Atomic, Compare, Const, Formula, Implies, Not, Or, Prop, neg, to_str

__all__ = ["CompiledGuard", "compile_guard", "dnf_masks"]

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


def compile_guard(guard: Formula, index: Mapping[Atomic, int]) -> CompiledGuard:
    """Return a test on label masks equivalent to ``guard``."""
    cubes = tuple(dnf_masks(guard, index))
    if cubes == ((0, 0),):
        return lambda mask: True
    if len(cubes) == 1:
        must, must_not = cubes[0]
        return lambda mask: mask & must == must and not mask & must_not
    return lambda mask: any(mask & p == p and not mask & n for p, n in cubes)
