"""What the whole data says about numeric bounds, beyond one operator's own observations.

:class:`Evidence` records which fluent symbols some action changes (the others are static) and
which change together, a sample of observed states (and of each operator's own pre-states), and
the states where each action failed. :mod:`cdi_plan.learn.numeric_model` turns it into numeric
preconditions. numpy is imported only when the groundings are asked for: classical data never
needs it.
"""

from __future__ import annotations

import itertools
import random
from collections.abc import Collection, Mapping
from dataclasses import dataclass, field
from fractions import Fraction
from typing import TYPE_CHECKING

from cdi_plan.model import Atom, FluentMap, State, Transition, is_variable

if TYPE_CHECKING:
    import numpy as np

    from cdi_plan.learn.accumulators import Accumulator

__all__ = ["Evidence"]

_Index = Mapping[str, Collection[tuple[str, ...]]]
"""Atom arguments by name: a list for facts, a dict (arguments to float value) for fluents."""
_NONE: dict[tuple[str, ...], float] = {}


@dataclass(slots=True)
class _Sample:
    """A sampled pre-state with the operator (accumulator id) and grounding executed there."""

    state: State
    operator: int
    args: tuple[str, ...]
    _facts: _Index | None = None
    _fluents: dict[str, dict[tuple[str, ...], float]] | None = None

    def indexes(self) -> tuple[_Index, dict[str, dict[tuple[str, ...], float]]]:
        """Return the facts and the float fluent values by name (built once, when first asked)."""
        if self._facts is None or self._fluents is None:
            facts: dict[str, list[tuple[str, ...]]] = {}
            for a in self.state.facts:
                facts.setdefault(a.name, []).append(a.args)
            fluents: dict[str, dict[tuple[str, ...], float]] = {}
            for f, v in self.state.fluents.items():
                fluents.setdefault(f.name, {})[f.args] = float(v)
            self._facts, self._fluents = facts, fluents
        return self._facts, self._fluents


