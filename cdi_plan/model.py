"""Symbolic states and transitions: immutable values with structural equality.

A ground atom is written ``(at can table)`` (PDDL style) or ``at(can,table)`` (functional style);
a nullary one ``(light-on)`` or ``light_on``. A :class:`State` holds the true boolean atoms
(closed world: an absent predicate is false) and the known numeric fluents (an absent fluent is
unknown). Numbers are exact: ``int`` or :class:`fractions.Fraction`.
"""

from __future__ import annotations

import re
from collections.abc import ItemsView, Iterable, Iterator, KeysView, Mapping, ValuesView
from dataclasses import dataclass
from fractions import Fraction

from cdi_plan.exceptions import InputError

__all__ = [
    "Atom",
    "FluentMap",
    "Number",
    "State",
    "Transition",
    "is_variable",
    "parse_atom",
    "parse_lifted_atom",
]

Number = int | Fraction
"""An exact number: numeric fluent values and costs."""

_NAME = r"[^\s(),?;\"']+"
_TERM = r"\??[^\s(),?;\"']+"
_PDDL_RE = re.compile(rf"^\(\s*({_NAME})((?:\s+{_TERM})*)\s*\)$")
_FUNC_RE = re.compile(rf"^({_NAME})\s*\(\s*((?:{_TERM}\s*(?:,\s*{_TERM}\s*)*)?)\)$")
_BARE_RE = re.compile(rf"^({_NAME})$")


@dataclass(frozen=True, slots=True, order=True)
class Atom:
    """A ground or lifted atom: a predicate or function name applied to arguments.

    Arguments that start with ``?`` are variables (lifted atoms); the others are objects.
    """

    name: str
    args: tuple[str, ...] = ()

    @property
    def arity(self) -> int:
        """Return the number of arguments."""
        return len(self.args)

    def __str__(self) -> str:
        return f"({' '.join((self.name, *self.args))})"


def is_variable(term: str) -> bool:
    """Return whether ``term`` is a variable (starts with ``?``)."""
    return term.startswith("?")


PARSED_ATOMS: dict[str, Atom] = {}
"""Every atom text :func:`parse_atom` accepted, with its atom (read it, never write it)."""


def parse_atom(text: str) -> Atom:
    """Parse a ground atom written ``(p a b)``, ``p(a,b)``, ``(p)`` or ``p``.

    Parsed atoms are interned, so repeated strings cost one dictionary look-up.

    :raises InputError: the text is not an atom.
    """
    atom = PARSED_ATOMS.get(text)
    if atom is not None:
        return atom
    atom = parse_lifted_atom(text)
    variables = [a for a in atom.args if is_variable(a)]
    if variables:
        raise InputError(f"{text!r} is not ground: {variables[0]!r} is a variable")
    if len(PARSED_ATOMS) < 1_000_000:
        PARSED_ATOMS[text] = atom
    return atom


def parse_lifted_atom(text: str) -> Atom:
    """Parse an atom whose arguments may be variables (``(at ?x table)``).

    :raises InputError: the text is not an atom.
    """
    text = text.strip()
    m = _PDDL_RE.match(text)
    if m:
        return Atom(m.group(1), tuple(m.group(2).split()))
    m = _FUNC_RE.match(text)
    if m:
        inner = m.group(2).strip()
        args = tuple(a.strip() for a in inner.split(",")) if inner else ()
        return Atom(m.group(1), args)
    m = _BARE_RE.match(text)
    if m:
        return Atom(m.group(1))
    raise InputError(f"{text!r} is not an atom: write '(name arg ...)', 'name(arg,...)' or 'name'")


class FluentMap(Mapping[Atom, Number]):
    """An immutable, hashable mapping from ground function atoms to exact numbers."""

    __slots__ = ("_data", "_hash")

    def __init__(self, items: Mapping[Atom, Number] | Iterable[tuple[Atom, Number]] = ()) -> None:
        self._data: dict[Atom, Number] = dict(items)
        self._hash: int | None = None

    def __getitem__(self, key: Atom) -> Number:
        return self._data[key]

    def get(self, key: Atom, default: Number | None = None) -> Number | None:  # type: ignore[override]
        """Return the value of ``key``, or ``default`` (a dict look-up: this is a hot path)."""
        return self._data.get(key, default)

    def __iter__(self) -> Iterator[Atom]:
        return iter(self._data)

    def keys(self) -> KeysView[Atom]:
        """Return the fluents (the dict's own view: set operations run in C)."""
        return self._data.keys()

    def items(self) -> ItemsView[Atom, Number]:
        """Return the ``(fluent, value)`` pairs (the dict's own view)."""
        return self._data.items()

    def values(self) -> ValuesView[Number]:
        """Return the values (the dict's own view)."""
        return self._data.values()

    def __len__(self) -> int:
        return len(self._data)

    def __hash__(self) -> int:
        if self._hash is None:
            self._hash = hash(frozenset(self._data.items()))
        return self._hash

    def __eq__(self, other: object) -> bool:
        if isinstance(other, FluentMap):
            return self._data == other._data
        return isinstance(other, Mapping) and self._data == dict(other)

    def __repr__(self) -> str:
        inner = ", ".join(f"{k}: {v}" for k, v in sorted(self._data.items()))
        return f"FluentMap({{{inner}}})"


EMPTY_FLUENTS = FluentMap()


@dataclass(frozen=True, slots=True)
class State:
    """A symbolic state.

    :ivar facts: the boolean ground atoms that are true (all others are false).
    :ivar fluents: the known values of numeric ground fluents (absent means unknown).
    """

    facts: frozenset[Atom] = frozenset()
    fluents: FluentMap = EMPTY_FLUENTS

    def __copy__(self) -> State:
        return self

    def __deepcopy__(self, memo: dict[int, object]) -> State:
        """Return the state itself: it is immutable (SB3 deep-copies every step's ``info``)."""
        return self

    def holds(self, atom: Atom) -> bool:
        """Return whether the boolean ground atom is true in this state."""
        return atom in self.facts

    def value(self, fluent: Atom) -> Number | None:
        """Return the value of a numeric fluent, or ``None`` when unknown."""
        return self.fluents.get(fluent)

    def objects(self) -> frozenset[str]:
        """Return every object mentioned by an atom of this state."""
        names: set[str] = set()
        for atom in self.facts:
            names.update(atom.args)
        for fluent in self.fluents:
            names.update(fluent.args)
        return frozenset(names)

    def __str__(self) -> str:
        parts = [str(a) for a in sorted(self.facts)]
        parts += [f"(= {f} {v})" for f, v in sorted(self.fluents.items())]
        return "{" + " ".join(parts) + "}"


@dataclass(frozen=True, slots=True)
class Transition:
    """One observed step ``(s, a, s')``.

    :ivar state: the pre-state ``s``.
    :ivar next_state: the post-state ``s'``.
    :ivar action: the grounded action, or ``None`` when unlabelled (exploration data).
    :ivar cost: low-level steps the transition took (``> 0``), or ``None``.
    :ivar episode: an id grouping transitions, or ``None``.
    :ivar success: ``False`` marks a failed execution: the action's expected effects did not
        happen.
    """

    state: State
    next_state: State
    action: Atom | None = None
    cost: Number | None = None
    episode: str | None = None
    success: bool = True

    @property
    def added(self) -> frozenset[Atom]:
        """Return the atoms that became true."""
        return self.next_state.facts - self.state.facts

    @property
    def deleted(self) -> frozenset[Atom]:
        """Return the atoms that became false."""
        return self.state.facts - self.next_state.facts
