"""The numeric observations of one operator: distinct rows of fluent values, lifted on demand.

Pure Python (no numpy): an accumulator keeps its rows whether or not a numeric model is ever
asked for, and learning classical data never imports the numeric machinery.
"""

from __future__ import annotations

import random
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from fractions import Fraction

from cdi_plan.learn.lifting import Lifter
from cdi_plan.model import Atom, FluentMap, Number, State
from cdi_plan.numeric import NumericCondition, NumericEffect

__all__ = [
    "NumericModel",
    "NumericRows",
    "Values",
    "changed",
    "changed_fluents",
    "common_features",
]

Values = dict[Atom, Fraction]


@dataclass(slots=True)
class NumericRows:
    """Distinct ``(grounding, pre fluents, post fluents)`` of one operator's observations.

    At most ``limit`` rows are kept (a uniform reservoir sample beyond that); they are lifted when
    a model is asked for, with the operator's constants of that moment.
    """

    limit: int = 5000
    rows: list[tuple[tuple[str, ...], FluentMap, FluentMap]] = field(default_factory=list)
    seen: set[tuple[tuple[str, ...], FluentMap, FluentMap]] = field(default_factory=set)
    count: int = 0
    _rng: random.Random = field(default_factory=lambda: random.Random(0))
    _cache: tuple[frozenset[str], int, list[tuple[Values, Values]]] | None = None
    _replaced: int = 0

    def observe(self, args: tuple[str, ...], s: State, s2: State) -> None:
        """Add the fluent values of one transition."""
        if not s.fluents and not s2.fluents:
            return
        row = (args, s.fluents, s2.fluents)
        if row in self.seen:
            return
        self.count += 1
        if len(self.rows) < self.limit:
            self.rows.append(row)
            self.seen.add(row)
            return
        j = self._rng.randrange(self.count)
        if j < self.limit:
            self.seen.discard(self.rows[j])
            self.rows[j] = row
            self.seen.add(row)
            self._replaced += 1

    def lifted(self, constants: frozenset[str]) -> list[tuple[Values, Values]]:
        """Return the rows as lifted ``(pre, post)`` values.

        Only the rows new since the last call with the same constants are lifted.
        """
        cached = self._cache
        if cached is not None and cached[0] == constants and cached[1] == self._replaced:
            out = cached[2]
        else:
            out = []
        liftings: dict[tuple[str, ...], tuple[Lifter, dict[Atom, tuple[Atom, ...]]]] = {}
        for args, pre, post in self.rows[len(out) :]:
            known = liftings.get(args)
            if known is None:
                known = liftings[args] = (Lifter(args, constants), {})
            out.append((_lifted(*known, pre), _lifted(*known, post)))
        self._cache = (constants, self._replaced, out)
        return list(out)


def changed_fluents(rows: Sequence[tuple[Values, Values]]) -> list[Atom]:
    """Return the lifted fluents whose value differs before and after in some row."""
    out: set[Atom] = set()
    for pre, post in rows:
        out.update(changed(pre, post))
    return sorted(out)


def changed(pre: Mapping[Atom, Number], post: Mapping[Atom, Number]) -> list[Atom]:
    """Return the fluents whose value (or being known) differs between ``pre`` and ``post``."""
    out, known = [], 0
    for f, v in post.items():
        before = pre.get(f)
        if before is not None:
            known += 1
        if before != v:
            out.append(f)
    if known != len(pre):  # fluents known before only
        out += [f for f in pre if f not in post]
    return out


def common_features(rows: Sequence[tuple[Values, Values]]) -> list[Atom]:
    """Return the lifted fluents known in every pre-state."""
    if not rows:
        return []
    common = set(rows[0][0])
    for pre, _ in rows[1:]:
        common &= pre.keys()
    return sorted(common)


def _lifted(lifter: Lifter, memo: dict[Atom, tuple[Atom, ...]], fluents: FluentMap) -> Values:
    """Lift the fluents of one row (``memo`` caches the liftings of a fluent by this lifter)."""
    out: Values = {}
    for fluent, value in fluents.items():
        lifted = memo.get(fluent)
        if lifted is None:
            lifted = memo[fluent] = tuple(lifter.lift(fluent))
        if lifted:
            v = value if type(value) is Fraction else Fraction(value)
            for atom in lifted:
                out[atom] = v
    return out


@dataclass(frozen=True, slots=True)
class NumericModel:
    """Numeric preconditions and effects of one operator (internal variables ``?0, ?1, ...``)."""

    conditions: tuple[NumericCondition, ...] = ()
    effects: tuple[NumericEffect, ...] = ()
    notes: tuple[str, ...] = ()
