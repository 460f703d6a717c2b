"""Lifting ground atoms to parameter variables, and canonical lifted effects.

A *binding* assigns one object to each parameter variable. Lifting a ground atom under a
binding gives every lifted atom that grounds back to it: an object that fills two parameters
yields one lifted atom per choice. Objects that are neither parameters nor constants cannot be
lifted.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterable, Iterator, Mapping, Sequence

from cdi_plan.model import Atom, Transition

__all__ = [
    "NUMERIC_MARK",
    "CanonicalEffect",
    "Lifter",
    "canonical_effect",
    "numeric_changes",
    "repeated_positions",
    "variable",
]

_MAX_PERMUTATIONS = 5040


def repeated_positions(args: Sequence[str]) -> set[tuple[int, int]]:
    """Return the positions ``(i, j)``, ``i < j``, holding one object (``(a b a)``: ``(0, 2)``)."""
    places: dict[str, list[int]] = {}
    for i, arg in enumerate(args):
        places.setdefault(arg, []).append(i)
    return {(i, j) for same in places.values() for k, i in enumerate(same) for j in same[k + 1 :]}


def variable(i: int) -> str:
    """Return the internal name of the ``i``-th parameter."""
    return f"?{i}"


class Lifter:
    """Lift ground atoms under one binding of parameter variables to objects.

    :param objects: the object of each parameter, in order (an object may repeat).
    :param constants: objects that may stay as they are in lifted atoms.
    """

    __slots__ = ("_choices", "binding", "constants")

    def __init__(self, objects: Sequence[str], constants: Iterable[str] = ()) -> None:
        self.binding: dict[str, str] = {variable(i): o for i, o in enumerate(objects)}
        self.constants = frozenset(constants)
        choices: dict[str, list[str]] = {}
        for i, obj in enumerate(objects):
            choices.setdefault(obj, []).append(variable(i))
        for c in self.constants:
            choices.setdefault(c, []).append(c)
        self._choices: dict[str, tuple[str, ...]] = {k: tuple(v) for k, v in choices.items()}

    @property
    def objects(self) -> Mapping[str, tuple[str, ...]]:
        """Return the liftable objects (parameters' objects and constants) and their terms."""
        return self._choices

    def liftable(self, atom: Atom) -> bool:
        """Return whether every argument of ``atom`` is a parameter object or a constant."""
        return all(a in self._choices for a in atom.args)

    def lift(self, atom: Atom) -> Iterator[Atom]:
        """Yield every lifted atom that grounds to ``atom`` (none if it is not liftable)."""
        if not atom.args:
            yield atom
            return
        try:
            options = [self._choices[a] for a in atom.args]
        except KeyError:
            return
        if all(len(o) == 1 for o in options):
            yield Atom(atom.name, tuple(o[0] for o in options))
            return
        for args in itertools.product(*options):
            yield Atom(atom.name, args)

    def lift_all(self, atoms: Iterable[Atom]) -> set[Atom]:
        """Return the liftings of every liftable atom of ``atoms``."""
        out: set[Atom] = set()
        for atom in atoms:
            out.update(self.lift(atom))
        return out

    def ground(self, atom: Atom) -> Atom:
        """Ground a lifted atom under this binding (constants stay)."""
        b = self.binding
        return Atom(atom.name, tuple(b.get(t, t) for t in atom.args))


NUMERIC_MARK = "\x00"
"""Prefix of the pseudo-atoms that stand for numeric changes in an effect's key."""


def numeric_changes(t: Transition) -> frozenset[Atom]:
    """Return pseudo-atoms for the fluents a transition changes: ``+f``, ``-f`` or ``=f``.

    ``=`` marks a fluent that became known or unknown. They make numeric changes part of an
    effect's identity (and its parameters) in effects mode.
    """
    s, s2 = t.state, t.next_state
    out = []
    for f in s.fluents.keys() | s2.fluents.keys():
        before, after = s.value(f), s2.value(f)
        if before == after:
            continue
        sign = "=" if before is None or after is None else ("+" if after > before else "-")
        out.append(Atom(NUMERIC_MARK + sign + f.name, f.args))
    return frozenset(out)


CanonicalEffect = tuple[tuple[str, ...], frozenset[Atom], frozenset[Atom]]
"""``(parameter types, lifted add, lifted delete)``, equal for effects equal up to renaming."""


def canonical_effect(
    added: frozenset[Atom], deleted: frozenset[Atom], type_of: Mapping[str, str]
) -> tuple[CanonicalEffect, tuple[str, ...]]:
    """Lift a ground effect canonically.

    The parameters are the objects of the effect, ordered so that two effects that are equal up
    to a type-preserving renaming of objects get the same lifted form.

    :return: the canonical effect and the object bound to each parameter.
    """
    signatures: dict[str, list[tuple[int, str, int]]] = {}
    for kind, atoms in ((0, added), (1, deleted)):
        for atom in atoms:
            for pos, obj in enumerate(atom.args):
                signatures.setdefault(obj, []).append((kind, atom.name, pos))
    groups: dict[tuple[object, ...], list[str]] = {}
    for obj, sig in signatures.items():
        groups.setdefault((type_of.get(obj, "object"), tuple(sorted(sig))), []).append(obj)
    ordered_groups = [sorted(groups[k]) for k in sorted(groups)]
    best: tuple[CanonicalEffect, tuple[str, ...]] | None = None
    best_key: tuple[list[str], list[str]] | None = None
    for order in _orders(ordered_groups):
        effect = _lift_with(order, added, deleted, type_of)
        key = (sorted(map(str, effect[1])), sorted(map(str, effect[2])))
        if best_key is None or key < best_key:
            best, best_key = (effect, order), key
    assert best is not None  # at least one order exists
    return best


def _orders(groups: list[list[str]]) -> Iterator[tuple[str, ...]]:
    count = math.prod(math.factorial(len(g)) for g in groups)
    if count > _MAX_PERMUTATIONS:
        yield tuple(o for g in groups for o in g)
        return
    for combo in itertools.product(*(itertools.permutations(g) for g in groups)):
        yield tuple(o for g in combo for o in g)


def _lift_with(
    order: tuple[str, ...],
    added: frozenset[Atom],
    deleted: frozenset[Atom],
    type_of: Mapping[str, str],
) -> CanonicalEffect:
    names = {o: variable(i) for i, o in enumerate(order)}

    def lift(atoms: frozenset[Atom]) -> frozenset[Atom]:
        return frozenset(Atom(a.name, tuple(names[t] for t in a.args)) for a in atoms)

    types = tuple(type_of.get(o, "object") for o in order)
    return types, lift(added), lift(deleted)
