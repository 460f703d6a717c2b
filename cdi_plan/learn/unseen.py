"""Bounds the data never hit: what a learned operator may do beyond everything observed.

A random walk rarely drains a battery or fills a bucket: the true guards ``battery >= 1`` and
``carrying + 1 <= max_carry`` then have no evidence (:mod:`cdi_plan.learn.numeric`), and the
learned operators let a planner fly on an empty battery (invalid plans) or fill a bucket
forever (a search without end). Three readings (``LearnerConfig.unseen_bounds``):

- ``open``: no bound;
- ``hull``: every fluent an operator pushes one way only, and that no chosen guard bounds that
  way, is bounded at the farthest value observed before the operator (sound on the data, a
  finite state space; a test problem that needs more than the walks reached is unsolvable);
- ``auto`` (the default), for the fluents no relational guard of any operator mentions (a
  coordinate that a guard compares with the problem's own values, sailing's ``x + y >= d``,
  must be free to reach them): a fluent an operator only ever *decreases* and that never went
  below 0 is a resource, kept non-negative (``battery - 1 >= 0``, the usual guard, which grows
  with the problem's supply); a *level*, a fluent some transition lowers and this operator
  only ever raises, gets the hull when the operator can raise it again and again (it deletes
  none of its own preconditions: ``load`` raises ``carrying``, ``retrieve`` a sled's
  supplies); a counter no transition ever lowers (``poured``, how much a plant got) is left
  open, since a goal may ask for more of it than the walks reached.

Accumulators (nullary fluents only ever increased, ``total-cost``) are never bounded.
"""

from __future__ import annotations

from collections.abc import Iterable, Set
from fractions import Fraction

from cdi_plan.learn.accumulators import Accumulator
from cdi_plan.learn.evidence import Evidence
from cdi_plan.learn.numeric_rows import NumericModel, Values
from cdi_plan.model import Atom
from cdi_plan.numeric import Expr, NumericCondition

__all__ = ["relational", "unseen_bounds"]

TOTAL_COST = "total-cost"


def relational(models: Iterable[NumericModel], varying: Set[str]) -> set[str]:
    """Return the fluent names that a guard compares with another fluent that varies.

    :param varying: the function names with more than one value in the data (a static fluent
        that never varied, such as a grid's ``minx``, is a constant in disguise).
    """
    out: set[str] = set()
    for model in models:
        for cond in model.conditions:
            names = {f.name for m, _ in cond.expr.terms for f in m}
            if len(names & varying) >= 2:
                out |= names
    return out


def unseen_bounds(
    acc: Accumulator, model: NumericModel, mode: str, guarded: Set[str], evidence: Evidence
) -> tuple[NumericCondition, ...]:
    """Return the bounds ``mode`` adds to one operator (see the module docstring).

    :param guarded: the fluent names relational guards mention (:func:`relational`), left
        alone in ``auto``.
    """
    if mode == "open" or not model.effects:
        return ()
    rows = acc.numeric.lifted(frozenset(acc.constants))
    _, delete = acc.effects()
    repeatable = not delete & acc.precondition()
    out = []
    for effect in model.effects:
        f = effect.fluent
        if effect.kind == "assign" or f.name == TOTAL_COST or evidence.is_accumulator(f.name):
            continue
        deltas = [post[f] - pre[f] for pre, post in rows if f in pre and f in post]
        up = bool(deltas) and all(d > 0 for d in deltas)
        if not up and not (deltas and all(d < 0 for d in deltas)):
            continue
        if any(_bounds(c, f, up) for c in model.conditions):
            continue
        if mode == "auto" and (f.name in guarded or (up and f.name not in evidence.lowered)):
            continue
        bound = _bound(f, effect.expr, rows, up, mode, repeatable)
        if bound is not None:
            out.append(bound)
    return tuple(out)


def _bound(
    f: Atom, delta: Expr, rows: list[tuple[Values, Values]], up: bool, mode: str, repeatable: bool
) -> NumericCondition | None:
    before = [pre[f] for pre, _ in rows if f in pre]
    after = [post[f] for _, post in rows if f in post]
    if mode == "auto" and not up:
        if min(after) < 0:
            return None
        return NumericCondition(Expr.of([((f,), 1)]) + delta, ">=")  # f + delta >= 0: post >= 0
    if not repeatable:
        return None
    edge = max(before) if up else min(before)
    return NumericCondition(Expr.of([((f,), 1), ((), -edge)]), "<=" if up else ">=")


def _bounds(cond: NumericCondition, f: Atom, up: bool) -> bool:
    """Return whether ``cond`` limits ``f`` from above (``up``) or below."""
    coef = sum((c for m, c in cond.expr.terms if m == (f,)), Fraction(0))
    if coef == 0:
        return False
    if cond.op == "=":
        return True
    upper = (cond.op in ("<=", "<")) == (coef > 0)
    return upper == up
