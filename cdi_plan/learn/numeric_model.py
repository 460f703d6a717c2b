"""The numeric part of a learned operator: effects fitted exactly, preconditions with evidence.

:class:`Evidence` is what the whole data says beyond one operator's own observations: which
fluent symbols some action changes (the others are static), a sample of observed states, and the
states where each action failed. :func:`numeric_model` turns one operator's rows and that
evidence into numeric preconditions, numeric effects and notes for the report.
"""

from __future__ import annotations

import random
from collections.abc import Iterator
from dataclasses import dataclass, field
from fractions import Fraction

import numpy as np

from cdi_plan.learn.accumulators import Accumulator
from cdi_plan.learn.numeric import Grounded, changed_fluents, choose_conditions, common_features
from cdi_plan.learn.numeric_fit import (
    fit_effect,
    monomial_columns,
    monomial_matrix,
    monomials,
)
from cdi_plan.model import Atom, State, Transition, is_variable
from cdi_plan.numeric import Monomial, NumericCondition, NumericEffect

__all__ = ["Evidence", "NumericModel", "numeric_model"]

_Index = dict[str, list[tuple[tuple[str, ...], Fraction]]]


@dataclass(slots=True)
class Evidence:
    """Data-wide facts used to decide which numeric bounds matter.

    :ivar pool_size: how many distinct observed pre-states to keep (a uniform sample), each with
        the operator and grounding executed there.
    """

    pool_size: int = 500
    dynamic: set[str] = field(default_factory=set)
    decreased: set[str] = field(default_factory=set)
    pool: list[tuple[State, int, tuple[str, ...], _Index, _Index]] = field(default_factory=list)
    failures: dict[str, list[tuple[tuple[str, ...], State]]] = field(default_factory=dict)
    seen: int = 0
    _rng: random.Random = field(default_factory=lambda: random.Random(0))

    @property
    def version(self) -> tuple[int, int, int]:
        """Return a value that changes whenever the evidence does."""
        return len(self.dynamic), self.seen, sum(len(v) for v in self.failures.values())

    def observe(self, t: Transition, operator: int, args: tuple[str, ...]) -> None:
        """Record which fluents changed, and sample the pre-state with what was executed.

        :param operator: an id of the operator (accumulator) the transition was learned by.
        """
        s, s2 = t.state, t.next_state
        if not s.fluents and not s2.fluents:
            return
        for f in s.fluents.keys() | s2.fluents.keys():
            before, after = s.value(f), s2.value(f)
            if before != after:
                self.dynamic.add(f.name)
                if before is None or after is None or after < before or f.arity:
                    self.decreased.add(f.name)
        self.seen += 1
        entry = (s, operator, args, _facts_index(s), _index(s))
        if len(self.pool) < self.pool_size:
            self.pool.append(entry)
            return
        j = self._rng.randrange(self.seen)
        if j < self.pool_size:
            self.pool[j] = entry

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
        compiled = [(f.name, f.args) for f in features]
        values: list[list[float]] = []
        executed: list[bool] = []
        for state, op, args, facts, fluents in self.pool:
            fl = state.fluents
            for binding in _bindings(pre, facts, {}):
                for full in _bindings(binders, fluents, binding):
                    if len(full) != len(variables):
                        continue
                    row = []
                    for name, fargs in compiled:
                        v = fl.get(Atom(name, tuple(full.get(t, t) for t in fargs)))
                        if v is None:
                            break
                        row.append(float(v))
                    else:
                        values.append(row)
                        executed.append(op == id(acc) and args == tuple(full[v] for v in order))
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


def _ground(atom: Atom, binding: dict[str, str]) -> Atom:
    return Atom(atom.name, tuple(binding.get(t, t) for t in atom.args))


def _facts_index(state: State) -> _Index:
    out: _Index = {}
    for a in state.facts:
        out.setdefault(a.name, []).append((a.args, Fraction(1)))
    return out


def _index(state: State) -> _Index:
    out: _Index = {}
    for f, v in state.fluents.items():
        out.setdefault(f.name, []).append((f.args, Fraction(v)))
    return out


def _bindings(
    patterns: list[Atom], index: _Index, partial: dict[str, str]
) -> Iterator[dict[str, str]]:
    """Yield every extension of ``partial`` that makes all ``patterns`` match atoms of ``index``."""
    if not patterns:
        yield partial
        return
    head, rest = patterns[0], patterns[1:]
    terms = head.args
    for args, _ in index.get(head.name, ()):
        if len(args) != len(terms):
            continue
        binding = partial
        for term, obj in zip(terms, args, strict=True):
            if term[0] != "?":
                if term != obj:
                    break
                continue
            bound = binding.get(term)
            if bound is None:
                if binding is partial:
                    binding = dict(partial)
                binding[term] = obj
            elif bound != obj:
                break
        else:
            yield from _bindings(rest, index, binding)


def _boolean_holds(pre: frozenset[Atom], binding: dict[str, str], state: State) -> bool:
    for atom in pre:
        if all(not is_variable(t) or t in binding for t in atom.args):
            if Atom(atom.name, tuple(binding.get(t, t) for t in atom.args)) not in state.facts:
                return False
    return True


@dataclass(frozen=True, slots=True)
class NumericModel:
    """Numeric preconditions and effects of one operator (internal variables ``?0, ?1, ...``)."""

    conditions: tuple[NumericCondition, ...] = ()
    effects: tuple[NumericEffect, ...] = ()
    notes: tuple[str, ...] = ()


def numeric_model(
    acc: Accumulator,
    evidence: Evidence,
    action: str | None,
    *,
    safe: bool = False,
    min_evidence: float = 3.0,
) -> NumericModel:
    """Fit the numeric effects and choose the numeric preconditions of one operator."""
    rows = acc.numeric.lifted(frozenset(acc.constants))
    if not rows:
        return NumericModel()
    features = common_features(rows)
    effects, notes = [], []
    for target in changed_fluents(rows):
        fit = fit_effect(target, rows, features)
        if fit is None:
            notes.append(f"no consistent numeric effect on {target}: left out")
            continue
        effects.append(fit.effect)
        if not fit.determined:
            notes.append(f"{target}: effect fitted on {fit.rows} observation(s) only")
    if not safe:  # metrics such as total-cost never gate an action
        features = [f for f in features if not evidence.is_accumulator(f.name)]
    monos = monomials(features)
    grounded = None if safe else _grounded(evidence, acc, action, features, monos)
    conditions = choose_conditions(
        rows,
        monos,
        lambda f: f.name in evidence.dynamic and not evidence.is_accumulator(f.name),
        grounded,
        safe=safe,
        min_evidence=min_evidence,
    )
    return NumericModel(conditions, tuple(effects), tuple(notes))


def _grounded(
    evidence: Evidence,
    acc: Accumulator,
    action: str | None,
    features: list[Atom],
    monos: list[Monomial],
) -> Grounded:
    """Return the float monomial values of the sampled groundings and of the failures."""
    base, executed = evidence.groundings(acc, features)
    failed = evidence.failed_values(acc, action, features)
    fmatrix = monomial_matrix(failed, features, monos) if failed else np.zeros((0, len(monos)))
    return Grounded(
        monomial_columns(base, features, monos), np.array(executed, dtype=bool), fmatrix
    )
