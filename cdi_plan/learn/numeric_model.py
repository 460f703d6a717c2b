"""The numeric part of a learned operator: effects fitted exactly, preconditions with evidence.

:func:`numeric_model` turns one operator's rows and the data-wide
:class:`~cdi_plan.learn.evidence.Evidence` into numeric preconditions, numeric effects and notes
for the report. It imports numpy: the learner imports this module only for numeric data.
"""

from __future__ import annotations

from collections.abc import Callable
from fractions import Fraction

import numpy as np

from cdi_plan.learn.accumulators import Accumulator
from cdi_plan.learn.evidence import Evidence
from cdi_plan.learn.numeric import Grounded, choose_conditions
from cdi_plan.learn.numeric_fit import (
    feature_matrix,
    fit_effect,
    monomial_columns,
    monomial_matrix,
    monomials,
)
from cdi_plan.learn.numeric_rows import NumericModel, changed_fluents, common_features
from cdi_plan.model import Atom
from cdi_plan.numeric import Expr, Monomial, NumericCondition, NumericEffect

__all__ = ["NumericModel", "numeric_model"]


def numeric_model(
    acc: Accumulator,
    evidence: Evidence,
    action: str | None,
    *,
    safe: bool = False,
    min_evidence: float = 3.0,
    unseen: str = "open",
) -> NumericModel:
    """Fit the numeric effects and choose the numeric preconditions of one operator.

    :param unseen: ``hull`` closes the bounds the data never showed (:func:`_hulls`); ``open``
        leaves them open.
    """
    rows = acc.numeric.lifted(frozenset(acc.constants))
    if not rows:
        return NumericModel()
    features = common_features(rows)
    base = feature_matrix([pre for pre, _ in rows], features)
    effects, notes = [], []
    changed = changed_fluents(rows)
    for target in changed:
        fit = fit_effect(target, rows, features, base)
        if fit is None:
            notes.append(f"no consistent numeric effect on {target}: left out")
            continue
        effects.append(fit.effect)
        if not fit.determined:
            notes.append(f"{target}: effect fitted on {fit.rows} observation(s) only")
    gating = features
    if not safe:  # metrics such as total-cost never gate an action
        gating = [f for f in features if not evidence.is_accumulator(f.name)]
    monos = monomials(gating)
    grounded = None if safe else _grounded(evidence, acc, action, gating, monos)
    conditions = choose_conditions(
        rows,
        monos,
        lambda f: f.name in evidence.dynamic and not evidence.is_accumulator(f.name),
        grounded,
        safe=safe,
        min_evidence=min_evidence,
        base=base,
        changes=set(changed).__contains__,
        consumed=frozenset(m for e in effects for m, _ in e.expr.terms if len(m) > 1),
        related=_relation(evidence, effects),
    )
    if unseen == "hull" and not safe:
        conditions += _hulls(acc, rows, effects, conditions)
    return NumericModel(conditions, tuple(effects), tuple(notes))


def _hulls(
    acc: Accumulator,
    rows: list[tuple[dict[Atom, Fraction], dict[Atom, Fraction]]],
    effects: list[NumericEffect],
    conditions: tuple[NumericCondition, ...],
) -> tuple[NumericCondition, ...]:
    """Return the safe hull of each fluent the operator can push without limit.

    An operator that does not delete its own preconditions can be applied again and again; if
    one of its effects always moved a fluent the same way (``increase rate 1``) and no chosen
    guard bounds it that way, a planner can push it forever (fo-counters' ``increase_rate``
    has ``rate + 1 <= 10``, a bound no walk of 50 steps reaches). The hull bounds it at the
    farthest value observed before the operator: sound on the data, and the state space
    becomes finite. (The price: a test problem that needs more than the data showed is
    unsolvable; ``open``, the default, leaves such bounds open.)
    """
    _, delete = acc.effects()
    if delete & acc.precondition():
        return ()
    out = []
    for effect in effects:
        f = effect.fluent
        if effect.kind == "assign" or f.name == "total-cost":
            continue
        deltas = [post[f] - pre[f] for pre, post in rows if f in pre and f in post]
        up = all(d > 0 for d in deltas)
        if not deltas or not (up or all(d < 0 for d in deltas)):
            continue
        if any(_bounds(c, f, up) for c in conditions):
            continue
        values = [pre[f] for pre, _ in rows if f in pre]
        edge = max(values) if up else min(values)
        expr = Expr.of([((f,), 1), ((), -edge)])
        out.append(NumericCondition(expr, "<=" if up else ">="))
    return tuple(out)


def _bounds(cond: NumericCondition, f: Atom, up: bool) -> bool:
    """Return whether ``cond`` limits ``f`` from above (``up``) or below."""
    coef = sum((c for m, c in cond.expr.terms if m == (f,)), Fraction(0))
    if coef == 0:
        return False
    if cond.op == "=":
        return True
    upper = (cond.op in ("<=", "<")) == (coef > 0)
    return upper == up


def _relation(evidence: Evidence, effects: list[NumericEffect]) -> Callable[[Atom, Atom], bool]:
    """Return whether two fluents are tied by the dynamics.

    They are when they are of one function, when some transition changed both, or when one of
    this operator's effects on one is an expression of the other (``increase value rate``).
    """
    pairs = set(evidence.together)
    for e in effects:
        for f in e.expr.fluents():
            pairs.add(_pair(e.fluent.name, f.name))

    def related(a: Atom, b: Atom) -> bool:
        return a.name == b.name or _pair(a.name, b.name) in pairs

    return related


def _pair(a: str, b: str) -> tuple[str, str]:
    return (a, b) if a <= b else (b, a)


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
