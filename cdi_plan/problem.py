"""Planning problems as immutable values: typed objects, an initial state, a goal, a metric.

A :class:`Problem` pairs with a :class:`~cdi_plan.domain.Domain`; :mod:`cdi_plan.io.pddl_read`
reads both from PDDL, :mod:`cdi_plan.io.pddl_write` prints them. Goals are conjunctions of
positive and negative ground atoms and numeric comparisons of a ground fluent with a constant.
"""

from __future__ import annotations

import operator
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Literal

from cdi_plan.model import Atom, Number, State

__all__ = ["COMPARATORS", "Comparison", "Goal", "Metric", "Problem"]

Comparator = Literal["<", "<=", "=", ">=", ">"]
Metric = Literal["total-cost"]
"""What a planner minimises: ``total-cost``, the sum of action costs."""

COMPARATORS: dict[str, Callable[[Fraction, Fraction], bool]] = {
    "<": operator.lt,
    "<=": operator.le,
    "=": operator.eq,
    ">=": operator.ge,
    ">": operator.gt,
}
"""The numeric comparisons a goal may use."""


@dataclass(frozen=True, slots=True, order=True)
class Comparison:
    """A numeric goal condition ``(op (fluent args) value)``, e.g. ``(>= (charge r1) 5)``.

    :ivar fluent: the ground function atom.
    :ivar op: one of ``<``, ``<=``, ``=``, ``>=``, ``>``.
    :ivar value: the exact constant it is compared with.
    """

    fluent: Atom
    op: Comparator
    value: Number

    def holds(self, state: State) -> bool:
        """Return whether the comparison is true in ``state`` (false when the fluent is unknown)."""
        current = state.value(self.fluent)
        if current is None:
            return False
        return COMPARATORS[self.op](Fraction(current), Fraction(self.value))

    def __str__(self) -> str:
        value = Fraction(self.value)
        text = str(value.numerator) if value.denominator == 1 else str(float(value))
        return f"({self.op} {self.fluent} {text})"


@dataclass(frozen=True, slots=True)
class Goal:
    """A conjunctive goal.

    :ivar positive: ground atoms that must be true.
    :ivar negative: ground atoms that must be false.
    :ivar numeric: numeric comparisons that must hold.
    """

    positive: frozenset[Atom] = frozenset()
    negative: frozenset[Atom] = frozenset()
    numeric: tuple[Comparison, ...] = ()

    def satisfied(self, state: State) -> bool:
        """Return whether ``state`` satisfies every condition."""
        return (
            self.positive <= state.facts
            and self.negative.isdisjoint(state.facts)
            and all(c.holds(state) for c in self.numeric)
        )

    def __call__(self, state: State) -> bool:
        """Return whether ``state`` satisfies every condition (:meth:`satisfied`).

        A goal is then the test of an executor: its initiation or termination condition.
        """
        return self.satisfied(state)

    def __str__(self) -> str:
        lits = [str(a) for a in sorted(self.positive)]
        lits += [f"(not {a})" for a in sorted(self.negative)]
        lits += [str(c) for c in self.numeric]
        return "(and " + " ".join(lits) + ")" if len(lits) != 1 else lits[0]

    def unsatisfied(self, state: State) -> list[str]:
        """Return the conditions ``state`` violates, printed (``(not (p a))`` for negatives)."""
        out = [str(a) for a in sorted(self.positive - state.facts)]
        out += [f"(not {a})" for a in sorted(self.negative & state.facts)]
        out += [str(c) for c in self.numeric if not c.holds(state)]
        return out

    def atoms(self) -> frozenset[Atom]:
        """Return every boolean atom the goal mentions."""
        return self.positive | self.negative

    @property
    def empty(self) -> bool:
        """Return whether the goal has no condition (every state satisfies it)."""
        return not (self.positive or self.negative or self.numeric)


@dataclass(frozen=True, slots=True)
class Problem:
    """A planning problem over some domain.

    :ivar name: the problem name.
    :ivar domain_name: the name of the domain it is written for.
    :ivar objects: ``(name, type)`` pairs, sorted; domain constants are not repeated here.
    :ivar init: the initial state (``total-cost`` is not a fluent of it).
    :ivar goal: the goal.
    :ivar metric: what to minimise; ``None`` when the problem states no metric.
    """

    name: str
    domain_name: str
    objects: tuple[tuple[str, str], ...] = ()
    init: State = field(default_factory=State)
    goal: Goal = field(default_factory=Goal)
    metric: Metric | None = None

    @classmethod
    def build(
        cls,
        name: str,
        domain_name: str,
        objects: Iterable[tuple[str, str]],
        init: State,
        goal: Goal,
        metric: Metric | None = None,
    ) -> Problem:
        """Return a problem with its objects sorted (the canonical form)."""
        return cls(name, domain_name, tuple(sorted(set(objects))), init, goal, metric)

    def object_types(self) -> dict[str, str]:
        """Return the type of every object."""
        return dict(self.objects)

    def with_init(self, init: State) -> Problem:
        """Return a copy that starts in ``init``."""
        return Problem(self.name, self.domain_name, self.objects, init, self.goal, self.metric)

    def with_goal(self, goal: Goal) -> Problem:
        """Return a copy with another goal."""
        return Problem(self.name, self.domain_name, self.objects, self.init, goal, self.metric)
