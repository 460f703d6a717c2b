"""Exact fitting of numeric effects: the simplest expression that reproduces every observation.

For a fluent ``f`` that an operator changes, the candidates are, by increasing number of terms:
``Δf = c`` (increase/decrease by a constant), ``f' = c`` (assign a constant), ``Δf = w·m`` and
``f' = w·m`` for a monomial ``m`` (one of the operator's fluents, or a product of two), then the
same with a constant term, then two monomials (and a constant). Arithmetic is exact
(:class:`~fractions.Fraction`); a candidate is accepted only if it reproduces every distinct
observation. Every candidate is screened by a floating-point least-squares fit first; the
survivor is solved and verified exactly.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass
from fractions import Fraction

import numpy as np

from cdi_plan.model import Atom
from cdi_plan.numeric import Expr, Monomial, NumericEffect

__all__ = [
    "Fit",
    "feature_matrix",
    "fit_effect",
    "monomial_columns",
    "monomial_matrix",
    "monomials",
]


@dataclass(frozen=True, slots=True)
class Fit:
    """A fitted effect and how well the data determines it."""

    effect: NumericEffect
    rows: int
    """Distinct observations it reproduces."""
    determined: bool
    """Whether there were more distinct observations than coefficients."""


def monomials(features: Sequence[Atom]) -> list[Monomial]:
    """Return the fluents, then the products of two distinct fluents, in a fixed order."""
    ordered = sorted(features)
    return [(f,) for f in ordered] + list(itertools.combinations(ordered, 2))


def fit_effect(
    target: Atom,
    observations: Sequence[tuple[dict[Atom, Fraction], dict[Atom, Fraction]]],
    features: Sequence[Atom],
    base: np.ndarray | None = None,
) -> Fit | None:
    """Return the simplest effect on ``target`` consistent with every observation, or ``None``.

    :param observations: ``(pre-state values, post-state values)`` of lifted fluents; those where
        ``target`` is unknown after are ignored.
    :param features: lifted fluents known in every pre-state (the effect may use them).
    :param base: ``feature_matrix`` of all the observations' pre-states, if already computed.
    """
    monos = monomials(features)
    rows = [(pre, post) for pre, post in observations if post.get(target) is not None]
    if not rows:
        return None
    assign_only = any(pre.get(target) is None for pre, _ in rows)
    if base is None or len(rows) != len(observations):
        base = feature_matrix([pre for pre, _ in rows], features)
    matrix = monomial_columns(base, features, monos)
    after = [post[target] for _, post in rows]
    before = [pre.get(target, Fraction(0)) for pre, _ in rows]
    targets = {
        "assign": after,
        "delta": [a - b for a, b in zip(after, before, strict=True)],
    }
    floats = {k: np.array([float(v) for v in vs]) for k, vs in targets.items()}
    for constant, kind, idx in _candidates(len(monos), assign_only):
        coefs = _float_fit(matrix, floats[kind], idx, constant)
        if coefs is None:
            continue
        exact = _exact_fit(rows, targets[kind], [monos[i] for i in idx], constant)
        if exact is None:
            continue
        items = [(monos[i], w) for i, w in zip(idx, exact, strict=False)]
        if constant:
            items.append(((), exact[-1]))
        effect = NumericEffect(target, "increase" if kind == "delta" else "assign", Expr.of(items))
        distinct = len({tuple(r) for r in matrix[:, list(idx)].tolist()}) if idx else 1
        return Fit(effect, len(rows), distinct > len(exact) or (not idx and len(rows) > 1))
    return None


def feature_matrix(pres: Sequence[dict[Atom, Fraction]], features: Sequence[Atom]) -> np.ndarray:
    """Return the float values of ``features`` in each pre-state (one row per pre-state)."""
    return np.array([[float(p[f]) for f in features] for p in pres]).reshape(len(pres), -1)


def monomial_matrix(
    pres: Sequence[dict[Atom, Fraction]], features: Sequence[Atom], monos: Sequence[Monomial]
) -> np.ndarray:
    """Return the float values of ``monos`` (built from ``features``) in each pre-state."""
    return monomial_columns(feature_matrix(pres, features), features, monos)


def monomial_columns(
    base: np.ndarray, features: Sequence[Atom], monos: Sequence[Monomial]
) -> np.ndarray:
    """Return the values of ``monos`` from ``base``, whose columns are ``features``."""
    position = {f: i for i, f in enumerate(features)}
    pres = base
    cols = []
    for mono in monos:
        col = np.ones(len(pres))
        for f in mono:
            col = col * base[:, position[f]]
        cols.append(col)
    return np.stack(cols, axis=1) if cols else np.zeros((len(pres), 0))


def _candidates(n: int, assign_only: bool):  # type: ignore[no-untyped-def]
    """Yield ``(has constant, kind, monomial indices)`` by increasing number of terms."""
    kinds = ("assign",) if assign_only else ("delta", "assign")
    for kind in kinds:
        yield True, kind, ()
    for kind in kinds:
        for i in range(n):
            yield False, kind, (i,)
    for kind in kinds:
        for i in range(n):
            yield True, kind, (i,)
    for kind in kinds:
        for pair in itertools.combinations(range(n), 2):
            yield False, kind, pair
    for kind in kinds:
        for pair in itertools.combinations(range(n), 2):
            yield True, kind, pair


def _float_fit(
    matrix: np.ndarray, y: np.ndarray, idx: tuple[int, ...], constant: bool
) -> np.ndarray | None:
    """Least squares on floats; return the coefficients if they fit every row (else None)."""
    cols = [matrix[:, i] for i in idx] + ([np.ones(len(y))] if constant else [])
    a = np.stack(cols, axis=1)
    sol, *_ = np.linalg.lstsq(a, y, rcond=None)
    if np.linalg.matrix_rank(a) < a.shape[1]:
        return None  # not identifiable: a simpler model fits, or none does
    scale = max(1.0, float(np.abs(y).max()))
    if float(np.abs(a @ sol - y).max()) > 1e-7 * scale:
        return None
    if idx and np.any(np.abs(sol[: len(idx)]) < 1e-12):
        return None
    return np.asarray(sol)


def _exact_fit(
    rows: Sequence[tuple[dict[Atom, Fraction], dict[Atom, Fraction]]],
    ys: list[Fraction],
    monos: list[Monomial],
    constant: bool,
) -> tuple[Fraction, ...] | None:
    """Solve exactly on independent rows, then check every row exactly."""
    xs = [[_value(m, pre) for m in monos] + ([Fraction(1)] if constant else []) for pre, _ in rows]
    basis = _independent_rows(xs, len(xs[0]))
    if basis is None:
        return None
    coefs = _exact_solve([xs[i] for i in basis], [ys[i] for i in basis])
    if coefs is None or any(c == 0 for c in coefs[: len(monos)]):
        return None
    rows_ok = zip(xs, ys, strict=True)
    if all(sum(c * x for c, x in zip(coefs, row, strict=True)) == y for row, y in rows_ok):
        return coefs
    return None


def _value(mono: Monomial, values: dict[Atom, Fraction]) -> Fraction:
    out = Fraction(1)
    for f in mono:
        out *= values[f]
    return out


def _independent_rows(xs: list[list[Fraction]], k: int) -> list[int] | None:
    """Pick ``k`` rows that make a non-singular system (greedy exact elimination)."""
    chosen: list[int] = []
    reduced: list[list[Fraction]] = []
    for i, row in enumerate(xs):
        vec = list(row)
        for base in reduced:
            pivot = next(j for j, v in enumerate(base) if v != 0)
            if vec[pivot] != 0:
                factor = vec[pivot] / base[pivot]
                vec = [v - factor * b for v, b in zip(vec, base, strict=True)]
        if any(v != 0 for v in vec):
            chosen.append(i)
            reduced.append(vec)
            if len(chosen) == k:
                return chosen
    return None


def _exact_solve(a: list[list[Fraction]], b: list[Fraction]) -> tuple[Fraction, ...] | None:
    """Solve the square system ``a x = b`` exactly (Gauss-Jordan)."""
    n = len(a)
    m = [[*row, rhs] for row, rhs in zip(a, b, strict=True)]
    for col in range(n):
        pivot = next((r for r in range(col, n) if m[r][col] != 0), None)
        if pivot is None:
            return None
        m[col], m[pivot] = m[pivot], m[col]
        p = m[col][col]
        m[col] = [v / p for v in m[col]]
        for r in range(n):
            if r != col and m[r][col] != 0:
                f = m[r][col]
                m[r] = [v - f * w for v, w in zip(m[r], m[col], strict=True)]
    return tuple(m[r][n] for r in range(n))
