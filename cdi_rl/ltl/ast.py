"""LTLf formulas: immutable syntax trees with structural equality.

Atomic formulas are boolean ground atoms (:class:`Prop`, e.g. ``(at can table)``) and numeric
comparisons of a ground fluent with a constant (:class:`Compare`, e.g. ``(at can drop) <= 1``).
Connectives are ``!``, ``&``, ``|``, ``->``; temporal operators are ``X`` (strong next), ``WX``
(weak next), ``F`` (eventually), ``G`` (always) and ``U`` (until).

Nodes cache their hash (computed from their children's cached hashes), so using a deep
formula as a dictionary key costs O(1) rather than a walk of the tree.
"""

from __future__ import annotations

import operator
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from fractions import Fraction

from cdi_plan.model import Atom, Number

__all__ = [
    "COMPARISONS",
    "FALSE",
    "TRUE",
    "Always",
    "And",
    "Atomic",
    "Compare",
    "Const",
    "Eventually",
    "Formula",
    "Implies",
    "Next",
    "Not",
    "Or",
    "Prop",
    "Until",
    "WeakNext",
    "atomics",
    "children",
    "subformulas",
]

COMPARISONS: dict[str, Callable[[Number, Number], bool]] = {
    "<": operator.lt,
    "<=": operator.le,
    "=": operator.eq,
    "!=": operator.ne,
    ">=": operator.ge,
    ">": operator.gt,
}
"""The comparison operators of :class:`Compare` and their meaning."""


@dataclass(frozen=True, slots=True)
class Const:
    """The constant ``true`` or ``false``."""

    value: bool


TRUE = Const(True)
"""The formula ``true``."""
FALSE = Const(False)
"""The formula ``false``."""


@dataclass(frozen=True, slots=True)
class Prop:
    """A boolean ground atom: true in a state that contains it."""

    atom: Atom
    _hash: int = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "_hash", hash(("Prop", self.atom)))

    def __hash__(self) -> int:
        return self._hash


@dataclass(frozen=True, slots=True)
class Compare:
    """A comparison ``fluent op value``: false in a state where the fluent is unknown.

    :ivar fluent: the ground numeric fluent.
    :ivar op: one of ``<``, ``<=``, ``=``, ``!=``, ``>=``, ``>``.
    :ivar value: the exact constant (``int`` or :class:`~fractions.Fraction`).
    """

    fluent: Atom
    op: str
    value: Number
    _hash: int = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if self.op not in COMPARISONS:
            raise ValueError(f"unknown comparison {self.op!r}: use one of {' '.join(COMPARISONS)}")
        if isinstance(self.value, float | bool) or not isinstance(self.value, int | Fraction):
            raise TypeError(f"comparison constant must be int or Fraction, not {self.value!r}")
        if isinstance(self.value, Fraction) and self.value.denominator == 1:
            object.__setattr__(self, "value", int(self.value))
        object.__setattr__(self, "_hash", hash(("Compare", self.fluent, self.op, self.value)))

    def __hash__(self) -> int:
        return self._hash


@dataclass(frozen=True, slots=True)
class Not:
    """Negation ``!arg``."""

    arg: Formula
    _hash: int = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "_hash", hash(("Not", self.arg)))

    def __hash__(self) -> int:
        return self._hash


@dataclass(frozen=True, slots=True)
class And:
    """Conjunction of two or more formulas, ``a & b & ...``."""

    args: tuple[Formula, ...]
    _hash: int = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if len(self.args) < 2:
            raise ValueError("And needs at least two arguments: use conj() for fewer")
        object.__setattr__(self, "_hash", hash(("And", self.args)))

    def __hash__(self) -> int:
        return self._hash


@dataclass(frozen=True, slots=True)
class Or:
    """Disjunction of two or more formulas, ``a | b | ...``."""

    args: tuple[Formula, ...]
    _hash: int = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if len(self.args) < 2:
            raise ValueError("Or needs at least two arguments: use disj() for fewer")
        object.__setattr__(self, "_hash", hash(("Or", self.args)))

    def __hash__(self) -> int:
        return self._hash


@dataclass(frozen=True, slots=True)
class Implies:
    """Implication ``left -> right``."""

    left: Formula
    right: Formula
    _hash: int = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "_hash", hash(("Implies", self.left, self.right)))

    def __hash__(self) -> int:
        return self._hash


@dataclass(frozen=True, slots=True)
class Next:
    """Strong next ``X arg``: there is a next position and ``arg`` holds there."""

    arg: Formula
    _hash: int = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "_hash", hash(("Next", self.arg)))

    def __hash__(self) -> int:
        return self._hash


@dataclass(frozen=True, slots=True)
class WeakNext:
    """Weak next ``WX arg``: this is the last position, or ``arg`` holds at the next one."""

    arg: Formula
    _hash: int = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "_hash", hash(("WeakNext", self.arg)))

    def __hash__(self) -> int:
        return self._hash


@dataclass(frozen=True, slots=True)
class Eventually:
    """Eventually ``F arg``: ``arg`` holds now or at some later position."""

    arg: Formula
    _hash: int = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "_hash", hash(("Eventually", self.arg)))

    def __hash__(self) -> int:
        return self._hash


@dataclass(frozen=True, slots=True)
class Always:
    """Always ``G arg``: ``arg`` holds now and at every later position."""

    arg: Formula
    _hash: int = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "_hash", hash(("Always", self.arg)))

    def __hash__(self) -> int:
        return self._hash


@dataclass(frozen=True, slots=True)
class Until:
    """Strong until ``left U right``: ``right`` holds eventually and ``left`` holds until then."""

    left: Formula
    right: Formula
    _hash: int = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "_hash", hash(("Until", self.left, self.right)))

    def __hash__(self) -> int:
        return self._hash


Atomic = Prop | Compare
"""An atomic formula: what a labelling function decides in one state."""

Formula = (
    Const
    | Prop
    | Compare
    | Not
    | And
    | Or
    | Implies
    | Next
    | WeakNext
    | Eventually
    | Always
    | Until
)
"""Any LTLf formula."""


def children(formula: Formula) -> tuple[Formula, ...]:
    """Return the direct subformulas of ``formula``, left to right."""
    if isinstance(formula, And | Or):
        return formula.args
    if isinstance(formula, Implies | Until):
        return (formula.left, formula.right)
    if isinstance(formula, Not | Next | WeakNext | Eventually | Always):
        return (formula.arg,)
    return ()


def subformulas(formula: Formula) -> Iterator[Formula]:
    """Yield every subformula of ``formula`` (itself included), children before parents."""
    for child in children(formula):
        yield from subformulas(child)
    yield formula


def atomics(formula: Formula) -> tuple[Atomic, ...]:
    """Return the atomic formulas of ``formula`` without repeats, in first-occurrence order."""
    seen: dict[Atomic, None] = {}
    for sub in subformulas(formula):
        if isinstance(sub, Prop | Compare):
            seen.setdefault(sub, None)
    return tuple(seen)
