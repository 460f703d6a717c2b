"""Compare a learned domain with the true one: syntactic precision and recall as in AMLGym.

For every operator of the true domain, the learned operator of the same name (case-insensitive,
``-`` and ``_`` equivalent) is compared with it in four categories: positive preconditions,
negative preconditions, add effects and delete effects. Parameters are matched by position: the
learned operator's ``i``-th parameter is renamed to the true operator's ``i``-th one before lifted
literals are compared as sets. Per category and per operator::

    precision = TP / (TP + FP)   (1 when TP + FP = 0: nothing learned, nothing wrong)
    recall    = TP / (TP + FN)   (1 when TP + FN = 0: nothing to find)

An operator's overall precision and recall pool the counts of its four categories; the domain's
scores are the means over the true domain's operators (macro-averaged). A true operator with no
learned counterpart counts as one with no preconditions and no effects (precision 1, recall 0 in
every non-empty category), as in AMLGym; learned operators absent from the true domain are listed
but not scored. Numeric conditions and effects (``total-cost`` included) are not scored.
``docs/evaluation.md`` has the details.

Pure: works on :mod:`pddl` package objects and never imports unified-planning.
"""

from __future__ import annotations

import os
import re
import sys
from collections.abc import Iterable, Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pddl.core
from pddl.logic.base import And, Not
from pddl.logic.predicates import EqualTo, Predicate

from cdi_plan.exceptions import InputError

__all__ = [
    "CATEGORIES",
    "EvaluationReport",
    "OperatorScore",
    "Score",
    "evaluate",
    "evaluate_files",
    "parse_pddl_domain",
    "read_pddl_domain",
]

CATEGORIES = ("pos_pre", "neg_pre", "add", "del")
"""The four scored categories: positive and negative preconditions, add and delete effects."""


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
    :ivar missing: ``(category, literal)`` pairs in the true operator only (false negatives).
    :ivar extra: ``(category, literal)`` pairs in the learned operator only (false positives).
    """

    name: str
    learned: str | None
    scores: tuple[Score, Score, Score, Score]
    missing: tuple[tuple[str, str], ...] = ()
    extra: tuple[tuple[str, str], ...] = ()

    def score(self, category: str | None = None) -> Score:
        """Return the score of one category, or the pooled score of all four for ``None``."""
        if category is None:
            total = Score()
            for s in self.scores:
                total = total + s
            return total
        return self.scores[_category_index(category)]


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
                for c in CATEGORIES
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
            for c, s in zip(CATEGORIES, op.scores, strict=True)
        },
        "missing": [list(x) for x in op.missing],
        "extra": [list(x) for x in op.extra],
    }


def _mean(values: Iterable[float]) -> float:
    items = list(values)
    return sum(items) / len(items) if items else 1.0


def _category_index(category: str) -> int:
    try:
        return CATEGORIES.index(category)
    except ValueError:
        raise ValueError(f"unknown category {category!r}: use one of {CATEGORIES}") from None


# ---- literals of an operator


@dataclass(frozen=True, slots=True)
class _Lifted:
    """The four literal sets of one operator, variables renamed to the reference's names."""

    sets: tuple[frozenset[str], frozenset[str], frozenset[str], frozenset[str]]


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


def _literals(formula: Any, rename: Mapping[str, str], what: str) -> tuple[set[str], set[str]]:
    """Split a conjunction into positive and negative literal strings; skip numeric parts."""
    pos: set[str] = set()
    neg: set[str] = set()
    for lit in _conjuncts(formula):
        if isinstance(lit, Predicate | EqualTo):
            pos.add(_atom_text(lit, rename))
        elif isinstance(lit, Not) and isinstance(lit.argument, Predicate | EqualTo):
            neg.add(_atom_text(lit.argument, rename))
        elif _is_numeric(lit) or (isinstance(lit, Not) and _is_numeric(lit.argument)):
            continue
        else:
            raise InputError(f"{what}: {type(lit).__name__} is not a conjunction of literals")
    return pos, neg


