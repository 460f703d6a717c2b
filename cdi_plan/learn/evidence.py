"""What the whole data says about numeric bounds, beyond one operator's own observations.

:class:`Evidence` records which fluent symbols some action changes (the others are static) and
which change together, a sample of observed states (and of each operator's own pre-states), and
the states where each action failed. :mod:`cdi_plan.learn.numeric_model` turns it into numeric
preconditions. numpy is imported only when the groundings are asked for: classical data never
needs it.
"""

from __future__ import annotations

import itertools
import math
import random
from collections.abc import Iterator
from dataclasses import dataclass, field
from fractions import Fraction
from typing import TYPE_CHECKING

from cdi_plan.learn.join import Index as _Index
from cdi_plan.learn.join import bindings as _bindings
from cdi_plan.model import Atom, FluentMap, State, Transition, is_variable

if TYPE_CHECKING:
    import numpy as np

    from cdi_plan.learn.accumulators import Accumulator

__all__ = ["Evidence"]

_GROUNDING_BUDGET = 300_000
"""Checks (groundings of an operator's positive preconditions, times the candidates that can
be true there) spent on its negative guards: the samples beyond are not looked at."""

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
    lowered: set[str] = field(default_factory=set)
    """Names of the fluents some transition decreased."""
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
        for f, after in post.items():
            before = pre.get(f)
            if before is not None and after < before:
                self.lowered.add(f.name)
        names = sorted({f.name for f, v in post.items() if pre.get(f) != v})
        if 1 < len(names) <= 20:
            self.together.update(itertools.combinations(names, 2))

    def varying(self) -> set[str]:
        """Return the function names with two values or more in the sampled states."""
        values: dict[str, set[object]] = {}
        out = set(self.dynamic)
        for sample in self.pool:
            for f, v in sample.state.fluents.items():
                if f.name not in out:
                    seen = values.setdefault(f.name, set())
                    seen.add(v)
                    if len(seen) > 1:
                        out.add(f.name)
        return out

    def is_accumulator(self, name: str) -> bool:
        """Return whether ``name`` is nullary and only ever increased.

        Such a fluent is a metric like ``total-cost``: a bound on it would only record how long
        the data ran.
        """
        return name in self.dynamic and name not in self.decreased

    def _samples(self) -> Iterator[_Sample]:
        """Yield every sampled state once (the pool, then the operators' own samples)."""
        seen: set[int] = set()
        for sample in itertools.chain(self.pool, *self.own.values()):
            if id(sample) not in seen:
                seen.add(id(sample))
                yield sample

    def satisfiable(self, patterns: list[Atom]) -> bool:
        """Return whether some sampled state (pooled or an operator's own) matches ``patterns``."""
        return any(_bindings(patterns, s.indexes()[0], {}) for s in self._samples())

    def implies(self, patterns: list[Atom], target: Atom, least: int = 10) -> bool:
        """Return whether ``target`` held at every match of ``patterns`` in the sampled states.

        :param least: the matches needed (fewer say nothing: ``False``).
        """
        matches = 0
        for sample in self._samples():
            facts = sample.indexes()[0]
            have = set(facts.get(target.name, ()))
            for binding in _bindings(patterns, facts, {}):
                if tuple(binding.get(t, t) for t in target.args) not in have:
                    return False
                matches += 1
        return matches >= least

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

    def negative_guards(
        self, acc: Accumulator, candidates: frozenset[Atom], need: float
    ) -> frozenset[Atom]:
        """Return the negative preconditions among ``candidates`` that the data shows matter.

        As for numeric bounds (:mod:`cdi_plan.learn.numeric`): of the sampled groundings that
        satisfy the operator's positive preconditions, ``n_in`` have the candidate false (``e``
        of them executed) and ``n_out`` true (none executed, since the candidate was false in
        every pre-state); were it no precondition, about ``n_out * (e - 1) / n_in`` executions
        would have had it true. That is its evidence; ``ln K`` more is asked of one of ``K``
        candidates. A candidate implied by the positive preconditions (``(not (holding ?b))``
        next to ``(handempty)``) is never true where they hold: no evidence, not kept.
        """
        if not candidates:
            return frozenset()
        pre = sorted(acc.precondition())
        order = tuple(f"?{i}" for i in range(acc.arity))
        cands = sorted(candidates)
        names = {c.name for c in cands}
        shapes: dict[frozenset[str], list[int]] = {}  # bound variables -> [groundings, executed]
        true = [0] * len(cands)  # groundings where each candidate was true
        pooled = {id(x) for x in self.pool}
        samples = [*self.pool, *(x for x in self.own.get(id(acc), ()) if id(x) not in pooled)]
        bound: dict[frozenset[str], set[int]] = {}  # shape -> the candidates it grounds
        budget = _GROUNDING_BUDGET
        for sample in samples:
            facts, _ = sample.indexes()
            bindings = _bindings(pre, facts, {})
            sets = {name: set(facts[name]) for name in names if name in facts}
            present = [(i, c.args, sets[c.name]) for i, c in enumerate(cands) if c.name in sets]
            budget -= len(bindings) * (1 + len(present))  # a candidate absent is false
            if budget < 0:
                break
            mine = sample.operator == id(acc)
            checks: dict[
                frozenset[str], list[tuple[int, tuple[str, ...], set[tuple[str, ...]]]]
            ] = {}
            for binding in bindings:
                shape = frozenset(binding)
                counts = shapes.setdefault(shape, [0, 0])
                counts[0] += 1
                counts[1] += mine and sample.args == tuple(binding.get(v, "") for v in order)
                todo = checks.get(shape)
                if todo is None:
                    if shape not in bound:
                        bound[shape] = {i for i, c in enumerate(cands) if _grounds(shape, c)}
                    todo = checks[shape] = [p for p in present if p[0] in bound[shape]]
                get = binding.get
                for i, args, there in todo:
                    true[i] += tuple(map(get, args, args)) in there
        allowance = math.log(len(candidates)) if len(candidates) > 1 else 0.0
        out = set()
        for c, c_true in zip(cands, true, strict=True):
            needed = {t for t in c.args if t[0] == "?"}
            grounded = [n for shape, n in shapes.items() if needed <= shape]
            total, executed = sum(n for n, _ in grounded), sum(e for _, e in grounded)
            n_in = total - c_true  # it was false wherever the operator was executed
            if n_in and c_true * max(executed - 1, 0) / n_in - allowance >= need:
                out.add(c)
        return frozenset(out)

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


def _grounds(shape: frozenset[str], atom: Atom) -> bool:
    """Return whether a binding of the variables ``shape`` grounds ``atom``."""
    return all(not is_variable(t) or t in shape for t in atom.args)


def _ground(atom: Atom, binding: dict[str, str]) -> Atom:
    return Atom(atom.name, tuple(binding.get(t, t) for t in atom.args))


def _boolean_holds(pre: frozenset[Atom], binding: dict[str, str], state: State) -> bool:
    for atom in pre:
        if all(not is_variable(t) or t in binding for t in atom.args):
            if Atom(atom.name, tuple(binding.get(t, t) for t in atom.args)) not in state.facts:
                return False
    return True
