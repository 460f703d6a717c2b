"""The numeric preconditions one operator's observations support (docs/learning.md).

For every fluent the operator's actions change and each direction, the candidates are the plain
bound (``x >= min``, ``x <= max``) and the relational ones (``x ± y >= m``, ``y`` another fluent
or a product of two), taken from the pre-states. They are chosen greedily, most evidence first
(:meth:`_Scorer.scores`): executions beyond the bound the data would show, or failed executions
it explains; a constant taken from the data needs ``ln K`` more (:func:`_allowance`); a bound
without enough evidence given the others is dropped again (:func:`_prune`); a relational guard
whose other side the walks passed without executing is closed at the farthest executed value
(:func:`_far_sides`). ``safe`` mode keeps every bound that holds on the data (an octagon, in the
spirit of N-SAM's convex hull).
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from fractions import Fraction

import numpy as np

from cdi_plan.learn.numeric_canonical import merge_equalities, orientation_key
from cdi_plan.learn.numeric_fit import feature_matrix, monomial_columns
from cdi_plan.learn.numeric_rows import Values, common_features
from cdi_plan.model import Atom
from cdi_plan.numeric import Expr, Monomial, NumericCondition

__all__ = ["Grounded", "choose_conditions"]


@dataclass(frozen=True, slots=True)
class Grounded:
    """Float feature values where the operator could have been executed, for evidence.

    :ivar values: one row per (sampled state, binding satisfying the boolean preconditions),
        one column per monomial.
    :ivar executed: whether the operator was executed with that binding there.
    :ivar failed: the monomial values of failed executions (boolean preconditions holding).
    """

    values: np.ndarray
    executed: np.ndarray
    failed: np.ndarray


@dataclass(frozen=True, slots=True)
class _Candidate:
    coefs: tuple[tuple[int, int], ...]  # (monomial index, +1/-1)
    op: str  # ">=" or "<="
    snapped: bool  # the bound is 0, not the data's extreme
    level: int = 1  # simplicity: 1 simplest, 4 a product (see _level)

    def vector(self, width: int) -> np.ndarray:
        v = np.zeros(width)
        for j, c in self.coefs:
            v[j] = c
        return v


def choose_conditions(
    rows: Sequence[tuple[Values, Values]],
    monos: Sequence[Monomial],
    dynamic: Callable[[Atom], bool],
    grounded: Grounded | None,
    *,
    safe: bool = False,
    min_evidence: float = 3.0,
    base: np.ndarray | None = None,
    changes: Callable[[Atom], bool] = lambda _: True,
    consumed: frozenset[Monomial] = frozenset(),
    related: Callable[[Atom, Atom], bool] = lambda _a, _b: True,
) -> tuple[NumericCondition, ...]:
    """Return the numeric preconditions the rows support (see the module docstring).

    :param monos: the monomials over the features known in every pre-state (degree 1 first).
    :param dynamic: whether a lifted fluent is changed by some action.
    :param grounded: the evidence; ``None`` with ``safe``.
    :param changes: whether a lifted fluent is changed by this operator (guards are bounds on
        fluents it leaves alone).
    :param base: ``feature_matrix`` of the pre-states over ``common_features(rows)``, if known.
    :param consumed: the products of fluents the operator's numeric effects use (zenotravel's
        ``distance * slow-burn``): a guard on one of them is a resource check, as simple as a
        sum (:func:`_level`).
    :param related: whether the dynamics tie two dynamic fluents together (one action changes
        both, or one's change is an expression of the other): a sum of unrelated ones
        (``water_reserve + y(?a)``) is a guard only with as much evidence as a product.
    """
    pres = [pre for pre, _ in rows]
    if not pres or not monos:
        return ()
    features = common_features(rows)
    if base is None:
        base = feature_matrix(pres, features)
    data = monomial_columns(base, features, monos)
    exact = _ExactRows(pres, monos)
    cands = _candidates(monos, dynamic, safe, data, consumed, related)
    if safe:
        return _finish([(c, _bound(c, exact)) for c in cands], monos)
    assert grounded is not None
    score = _Scorer(data, grounded, min_evidence, _allowance(cands, data))
    products = sum(1 for c in cands if c.level == 4)
    score.product_penalty = min_evidence + (float(np.log(products)) if products > 1 else 0.0)
    chosen = _forward(cands, score, exact, len(monos))
    chosen = _prune(chosen, score, monos, changes, exact)
    mask = _inside(chosen, grounded.values)
    return _finish(chosen + _far_sides(chosen, monos, changes, exact, grounded.values[mask]), monos)


def _allowance(cands: Sequence[_Candidate], data: np.ndarray) -> dict[int, float]:
    """Return the evidence a bound with a constant from the data needs on top of the others.

    There are many such candidates (``x + y >= -8``, ``d + x >= -17``, ``x1 + x2 <= 6``), and
    were none of them a precondition, chance alone would show about ``K * exp(-e)`` of the ``K``
    of them with evidence ``e`` or more (the evidence is minus the log of the chance of seeing no
    execution beyond a bound that does not matter): ``ln K`` more is asked of them (Bonferroni).
    The simplest guards are tested first (:func:`_forward`), so a candidate of level ``L``
    counts only the ``K`` candidates of level ``L`` or lower: one level-1 bound among 30 needs
    ``ln 30``, not the ``ln 1000`` of all an operator's candidates.

    :return: the allowance of each level (a dict from level to evidence).
    """
    fitted = [c.level for c in cands if _fitted(c, _float_bound(c, data))]
    out = {}
    for level in (1, 2, 3, 4):
        k = sum(1 for f in fitted if f <= level)
        out[level] = float(np.log(k)) if k > 1 else 0.0
    return out


def _fitted(cand: _Candidate, bound: float) -> bool:
    """Return whether the candidate's constant is a value taken from the data (not a relation)."""
    return not cand.snapped and bound != 0


def _float_bound(cand: _Candidate, data: np.ndarray) -> float:
    if cand.snapped or not len(data):
        return 0.0
    values = data @ cand.vector(data.shape[1])
    return float(values.min() if cand.op == ">=" else values.max())


def _forward(
    cands: list[_Candidate], score: _Scorer, exact: _ExactRows, width: int
) -> list[tuple[_Candidate, Fraction]]:
    """Choose bounds greedily, the one with the most evidence first, while one has enough.

    The simplest guards come first (:func:`_level`): only when no guard of level 1 has enough
    evidence left are those of level 2 considered, and so on up to products. A product of unrelated
    fluents can cut off more of the sampled groundings than the true guard does (pouring
    happened where ``carrying >= x(?a) * x(?p)``, because the training grids were small), and
    chosen first it would leave the true guards (``x(?a) = x(?p)``) no evidence.
    """
    chosen: list[tuple[_Candidate, Fraction]] = []
    cands = list(cands)
    for level in (1, 2, 3, 4):
        while len(chosen) < 2 * width:
            mask = _inside(chosen, score.grounded.values)
            fmask = _inside(chosen, score.grounded.failed)
            best = score.best([c for c in cands if c.level <= level], mask, fmask)
            if best is None:
                break
            chosen.append((best, _bound(best, exact)))
            cands.remove(best)
    return chosen


def _prune(
    chosen: list[tuple[_Candidate, Fraction]],
    score: _Scorer,
    monos: Sequence[Monomial],
    changes: Callable[[Atom], bool],
    exact: _ExactRows,
) -> list[tuple[_Candidate, Fraction]]:
    """Drop, weakest first, the bounds without enough evidence once all the others are chosen.

    A bound chosen early may be implied by later ones (sailing's ``y - d >= 1.5``, nearly the sum
    of ``x + y >= d`` and ``y - x >= d``), and a bound chosen late may stand in for the far side
    of a guard (``d + x >= -17`` cutting off what ``y - x <= d + 25`` would): each bound is
    scored again on the groundings that satisfy all the other bounds and the far sides
    (:func:`_far_sides`) the others close. Of two bounds that stand in for each other, the less
    simple one goes (:func:`_level`), and a difference of one function with a bound of 0 is
    never dropped (soundness first: on a walk that watered one border's plants only,
    ``x(?a) <= minx`` takes all the evidence of ``x(?a) = x(?p)``).
    """
    chosen = list(chosen)
    values, failed = score.grounded.values, score.grounded.failed
    while chosen:
        weakest: tuple[int, float, int] | None = None
        for i, (cand, bound) in enumerate(chosen):
            others = chosen[:i] + chosen[i + 1 :]
            far = _far_sides(others, monos, changes, exact, values[_inside(others, values)])
            if (cand.level == 1 and bound == 0) or any(_same(cand, bound, *s) for s in far):
                continue  # coordinates compared, or another guard's far side: kept
            others += far
            evidence = score.evidence(cand, _inside(others, values), _inside(others, failed))
            key = (-cand.level, evidence, i)  # the least simple first, then the weakest
            if evidence < score.need and (weakest is None or key < weakest):
                weakest = key
        if weakest is None:
            break
        del chosen[weakest[2]]
    return chosen


def _same(a: _Candidate, a_bound: Fraction, b: _Candidate, b_bound: Fraction) -> bool:
    """Return whether two bounds are the same half-space (``e >= m`` is ``-e <= -m``)."""
    if (a.coefs, a.op) == (b.coefs, b.op):
        return a_bound == b_bound
    return (a.coefs, a.op) == (_negated(b.coefs), _FLIP[b.op]) and a_bound == -b_bound


def _inside(chosen: Sequence[tuple[_Candidate, Fraction]], matrix: np.ndarray) -> np.ndarray:
    """Return which rows of ``matrix`` satisfy every chosen bound."""
    mask = np.ones(len(matrix), dtype=bool)
    for cand, bound in chosen:
        mask &= _satisfies(cand, bound, matrix)
    return mask


_FLIP = {">=": "<=", "<=": ">="}


def _far_sides(
    chosen: Sequence[tuple[_Candidate, Fraction]],
    monos: Sequence[Monomial],
    changes: Callable[[Atom], bool],
    exact: _ExactRows,
    visited: np.ndarray,
) -> list[tuple[_Candidate, Fraction]]:
    """Close the open side of relational guards that the walks went past.

    A guard is a chosen relation (a bound of 0) between two or more monomials, none of whose
    fluents the operator changes: ``x + y >= d``, a rescue within reach. A bound on what the
    operator changes is a resource or range check (``value + 1 <= max_int``, ``fuel >= distance
    * burn``) whose other side the effect looks after; a bound with an offset taken from the data
    (``d + x <= 7``) is no relation worth extending.

    When a guard's other side was not chosen, but some sampled grounding that satisfies the
    chosen bounds (``visited``) lies beyond the farthest executed value of the guard's
    expression, the data never showed the operator applicable out there: too little evidence for
    a precondition of its own (``min_evidence``), enough to take the safe side. That side is
    bounded at the farthest executed value, as a convex hull would be, but along the relation,
    so that it moves with the problem's values instead of copying them. Where the executions
    reach as far as anything visited (``onboard <= zoom-limit``, flown with ``onboard = 0``),
    the guard stays one-sided.
    """
    have = {(c.coefs, c.op) for c, _ in chosen}
    have |= {(_negated(c.coefs), _FLIP[c.op]) for c, _ in chosen}
    out = []
    for cand, near in chosen:
        far = _Candidate(cand.coefs, _FLIP[cand.op], False, cand.level)
        if len(cand.coefs) < 2 or near != 0 or (far.coefs, far.op) in have:
            continue
        if any(changes(f) for j, _ in cand.coefs for f in monos[j]):
            continue
        bound = _bound(far, exact)
        if _satisfies(far, bound, visited).all():
            continue
        have |= {(far.coefs, far.op), (_negated(far.coefs), cand.op)}
        out.append((far, bound))
    return out


def _negated(coefs: tuple[tuple[int, int], ...]) -> tuple[tuple[int, int], ...]:
    return tuple((j, -c) for j, c in coefs)


class _ExactRows:
    """Exact monomial values of the pre-states, computed only for the columns asked for."""

    def __init__(self, pres: Sequence[Values], monos: Sequence[Monomial]) -> None:
        self.pres, self.monos = pres, monos
        self._cols: dict[int, list[Fraction]] = {}

    def column(self, j: int) -> list[Fraction]:
        col = self._cols.get(j)
        if col is None:
            col = []
            for p in self.pres:
                v = Fraction(1)
                for f in self.monos[j]:
                    v *= p[f]
                col.append(v)
            self._cols[j] = col
        return col


def _candidates(
    monos: Sequence[Monomial],
    dynamic: Callable[[Atom], bool],
    safe: bool,
    data: np.ndarray,
    consumed: frozenset[Monomial] = frozenset(),
    related: Callable[[Atom, Atom], bool] = lambda _a, _b: True,
) -> list[_Candidate]:
    exprs = _expressions(monos, dynamic, safe)
    if not exprs:
        return []
    vectors = np.zeros((data.shape[1], len(exprs)))
    for e, coefs in enumerate(exprs):
        for j, c in coefs:
            vectors[j, e] = c
    values = data @ vectors
    lows, highs = values.min(axis=0).tolist(), values.max(axis=0).tolist()
    out: list[_Candidate] = []
    for coefs, low, high in zip(exprs, lows, highs, strict=True):
        key = tuple(sorted(coefs))
        level = _level(key, monos, dynamic, consumed, related)
        for op, extreme in ((">=", low), ("<=", high)):
            out.append(_Candidate(key, op, False, level))
            if len(coefs) > 1 and not safe and (extreme > 0 if op == ">=" else extreme < 0):
                out.append(_Candidate(key, op, True, level))
    return list(dict.fromkeys(out))


def _level(
    coefs: tuple[tuple[int, int], ...],
    monos: Sequence[Monomial],
    dynamic: Callable[[Atom], bool],
    consumed: frozenset[Monomial] = frozenset(),
    related: Callable[[Atom, Atom], bool] = lambda _a, _b: True,
) -> int:
    """Return how simple a left-hand side is: the guards tried first have the lowest level.

    1: the difference of two fluents of one function (``x(?a) - x(?p)``: coordinates, an
    equality when both sides are kept); 2: one fluent against a constant (``carrying >= 1``)
    or against a static fluent (``carrying <= max_carry``; when both fit the data, the
    smaller constant wins, :meth:`_Scorer.best`: ``value + 1 <= max_int`` moves with the
    problem where ``value <= 5`` copies one); 3: any
    other sum of plain fluents (``x + y >= d``), or one with products the operator's effects use
    (``fuel >= distance * burn``, ``consumed``); 4: any other product of fluents, or a sum of
    dynamic fluents the dynamics do not relate (``water_reserve + y(?a) <= 20``), which needs
    ``min_evidence`` and the logarithm of the number of such candidates more evidence
    (``_Scorer.product_penalty``): ``water_reserve * y(?a)`` can separate a walk's executions
    by chance. On small training grids the plants the walks watered can all lie on one border,
    so ``x(?a) <= minx`` fits them as well as ``x(?a) = x(?p)`` and cuts off more: tried first,
    the coordinates win.
    """
    terms = [monos[j] for j, _ in coefs]
    if any(len(m) > 1 for m in terms):
        return 3 if all(len(m) == 1 or m in consumed for m in terms) else 4
    if len(terms) == 1:
        return 2
    if len(terms) == 2 and coefs[0][1] != coefs[1][1]:  # a difference
        a, b = terms[0][0], terms[1][0]
        if a.name == b.name:
            return 1
        if not dynamic(a) or not dynamic(b):
            return 2
    moving = [m[0] for m in terms if dynamic(m[0])]
    if any(not related(a, b) for a, b in itertools.combinations(moving, 2)):
        return 4  # a sum of fluents the dynamics never tie together
    return 3


def _expressions(
    monos: Sequence[Monomial], dynamic: Callable[[Atom], bool], safe: bool
) -> list[tuple[tuple[int, int], ...]]:
    """Return the candidate left-hand sides as ``(monomial index, +1/-1)`` terms."""
    singles = [j for j, m in enumerate(monos) if len(m) == 1]
    exprs: list[tuple[tuple[int, int], ...]] = []
    for i in singles:
        x = monos[i][0]
        if not safe and not dynamic(x):
            continue
        exprs.append(((i, 1),))
        for j, m in enumerate(monos):
            if j != i and x not in m and not (safe and len(m) > 1):
                exprs += [((i, 1), (j, 1)), ((i, 1), (j, -1))]
        if not safe and len(singles) <= 8:
            for j, k in itertools.combinations([j for j in singles if j != i], 2):
                for sj, sk in itertools.product((1, -1), repeat=2):
                    exprs.append(((i, 1), (j, sj), (k, sk)))
    return _distinct(exprs)


def _distinct(
    exprs: Sequence[tuple[tuple[int, int], ...]],
) -> list[tuple[tuple[int, int], ...]]:
    """Return the expressions, each up to its sign once (the first occurrence kept).

    ``d + x - y >= m`` and ``y - d - x <= -m`` are one half-space; listed twice, it would count
    twice among the candidates whose number sets the allowance (:func:`_allowance`).
    """
    out: dict[tuple[tuple[int, int], ...], tuple[tuple[int, int], ...]] = {}
    for coefs in exprs:
        key = tuple(sorted(coefs))
        if key[0][1] < 0:
            key = _negated(key)
        out.setdefault(key, coefs)
    return list(out.values())


def _bound(cand: _Candidate, exact: _ExactRows) -> Fraction:
    if cand.snapped:
        return Fraction(0)
    cols = [(c, exact.column(j)) for j, c in cand.coefs]
    values = [sum((c * col[r] for c, col in cols), Fraction(0)) for r in range(len(exact.pres))]
    return min(values) if cand.op == ">=" else max(values)


def _satisfies(cand: _Candidate, bound: Fraction, matrix: np.ndarray) -> np.ndarray:
    if len(matrix) == 0:
        return np.zeros(0, dtype=bool)
    values = matrix @ cand.vector(matrix.shape[1])
    slack = 1e-9 * max(1.0, abs(float(bound)))
    if cand.op == ">=":
        return np.asarray(values >= float(bound) - slack)
    return np.asarray(values <= float(bound) + slack)


class _Scorer:
    """The evidence of candidate bounds on the sampled groundings (see :meth:`scores`)."""

    def __init__(
        self, data: np.ndarray, grounded: Grounded, need: float, allowance: dict[int, float]
    ) -> None:
        self.data, self.grounded, self.need, self.allowance = data, grounded, need, allowance
        self.product_penalty = 0.0
        """What a product guard not used by the effects must show on top (:func:`_level`)."""

    def scores(
        self, cands: Sequence[_Candidate], mask: np.ndarray, fmask: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Return the evidence of each candidate on the masked groundings, and its bound.

        Of the groundings that satisfy the boolean preconditions (and the bounds already
        chosen: ``mask``), ``n_in`` lie inside the bound, ``e`` of them executed, ``n_out``
        outside, none executed. Were the bound irrelevant, about ``n_out * (e - 1) / n_in``
        executions would lie outside (the rate estimated low: one execution is no rate): that is
        the evidence, less the allowance for a constant taken from the data
        (:func:`_allowance`). A failed execution violating the bound counts ``need`` by itself.
        """
        width = self.data.shape[1]
        vectors = np.stack([c.vector(width) for c in cands], axis=1)  # width x C
        lower = np.array([c.op == ">=" for c in cands])
        projected = self.data @ vectors
        extremes = np.where(lower, projected.min(axis=0), projected.max(axis=0))
        snapped = np.array([c.snapped for c in cands])
        bounds = np.where(snapped, 0.0, extremes)
        slack = 1e-9 * np.maximum(1.0, np.abs(bounds))
        scores = np.zeros(len(cands))
        rows = self.grounded.values[mask]
        if len(rows):
            values = rows @ vectors
            inside = np.where(lower, values >= bounds - slack, values <= bounds + slack)
            n_in = inside.sum(axis=0)
            executed = (inside & self.grounded.executed[mask][:, None]).sum(axis=0)
            with np.errstate(divide="ignore", invalid="ignore"):
                scores = np.where(
                    n_in > 0, (len(rows) - n_in) * np.maximum(executed - 1, 0) / n_in, 0.0
                )
        fitted = ~snapped & (bounds != 0)
        products = np.array([c.level == 4 for c in cands])
        allowance = np.array([self.allowance.get(c.level, 0.0) for c in cands])
        penalty = np.where(fitted, allowance, 0.0) + np.where(products, self.product_penalty, 0.0)
        scores = np.maximum(scores - penalty, 0.0)
        failed = self.grounded.failed[fmask]
        if len(failed):
            fv = failed @ vectors
            outside = np.where(lower, fv < bounds - slack, fv > bounds + slack)
            scores = scores + self.need * outside.sum(axis=0)
        return scores, bounds

    def evidence(self, cand: _Candidate, mask: np.ndarray, fmask: np.ndarray) -> float:
        """Return the evidence of one candidate."""
        return float(self.scores([cand], mask, fmask)[0][0])

    def best(
        self, cands: Sequence[_Candidate], mask: np.ndarray, fmask: np.ndarray
    ) -> _Candidate | None:
        """Return the candidate with the most evidence (at least ``need``)."""
        if not cands:
            return None
        scores, bounds = self.scores(cands, mask, fmask)
        best: _Candidate | None = None
        best_key: tuple[float, bool, float, int] | None = None
        for cand, score, bound in zip(cands, scores.tolist(), bounds.tolist(), strict=True):
            if score < self.need:
                continue
            # ties: a bound of 0, then the smallest constant (a bound relative to another
            # fluent, such as value + 1 <= max_int, over a copy of this problem's number), then
            # fewer terms
            key = (round(score, 9), cand.snapped, -abs(bound), -len(cand.coefs))
            if best_key is None or key > best_key:
                best, best_key = cand, key
        return best


def _finish(
    chosen: Sequence[tuple[_Candidate, Fraction]], monos: Sequence[Monomial]
) -> tuple[NumericCondition, ...]:
    out: dict[tuple[Expr, str], NumericCondition] = {}
    for cand, bound in chosen:
        expr = Expr.of([(monos[j], c) for j, c in cand.coefs]) + Expr.constant(-bound)
        cond = NumericCondition(expr, cand.op)  # type: ignore[arg-type]
        out.setdefault(orientation_key(cond), cond)
    return tuple(sorted(merge_equalities(list(out.values())), key=str))
