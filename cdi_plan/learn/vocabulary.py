"""The symbols seen so far: object types, predicate and function signatures.

The vocabulary checks that every new atom agrees with what came before (same arity, boolean or
numeric but not both, one type per object) and infers argument types: a position that has only
held objects of one type gets that type, otherwise ``object``.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping

from cdi_plan.domain import OBJECT, Signature
from cdi_plan.exceptions import InputError
from cdi_plan.learn.lifting import repeated_positions
from cdi_plan.model import Atom, State

__all__ = ["Vocabulary"]

_RECENT_STATES = 20_000


class Vocabulary:
    """Object types and symbol signatures, grown one state at a time.

    Argument types are computed when asked for, from the objects seen at each position, so an
    object may be typed by a later ``"objects"`` line.
    """

    def __init__(self) -> None:
        self.object_types: dict[str, str] = {}
        # kind -> symbol -> one set of objects per argument position
        self._positions: dict[str, dict[str, list[set[str]]]] = {"predicate": {}, "function": {}}
        self._seen_states: set[State] = set()
        self._seen_atoms: set[Atom] = set()  # ground boolean atoms already recorded
        self._seen_fluents: set[Atom] = set()  # ground numeric fluents already recorded
        self.asymmetric: set[str] = set()
        """Binary predicates seen with ``(p a b)`` true and ``(p b a)`` false in one state."""
        self.always: frozenset[Atom] | None = None
        """The atoms true in every state seen (``None`` before the first)."""
        self.reflexive: dict[str, set[tuple[int, int]]] = {}
        """Per predicate, the argument positions ``(i, j)``, ``i < j``, some atom seen had
        filled with one object (``(link a a)`` gives ``(0, 1)``)."""

    def declare_objects(self, objects: Mapping[str, str]) -> None:
        """Record object types (the most specific type of each object).

        :raises InputError: an object already has another type.
        """
        for obj, typ in objects.items():
            old = self.object_types.get(obj)
            if old is not None and old != typ:
                raise InputError(
                    f"object {obj!r} is declared of type {typ!r} but earlier of type {old!r}"
                )
            self.object_types[obj] = typ

    def type_of(self, obj: str) -> str:
        """Return the declared type of ``obj`` (``object`` when undeclared)."""
        return self.object_types.get(obj, OBJECT)

    def observe(self, state: State) -> list[Atom]:
        """Check and record the atoms of ``state``.

        :return: the atoms whose predicate was never seen before.
        :raises InputError: an atom conflicts with an earlier one.
        """
        if state in self._seen_states:
            return []
        fresh: list[Atom] = []
        seen, asymmetric, facts = self._seen_atoms, self.asymmetric, state.facts
        self.always = facts if self.always is None else self.always & facts
        for atom in facts:
            if atom.name not in asymmetric and len(atom.args) == 2:
                a, b = atom.args
                if Atom(atom.name, (b, a)) not in facts:
                    asymmetric.add(atom.name)
            if atom not in seen:
                if atom.name not in self._positions["predicate"]:
                    fresh.append(atom)
                self._record("predicate", atom)
                seen.add(atom)
        for fluent in state.fluents:
            if fluent not in self._seen_fluents:
                self._record("function", fluent)
                self._seen_fluents.add(fluent)
        if len(self._seen_states) >= _RECENT_STATES:
            self._seen_states.clear()  # a cache of recent states: memory stays bounded
        self._seen_states.add(state)
        return fresh

    def _record(self, kind: str, atom: Atom) -> None:
        other = "function" if kind == "predicate" else "predicate"
        if atom.name in self._positions[other]:
            raise InputError(
                f"{atom} is {'boolean' if kind == 'predicate' else 'numeric'} here but "
                f"{'numeric' if kind == 'predicate' else 'boolean'} earlier: "
                "give each symbol one kind of value"
            )
        if kind == "predicate" and len(set(atom.args)) < len(atom.args):
            self.reflexive.setdefault(atom.name, set()).update(repeated_positions(atom.args))
        positions = self._positions[kind].get(atom.name)
        if positions is None:
            self._positions[kind][atom.name] = [{a} for a in atom.args]
            return
        if len(positions) != atom.arity:
            raise InputError(
                f"{atom} has {atom.arity} argument(s) but {atom.name!r} had "
                f"{len(positions)} earlier"
            )
        for objects, arg in zip(positions, atom.args, strict=True):
            objects.add(arg)

    def predicates(self) -> tuple[Signature, ...]:
        """Return the predicate signatures, sorted by name."""
        return self._signatures("predicate")

    def functions(self) -> tuple[Signature, ...]:
        """Return the numeric function signatures, sorted by name."""
        return self._signatures("function")

    def objects_at(self, name: str, position: int) -> frozenset[str]:
        """Return the objects some atom of predicate ``name`` seen had at ``position``."""
        positions = self._positions["predicate"].get(name)
        if positions is None or position >= len(positions):
            return frozenset()
        return frozenset(positions[position])

    def is_predicate(self, name: str) -> bool:
        """Return whether ``name`` is a known predicate."""
        return name in self._positions["predicate"]

    def _signatures(self, kind: str) -> tuple[Signature, ...]:
        return tuple(
            Signature(name, tuple(self.join(objects) for objects in positions))
            for name, positions in sorted(self._positions[kind].items())
        )

    def join(self, objects: Iterable[str]) -> str:
        """Return the one type shared by ``objects``, or ``object`` when they differ."""
        distinct = {self.type_of(o) for o in objects}
        return distinct.pop() if len(distinct) == 1 else OBJECT

    def types(self) -> frozenset[str]:
        """Return every declared object type."""
        return frozenset(self.object_types.values()) - {OBJECT}
