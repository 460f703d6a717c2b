"""Kinds of objects: when one effect needs several operators (effects mode).

Two actions can have the same effect: logistics' trucks and airplanes both move with
``(at ?v ?to), (not (at ?v ?from))`` (untyped, so the canonical effect is the same), and
childsnack serves a sandwich to an allergic child and to another with the same effect.
Intersected into one operator, their preconditions lose what tells them apart (``(truck ?v)``
and ``(in-city ?to ?c)`` against ``(airplane ?v)`` and ``(airport ?to)``), and the operator
flies trucks between cities. Such actions differ in the *kinds* of their objects: unary
predicates that never change (types in untyped domains, ``allergic_gluten``). An observation
joins an operator of its effect only if no parameter's object is of another kind than the
operator's (a kind lost on one side and another gained on the other); otherwise it starts one of
its own. A kind merely lost (an airport among the locations a truck drove from) merges.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

from cdi_plan.model import State

__all__ = ["Kinds", "compatible", "kinds_of", "merged"]

Kinds = tuple[frozenset[str], ...]
"""Per parameter, the names of the static unary predicates true of its object."""


def kinds_of(objects: Sequence[str], state: State, static: Callable[[str], bool]) -> Kinds:
    """Return the kinds of each object in ``state`` (``static``: predicates no step changed)."""
    position = {o: i for i, o in enumerate(objects)}
    out: list[set[str]] = [set() for _ in objects]
    for fact in state.facts:
        if len(fact.args) == 1 and fact.args[0] in position and static(fact.name):
            out[position[fact.args[0]]].add(fact.name)
    return tuple(frozenset(k) for k in out)


def compatible(kept: Kinds, new: Kinds) -> bool:
    """Return whether no parameter changes kind: some kind lost and another gained."""
    return not any(a - b and b - a for a, b in zip(kept, new, strict=True))


def merged(kept: Kinds, new: Kinds) -> Kinds:
    """Return the kinds both share."""
    return tuple(a & b for a, b in zip(kept, new, strict=True))