def _lift(action: pddl.core.Action, names: list[str], which: str) -> _Lifted:
    """Return the literal sets of ``action`` with parameter ``i`` renamed to ``names[i]``."""
    rename = {}
    for i, var in enumerate(action.parameters):
        rename[str(var.name).lower()] = names[i] if i < len(names) else f"?#{i + 1}"
    what = f"{which}, action {action.name}"
    pre_pos, pre_neg = _literals(action.precondition, rename, f"{what}, precondition")
    add, delete = _literals(action.effect, rename, f"{what}, effect")
    return _Lifted((frozenset(pre_pos), frozenset(pre_neg), frozenset(add), frozenset(delete)))


def _compare(true_op: pddl.core.Action, learned: pddl.core.Action | None) -> OperatorScore:
    names = ["?" + str(v.name).lower() for v in true_op.parameters]
    ref = _lift(true_op, names, "true domain")
    empty: frozenset[str] = frozenset()
    got = _lift(learned, names, "learned domain") if learned is not None else _Lifted((empty,) * 4)
    scores = []
    missing: list[tuple[str, str]] = []
    extra: list[tuple[str, str]] = []
    for category, gt, pred in zip(CATEGORIES, ref.sets, got.sets, strict=True):
        scores.append(Score(len(gt & pred), len(pred - gt), len(gt - pred)))
        missing += [(category, lit) for lit in sorted(gt - pred)]
        extra += [(category, lit) for lit in sorted(pred - gt)]
    return OperatorScore(
        name=str(true_op.name),
        learned=None if learned is None else str(learned.name),
        scores=(scores[0], scores[1], scores[2], scores[3]),
        missing=tuple(missing),
        extra=tuple(extra),
    )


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


# ---- reading domain files with the pddl package


_NO_PRECONDITION = re.compile(r"(:parameters\s*\([^()]*\))(\s*:effect)", re.IGNORECASE)


@contextmanager
def _tracebacklimit_kept() -> Iterator[None]:
    """Undo the pddl package's ``sys.tracebacklimit = 0`` after a failed parse."""
    had = hasattr(sys, "tracebacklimit")
    old = getattr(sys, "tracebacklimit", None)
    try:
        yield
    finally:
        if had:
            sys.tracebacklimit = old
        elif hasattr(sys, "tracebacklimit"):
            del sys.tracebacklimit


def read_pddl_domain(path: str | os.PathLike[str]) -> pddl.core.Domain:
    """Parse a PDDL domain file with the :mod:`pddl` package (see :func:`parse_pddl_domain`).

    :raises InputError: the file cannot be read or is not a valid PDDL domain.
    """
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputError("no such file", str(p)) from None
    except (OSError, UnicodeDecodeError) as e:
        reason = "not a text file" if isinstance(e, UnicodeDecodeError) else e.strerror
        raise InputError(reason or type(e).__name__, str(p)) from None
    return parse_pddl_domain(text, str(p))


def parse_pddl_domain(text: str, path: str = "<string>") -> pddl.core.Domain:
    """Parse PDDL domain text with the :mod:`pddl` package.

    An ``:action`` without ``:precondition`` (which crashes the package) is read as one with an
    empty precondition, and the package's ``sys.tracebacklimit = 0`` after a failed parse is
    undone.

    :param path: the file name to put in errors.
    :raises InputError: not a valid PDDL domain (with line and column when the parser gives them).
    """
    text = _NO_PRECONDITION.sub(r"\1 :precondition (and)\2", text)
    from pddl.parser.domain import DomainParser

    with _tracebacklimit_kept():
        try:
            return DomainParser()(text)
        except Exception as e:  # lark, pddl validation and TypeError escape as they are
            line, column = getattr(e, "line", None), getattr(e, "column", None)
            message = str(e).strip().split("\n", 1)[0] or type(e).__name__
            if not isinstance(line, int) or line < 1:
                line = column = None
            raise InputError(f"not a valid PDDL domain: {message}", path, line, column) from None


def evaluate_files(
    learned: str | os.PathLike[str], true: str | os.PathLike[str]
) -> EvaluationReport:
    """Read two domain files and :func:`evaluate` the first against the second.

    :raises InputError: as :func:`read_pddl_domain` and :func:`evaluate`; an error about a domain's
        content names its file.
    """
    learned_domain = read_pddl_domain(learned)
    true_domain = read_pddl_domain(true)
    try:
        return evaluate(learned_domain, true_domain)
    except InputError as e:
        path = str(true) if e.message.startswith(("true domain", "the true")) else str(learned)
        raise e.located(path) from None