@dataclass(slots=True)
class Evidence:
    """Data-wide facts used to decide which numeric bounds matter.

    :ivar pool_size: how many distinct observed pre-states to keep (a uniform sample), each with
        the operator and grounding executed there.
    :ivar own_size: how many pre-states of each operator's own executions to keep besides (a
        uniform sample of them): an operator seen in few of the pooled states (pouring water
        happens in 2 of 500) would otherwise have no evidence for any guard. Under the
        hypothesis that a bound does not matter, where an execution lies relative to it does
        not depend on the state being drawn for that execution, so the evidence keeps its
        meaning (:meth:`groundings`).
    """

    pool_size: int = 500
    own_size: int = 100
    dynamic: set[str] = field(default_factory=set)
    decreased: set[str] = field(default_factory=set)
    pool: list[_Sample] = field(default_factory=list)
    own: dict[int, list[_Sample]] = field(default_factory=dict)
    together: set[tuple[str, str]] = field(default_factory=set)
    failures: dict[str, list[tuple[tuple[str, ...], State]]] = field(default_factory=dict)
    seen: int = 0
    _own_seen: dict[int, int] = field(default_factory=dict)
    _rng: random.Random = field(default_factory=lambda: random.Random(0))

    @property
    def version(self) -> tuple[int, int, int]:
        """Return a value that changes whenever the evidence does."""
        return len(self.dynamic), self.seen, sum(len(v) for v in self.failures.values())

    def observe(self, t: Transition, operator: int, args: tuple[str, ...]) -> None:
        """Record which fluents changed, and sample the pre-state with what was executed.

        :param operator: an id of the operator (accumulator) the transition was learned by.
        """
        pre, post = t.state.fluents, t.next_state.fluents
        if not pre and not post:
            return
        if pre != post:
            self._changes(pre, post)
        self.seen += 1
        sample = _Sample(t.state, operator, args)
        _reservoir(self.pool, self.pool_size, self.seen, sample, self._rng)
        seen = self._own_seen[operator] = self._own_seen.get(operator, 0) + 1
        _reservoir(self.own.setdefault(operator, []), self.own_size, seen, sample, self._rng)

    def _changes(self, pre: FluentMap, post: FluentMap) -> None:
        """Record the names of the fluents that differ between ``pre`` and ``post``."""
        dynamic, decreased = self.dynamic, self.decreased
        known = 0
        for f, after in post.items():
            before = pre.get(f)
            if before is not None:
                known += 1
            if before != after and f.name not in decreased:
                dynamic.add(f.name)
                if before is None or after < before or f.arity:
                    decreased.add(f.name)
        if known != len(pre):  # fluents that became unknown
            gone = {f.name for f in pre.keys() - post.keys()}
            dynamic |= gone
            decreased |= gone
        names = sorted({f.name for f, v in post.items() if pre.get(f) != v})
        if 1 < len(names) <= 20:
            self.together.update(itertools.combinations(names, 2))

    def is_accumulator(self, name: str) -> bool:
        """Return whether ``name`` is nullary and only ever increased.

        Such a fluent is a metric like ``total-cost``: a bound on it would only record how long
        the data ran.
        """
        return name in self.dynamic and name not in self.decreased

    def failure(self, action: Atom, state: State) -> None:
        """Record a failed execution (at most 1,000 per action name are kept)."""
        kept = self.failures.setdefault(action.name, [])
        if len(kept) < 1000:
            kept.append((action.args, state))

    def groundings(self, acc: Accumulator, features: list[Atom]) -> tuple[np.ndarray, list[bool]]:
        """Return the values of ``features`` at every sampled grounding, and which were executed.

        A grounding is a sampled state with a binding of all the operator's parameters that
        satisfies its boolean preconditions and makes every feature known.
        """
        import numpy as np

        pre = sorted(acc.precondition())
        order = [f"?{i}" for i in range(acc.arity)]
        variables = set(order)
        covered = {t for a in pre for t in a.args if is_variable(t)}
        binders = []  # the fewest features that bind the parameters the preconditions leave free
        for f in features:
            free = {t for t in f.args if is_variable(t)} - covered
            if free:
                binders.append(f)
                covered |= free
        target, arity = id(acc), len(variables)
        values: list[list[float]] = []
        executed: list[bool] = []
        pooled = {id(x) for x in self.pool}
        own = [x for x in self.own.get(target, ()) if id(x) not in pooled]
        for sample in [*self.pool, *own]:
            facts, fluents = sample.indexes()
            mine = sample.operator == target
            columns = [(fluents.get(f.name, _NONE), f.args) for f in features]
            for binding in _bindings(pre, facts, {}):
                for full in _bindings(binders, fluents, binding):
                    if len(full) != arity:
                        continue
                    get = full.get
                    row = []
                    for column, fargs in columns:
                        v = column.get(tuple(map(get, fargs, fargs)))
                        if v is None:
                            break
                        row.append(v)
                    else:
                        values.append(row)
                        executed.append(mine and sample.args == tuple(map(get, order)))
        return np.array(values, dtype=float).reshape(len(values), len(features)), executed

    def failed_values(
        self, acc: Accumulator, action: str | None, features: list[Atom]
    ) -> list[dict[Atom, Fraction]]:
        """Return the feature values of the failures of ``action``.

        Only failures where the boolean preconditions held count: numeric ones must explain them.
        """
        out = []
        for args, state in self.failures.get(action, []) if action else []:
            binding = {f"?{i}": o for i, o in enumerate(args)}
            if not _boolean_holds(acc.precondition(), binding, state):
                continue
            row = {f: state.fluents.get(_ground(f, binding)) for f in features}
            if all(v is not None for v in row.values()):
                out.append({f: Fraction(v) for f, v in row.items() if v is not None})
        return out


def _reservoir(
    kept: list[_Sample], size: int, seen: int, sample: _Sample, rng: random.Random
) -> None:
    """Keep ``sample`` in a uniform sample of at most ``size`` of the ``seen`` so far."""
    if len(kept) < size:
        kept.append(sample)
        return
    j = rng.randrange(seen)
    if j < size:
        kept[j] = sample


def _ground(atom: Atom, binding: dict[str, str]) -> Atom:
    return Atom(atom.name, tuple(binding.get(t, t) for t in atom.args))


def _bindings(patterns: list[Atom], index: _Index, partial: dict[str, str]) -> list[dict[str, str]]:
    """Return every extension of ``partial`` that makes all ``patterns`` match atoms of ``index``.

    The extensions come in the order of a depth-first search (pattern by pattern, atoms in index
    order), built breadth-first.
    """
    frontier = [partial]
    for head in patterns:
        terms, width = head.args, len(head.args)
        candidates = [args for args in index.get(head.name, ()) if len(args) == width]
        extended = []
        for base in frontier:
            for args in candidates:
                binding = base
                for term, obj in zip(terms, args, strict=True):
                    if term[0] != "?":
                        if term != obj:
                            break
                        continue
                    bound = binding.get(term)
                    if bound is None:
                        if binding is base:
                            binding = dict(base)
                        binding[term] = obj
                    elif bound != obj:
                        break
                else:
                    extended.append(binding)
        if not extended:
            return []
        frontier = extended
    return frontier


def _boolean_holds(pre: frozenset[Atom], binding: dict[str, str], state: State) -> bool:
    for atom in pre:
        if all(not is_variable(t) or t in binding for t in atom.args):
            if Atom(atom.name, tuple(binding.get(t, t) for t in atom.args)) not in state.facts:
                return False
    return True
