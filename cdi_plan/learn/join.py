"""Conjunctive matching of lifted atoms against a state's atoms, as a hash join.

Used by :mod:`cdi_plan.learn.evidence` to ground an operator's preconditions in sampled states.
Each pattern is joined on the variables the earlier ones bound: the atoms of its predicate are
hashed by their values at those positions once, so a pattern costs the atoms of its predicate
plus the bindings it produces, not their product (a walk of a large problem has thousands of
``(at ?x ?l)`` facts).
"""

from __future__ import annotations

from collections.abc import Collection, Mapping

from cdi_plan.model import Atom, is_variable

__all__ = ["Index", "bindings"]

Index = Mapping[str, Collection[tuple[str, ...]]]
"""Atom arguments by predicate name (the keys of a mapping count as its atoms)."""


def bindings(patterns: list[Atom], index: Index, partial: dict[str, str]) -> list[dict[str, str]]:
    """Return every extension of ``partial`` that makes all ``patterns`` match atoms of ``index``.

    The extensions come in the order of a depth-first search (pattern by pattern, atoms in index
    order), built breadth-first. A binding that a pattern leaves unchanged is ``partial`` (or an
    earlier extension) itself, not a copy.
    """
    frontier = [partial]
    for head in patterns:
        keys = frontier[0].keys()  # every binding of the frontier binds the same variables
        joined = [i for i, t in enumerate(head.args) if is_variable(t) and t in keys]
        free = [(i, t) for i, t in enumerate(head.args) if is_variable(t) and t not in keys]
        table = _table(head, index, joined)
        extended = []
        for base in frontier:
            for args in table.get(tuple(base[head.args[i]] for i in joined), ()):
                binding = _extend(base, free, args)
                if binding is not None:
                    extended.append(binding)
        if not extended:
            return []
        frontier = extended
    return frontier


_Table = dict[tuple[str, ...], list[tuple[str, ...]]]


def _table(head: Atom, index: Index, joined: list[int]) -> _Table:
    """Return the atoms of ``head``'s predicate that fit its constants, by their joined values."""
    width = len(head.args)
    constants = [(i, t) for i, t in enumerate(head.args) if not is_variable(t)]
    table: _Table = {}
    for args in index.get(head.name, ()):
        if len(args) == width and all(args[i] == t for i, t in constants):
            table.setdefault(tuple(args[i] for i in joined), []).append(args)
    return table


def _extend(
    base: dict[str, str], free: list[tuple[int, str]], args: tuple[str, ...]
) -> dict[str, str] | None:
    """Return ``base`` with the free variables bound to ``args``, or None if a repeat clashes."""
    if not free:
        return base
    binding = dict(base)
    for i, term in free:
        bound = binding.setdefault(term, args[i])
        if bound != args[i]:  # a variable twice in the pattern, two different objects
            return None
    return binding
