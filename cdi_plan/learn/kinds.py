"""Kinds of objects: when one effect needs several operators (effects mode).

Two actions can have the same effect: logistics' trucks and airplanes both move with
``(at ?v ?to), (not (at ?v ?from))`` (untyped, so the canonical effect is the same),
expedition's sleds move forwards and backwards along ``is_next``, childsnack serves a sandwich
to an allergic child and to another with the same effect. Intersected into one operator, their
preconditions lose what tells them apart (``(truck ?v)`` and ``(in-city ?to ?c)`` against
``(airplane ?v)`` and ``(airport ?to)``), and the operator flies trucks between cities.

Such actions differ in the *static* facts (predicates no transition changes) about their
objects: the kinds of an object (types in untyped domains, ``allergic_gluten``) or the static
relations between two of them (``(is_next ?w1 ?w2)`` against ``(is_next ?w2 ?w1)``). An
observation joins an operator of its effect unless, for the same objects, the operator's
static facts lose one and the observation brings another (a *slot*: the parameters the fact
is about); otherwise it starts an operator of its own. A fact merely lost (a truck drove from an
airport once, and once from another place) merges.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

from cdi_plan.model import Atom, State

__all__ = ["Kinds", "compatible", "kinds_of", "merged"]

Kinds = frozenset[Atom]
"""The static facts about the parameters (``?0``, ``?1``, ...) true before a step."""


def kinds_of(objects: Sequence[str], state: State, static: Callable[[str], bool]) -> Kinds:
    """Return the static facts of ``state`` about ``objects`` (``static``: no step changed it)."""
    position: dict[str, str] = {}
    for i, o in enumerate(objects):
        position.setdefault(o, f"?{i}")
    out = []
    for fact in state.facts:
        if fact.args and static(fact.name) and all(o in position for o in fact.args):
            out.append(Atom(fact.name, tuple(position[o] for o in fact.args)))
    return frozenset(out)


def compatible(kept: Kinds, new: Kinds) -> bool:
    """Return whether no slot (set of parameters) loses a static fact and gains another."""
    lost = {frozenset(a.args) for a in kept - new}
    return not any(frozenset(a.args) in lost for a in new - kept)


def merged(kept: Kinds, new: Kinds) -> Kinds:
    """Return the static facts both share."""
    return kept & new
