"""Compare a learned domain with the true one: syntactic precision and recall as in AMLGym.

For every operator of the true domain, the learned operator of the same name (case-insensitive,
``-`` and ``_`` equivalent) is compared with it in four classical categories (positive
preconditions, negative preconditions, add effects, delete effects) and two numeric ones (numeric
preconditions, numeric effects). Parameters are matched by position: the
learned operator's ``i``-th parameter is renamed to the true operator's ``i``-th one before lifted
literals are compared as sets. Per category and per operator::

    precision = TP / (TP + FP)   (1 when TP + FP = 0: nothing learned, nothing wrong)
    recall    = TP / (TP + FN)   (1 when TP + FN = 0: nothing to find)

An operator's overall precision and recall pool the counts of all its categories; the domain's
scores are the means over the true domain's operators (macro-averaged). A true operator with no
learned counterpart counts as one with no preconditions and no effects (precision 1, recall 0 in
every non-empty category), as in AMLGym; learned operators absent from the true domain are listed
but not scored.

Numeric conditions and effects are compared in a canonical form (:class:`cdi_plan.numeric.Expr`,
exact fractions): a condition ``lhs OP rhs`` becomes ``lhs - rhs OP' 0`` with ``OP'`` one of
``<=``, ``<``, ``=``, scaled so that its first non-constant monomial has coefficient ``±1``
(``+1`` for ``=``); an effect becomes the fluent's new value as an expression of the pre-state
(``(decrease f e)`` is ``f := f - e``, the same as ``(increase f (- e))`` and
``(assign f (- f e))``). Effects on ``total-cost`` (``:action-costs`` bookkeeping) are not scored.
``docs/evaluation.md`` has the details.

Pure: works on :mod:`pddl` package objects (read by :mod:`cdi_plan.io.pddl_read`, checked as
every cdi command checks PDDL) and never imports unified-planning.
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass, field
from typing import Any

import pddl.core
import pddl.logic.functions as fn
from pddl.logic.base import And, Not
from pddl.logic.predicates import EqualTo, Predicate

from cdi_plan.exceptions import InputError
from cdi_plan.io.pddl_numeric import COMPARISONS, NumericReadError, read_expr
from cdi_plan.io.pddl_read import read_pddl_domain
from cdi_plan.model import Atom
from cdi_plan.numeric import Comparator, Expr

__all__ = [
    "ALL_CATEGORIES",
    "CATEGORIES",
    "NUMERIC_CATEGORIES",
    "EvaluationReport",
    "OperatorScore",
    "Score",
    "evaluate",
    "evaluate_files",
]

CATEGORIES = ("pos_pre", "neg_pre", "add", "del")
"""The four classical categories: positive and negative preconditions, add and delete effects."""

NUMERIC_CATEGORIES = ("num_pre", "num_eff")
"""The two numeric categories: numeric preconditions and numeric effects (canonical forms)."""

ALL_CATEGORIES = CATEGORIES + NUMERIC_CATEGORIES
"""Every scored category, classical first."""


@dataclass(frozen=True, slots=True)
class Score:
    """True positives, false positives and false negatives of one comparison of literal sets."""

    tp: int = 0
    fp: int = 0
    fn: int = 0

    @property
    def precision(self) -> float:
        """Return ``TP / (TP + FP)``, or 1 when nothing was learned."""
        return self.tp / (self.tp + self.fp) if self.tp + self.fp else 1.0

    @property
    def recall(self) -> float:
        """Return ``TP / (TP + FN)``, or 1 when there was nothing to find."""
        return self.tp / (self.tp + self.fn) if self.tp + self.fn else 1.0

    def __add__(self, other: Score) -> Score:
        return Score(self.tp + other.tp, self.fp + other.fp, self.fn + other.fn)


@dataclass(frozen=True, slots=True)
class OperatorScore:
    """The comparison of one true operator with its learned counterpart.

    :ivar name: the true operator's name.
    :ivar learned: the learned operator's name, or ``None`` when the learned domain lacks it.
    :ivar scores: one :class:`Score` per category, in the order of :data:`CATEGORIES`.
    :ivar missing: classical ``(category, literal)`` pairs in the true operator only (false
        negatives).
    :ivar extra: classical ``(category, literal)`` pairs in the learned operator only (false
        positives).
    :ivar numeric: one :class:`Score` per numeric category, in the order of
        :data:`NUMERIC_CATEGORIES`.
    :ivar numeric_missing: numeric ``(category, canonical form)`` pairs in the true operator only.
    :ivar numeric_extra: numeric ``(category, canonical form)`` pairs in the learned operator only.
    """

    name: str
    learned: str | None
    scores: tuple[Score, Score, Score, Score]
    missing: tuple[tuple[str, str], ...] = ()
    extra: tuple[tuple[str, str], ...] = ()
    numeric: tuple[Score, Score] = (Score(), Score())
    numeric_missing: tuple[tuple[str, str], ...] = ()
    numeric_extra: tuple[tuple[str, str], ...] = ()

    def score(self, category: str | None = None) -> Score:
        """Return the score of one category, or the pooled score of all six for ``None``."""
        if category is None:
            total = Score()
            for s in (*self.scores, *self.numeric):
                total = total + s
            return total
        index = _category_index(category)
        return self.scores[index] if index < len(CATEGORIES) else self.numeric[index - 4]


@dataclass(frozen=True, slots=True)
class EvaluationReport:
    """Per-operator scores and their macro averages.

    :ivar operators: one entry per operator of the true domain, sorted by name.
    :ivar extra_operators: names of learned operators that the true domain does not have.
    """

    operators: tuple[OperatorScore, ...]
    extra_operators: tuple[str, ...] = field(default=())

    @property
    def precision(self) -> float:
        """Return the mean over operators of the pooled precision."""
        return self.macro_precision(None)

    @property
    def recall(self) -> float:
        """Return the mean over operators of the pooled recall."""
        return self.macro_recall(None)

    def macro_precision(self, category: str | None) -> float:
        """Return the mean over operators of the precision in ``category`` (all for ``None``)."""
        return _mean(op.score(category).precision for op in self.operators)

    def macro_recall(self, category: str | None) -> float:
        """Return the mean over operators of the recall in ``category`` (all for ``None``)."""
        return _mean(op.score(category).recall for op in self.operators)

    def to_json(self) -> dict[str, Any]:
        """Return the report as plain JSON-ready data."""
        return {
            "precision": self.precision,
            "recall": self.recall,
            "categories": {
                c: {"precision": self.macro_precision(c), "recall": self.macro_recall(c)}
                for c in ALL_CATEGORIES
            },
            "operators": [_operator_json(op) for op in self.operators],
            "extra_operators": list(self.extra_operators),
        }


def _operator_json(op: OperatorScore) -> dict[str, Any]:
    overall = op.score()
    return {
        "name": op.name,
        "learned": op.learned,
        "precision": overall.precision,
        "recall": overall.recall,
        "categories": {
            c: {"tp": s.tp, "fp": s.fp, "fn": s.fn, "precision": s.precision, "recall": s.recall}
            for c, s in zip(ALL_CATEGORIES, (*op.scores, *op.numeric), strict=True)
        },
        "missing": [list(x) for x in (*op.missing, *op.numeric_missing)],
        "extra": [list(x) for x in (*op.extra, *op.numeric_extra)],
    }


def _mean(values: Iterable[float]) -> float:
    items = list(values)
    return sum(items) / len(items) if items else 1.0


def _category_index(category: str) -> int:
    try:
        return ALL_CATEGORIES.index(category)
    except ValueError:
        raise ValueError(f"unknown category {category!r}: use one of {ALL_CATEGORIES}") from None


# ---- literals of an operator


@dataclass(frozen=True, slots=True)
class _Lifted:
    """The six sets of one operator (:data:`ALL_CATEGORIES`), variables renamed to the reference's.

    Classical sets hold literal strings, numeric sets the text of canonical forms.
    """

    sets: tuple[frozenset[str], ...]


def _operator_name(name: str) -> str:
    return str(name).lower().replace("_", "-")


def _term(term: Any, rename: Mapping[str, str]) -> str:
    name = str(term.name).lower()
    if type(term).__name__ == "Variable":
        return rename.get(name, "?" + name)
    return name


def _atom_text(pred: Predicate | EqualTo, rename: Mapping[str, str]) -> str:
    if isinstance(pred, EqualTo):
        left, right = sorted((_term(pred.left, rename), _term(pred.right, rename)))
        return f"(= {left} {right})"
    args = [_term(t, rename) for t in pred.terms]
    return "(" + " ".join([str(pred.name).lower(), *args]) + ")"


def _conjuncts(formula: Any) -> Iterator[Any]:
    if formula is None:
        return
    if isinstance(formula, And):
        for op in formula.operands:
            yield from _conjuncts(op)
    else:
        yield formula


def _is_numeric(formula: Any) -> bool:
    """Return whether ``formula`` is a numeric comparison or a numeric effect."""
    return type(formula).__module__ == "pddl.logic.functions"


def _literals(
    formula: Any, rename: Mapping[str, str], what: str, effect: bool
) -> tuple[set[str], set[str], set[str]]:
    """Split a conjunction into positive literals, negative literals and numeric canonical forms."""
    pos: set[str] = set()
    neg: set[str] = set()
    num: set[str] = set()
    for lit in _conjuncts(formula):
        if isinstance(lit, Predicate | EqualTo):
            pos.add(_atom_text(lit, rename))
        elif isinstance(lit, Not) and isinstance(lit.argument, Predicate | EqualTo):
            neg.add(_atom_text(lit.argument, rename))
        elif _is_numeric(lit) or (isinstance(lit, Not) and _is_numeric(lit.argument)):
            text = _effect_text(lit, rename, what) if effect else _condition_text(lit, rename, what)
            if text is not None:
                num.add(text)
        else:
            raise InputError(f"{what}: {type(lit).__name__} is not a conjunction of literals")
    return pos, neg, num


def _lift(action: pddl.core.Action, names: list[str], which: str) -> _Lifted:
    """Return the six sets of ``action`` with parameter ``i`` renamed to ``names[i]``."""
    rename = {}
    for i, var in enumerate(action.parameters):
        rename[str(var.name).lower()] = names[i] if i < len(names) else f"?#{i + 1}"
    what = f"{which}, action {action.name}"
    pre_pos, pre_neg, pre_num = _literals(
        action.precondition, rename, f"{what}, precondition", False
    )
    add, delete, eff_num = _literals(action.effect, rename, f"{what}, effect", True)
    return _Lifted(tuple(map(frozenset, (pre_pos, pre_neg, add, delete, pre_num, eff_num))))


def _compare(true_op: pddl.core.Action, learned: pddl.core.Action | None) -> OperatorScore:
    names = ["?" + str(v.name).lower() for v in true_op.parameters]
    ref = _lift(true_op, names, "true domain")
    empty: frozenset[str] = frozenset()
    got = _lift(learned, names, "learned domain") if learned is not None else _Lifted((empty,) * 6)
    scores = []
    missing: list[tuple[str, str]] = []
    extra: list[tuple[str, str]] = []
    for category, gt, pred in zip(ALL_CATEGORIES, ref.sets, got.sets, strict=True):
        scores.append(Score(len(gt & pred), len(pred - gt), len(gt - pred)))
        missing += [(category, lit) for lit in sorted(gt - pred)]
        extra += [(category, lit) for lit in sorted(pred - gt)]
    numeric = set(NUMERIC_CATEGORIES)
    return OperatorScore(
        name=str(true_op.name),
        learned=None if learned is None else str(learned.name),
        scores=(scores[0], scores[1], scores[2], scores[3]),
        missing=tuple(x for x in missing if x[0] not in numeric),
        extra=tuple(x for x in extra if x[0] not in numeric),
        numeric=(scores[4], scores[5]),
        numeric_missing=tuple(x for x in missing if x[0] in numeric),
        numeric_extra=tuple(x for x in extra if x[0] in numeric),
    )


# ---- numeric canonical forms

_FLIP: dict[Comparator, Comparator] = {">=": "<=", ">": "<"}
_NEGATED: dict[Comparator, Comparator] = {">=": "<", ">": "<=", "<=": ">", "<": ">="}
_EFFECTS = (fn.Increase, fn.Decrease, fn.Assign, fn.ScaleUp, fn.ScaleDown)
_NOT_SCORED = Atom("total-cost")


def _expr(e: Any, rename: Mapping[str, str], what: str) -> Expr:
    """Return the canonical sum of monomials of a pddl numeric expression."""
    try:
        return read_expr(e, lambda t: _term(t, rename), str.lower)
    except NumericReadError as err:
        raise InputError(f"{what}: cannot read the numeric expression: {err}") from None


def _condition_text(lit: Any, rename: Mapping[str, str], what: str) -> str:
    """Return the canonical form of a numeric comparison, e.g. ``(fuel ?a) - (cap ?a) < 0``."""
    negated = isinstance(lit, Not)
    comparison = lit.argument if negated else lit
    op = COMPARISONS.get(type(comparison))
    if op is None or (negated and op == "="):
        raise InputError(f"{what}: {lit} is not a numeric comparison cdi can score")
    op = _NEGATED[op] if negated else op
    left, right = (_expr(x, rename, what) for x in comparison.operands)
    expr = left + -right
    if op in _FLIP:
        op, expr = _FLIP[op], -expr
    lead = next((c for m, c in expr.terms if m), None) or next((c for _, c in expr.terms), None)
    if lead is not None:
        expr = expr.scaled(1 / (lead if op == "=" else abs(lead)))
    return f"{_expr_text(expr)} {op} 0"


def _effect_text(lit: Any, rename: Mapping[str, str], what: str) -> str | None:
    """Return ``fluent := new value``, or ``None`` for a ``total-cost`` effect."""
    if not isinstance(lit, _EFFECTS):
        raise InputError(f"{what}: {lit} is not a numeric effect cdi can score")
    target, value = lit.operands
    ((fluent,), _) = _expr(target, rename, what).terms[0]
    if fluent == _NOT_SCORED:
        return None
    old = Expr.of([((fluent,), 1)])
    e = _expr(value, rename, what)
    if isinstance(lit, fn.Increase):
        new = old + e
    elif isinstance(lit, fn.Decrease):
        new = old + -e
    elif isinstance(lit, fn.ScaleUp):
        new = _expr(fn.Times(target, value), rename, what)
    elif isinstance(lit, fn.ScaleDown):
        new = _expr(fn.Divide(target, value), rename, what)
    else:
        new = e
    return f"{fluent} := {_expr_text(new)}"


def _expr_text(expr: Expr) -> str:
    """Print a canonical expression: monomials in order, the constant last."""
    terms = [t for t in expr.terms if t[0]] + [t for t in expr.terms if not t[0]]
    out = ""
    for i, (mono, coef) in enumerate(terms):
        sign = "-" if coef < 0 else "+"
        size = abs(coef)
        body = "*".join(map(str, mono))
        text = str(size) if not mono else body if size == 1 else f"{size}*{body}"
        out += (("-" if sign == "-" else "") if i == 0 else f" {sign} ") + text
    return out or "0"


def evaluate(learned: pddl.core.Domain, true: pddl.core.Domain) -> EvaluationReport:
    """Compare the operators of ``learned`` with those of ``true``.

    :param learned: the learned domain.
    :param true: the reference domain.
    :raises InputError: the true domain has no actions, a name occurs twice, or a precondition or
        effect is not a conjunction of literals (``or``, quantifiers, conditional effects).
    """
    ref = _by_name(true.actions, "true domain")
    got = _by_name(learned.actions, "learned domain")
    if not ref:
        raise InputError("the true domain has no actions")
    operators = tuple(_compare(ref[k], got.get(k)) for k in sorted(ref))
    extra = tuple(sorted(str(got[k].name) for k in got if k not in ref))
    return EvaluationReport(operators, extra)


def _by_name(actions: Iterable[pddl.core.Action], which: str) -> dict[str, pddl.core.Action]:
    out: dict[str, pddl.core.Action] = {}
    for action in actions:
        key = _operator_name(action.name)
        if key in out:
            raise InputError(f"{which}: two actions are named {key!r} (ignoring case, - and _)")
        out[key] = action
    return out


def evaluate_files(
    learned: str | os.PathLike[str], true: str | os.PathLike[str]
) -> EvaluationReport:
    """Read two domain files and :func:`evaluate` the first against the second.

    :raises InputError: as :func:`~cdi_plan.io.pddl_read.read_pddl_domain` (the reader and checks
        every cdi command uses) and :func:`evaluate`; an error about a domain's content names its
        file.
    """
    learned_domain = read_pddl_domain(learned)
    true_domain = read_pddl_domain(true)
    try:
        return evaluate(learned_domain, true_domain)
    except InputError as e:
        path = str(true) if e.message.startswith(("true domain", "the true")) else str(learned)
        raise e.located(path) from None
