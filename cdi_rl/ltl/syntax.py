"""Read and write LTLf formulas.

The grammar, loosest binding first: ``->`` (right-associative), ``|``, ``&``, ``U``
(right-associative), the prefix operators ``!``, ``X``, ``WX``, ``F``, ``G``, then atoms,
comparisons, ``true``, ``false`` and parentheses. An atom is written PDDL-style, ``(at can
table)``, or as a bare name, ``light-on``; a comparison is ``(level tank) <= 3/2`` with an
integer, decimal or ``p/q`` constant. The keywords cannot be used as names.

:func:`to_str` prints the canonical text: ``parse(to_str(f)) == f`` for every formula ``f``.
"""

from __future__ import annotations

import re
from fractions import Fraction
from functools import lru_cache

from lark import Lark, Token, Transformer, UnexpectedCharacters, UnexpectedEOF, UnexpectedInput

from cdi_plan.exceptions import InputError
from cdi_plan.model import Atom, Number
from cdi_rl.ltl.ast import (
    Always,
    And,
    Compare,
    Const,
    Eventually,
    Formula,
    Implies,
    Next,
    Not,
    Or,
    Prop,
    Until,
    WeakNext,
)

__all__ = ["KEYWORDS", "format_number", "parse", "to_str"]

KEYWORDS = frozenset({"true", "false", "X", "WX", "F", "G", "U"})
"""Words reserved by the grammar."""

_GRAMMAR = r"""
?start: formula
?formula: or_expr "->" formula -> implies
        | or_expr
?or_expr: and_expr ("|" and_expr)+ -> disj
        | and_expr
?and_expr: until_expr ("&" until_expr)+ -> conj
         | until_expr
?until_expr: unary "U" until_expr -> until
           | unary
?unary: "!" unary -> neg
      | "X" unary -> next
      | "WX" unary -> weak_next
      | "F" unary -> eventually
      | "G" unary -> always
      | primary
?primary: "(" formula ")"
        | atom
        | atom CMP number -> compare
        | "true" -> true
        | "false" -> false
atom: "(" NAME OBJ* ")" | NAME
number: NUM ("/" INT)?
CMP: "<=" | ">=" | "!=" | "<" | ">" | "="
NAME: /[A-Za-z_](?:[A-Za-z0-9_.@#:]|-(?!>))*/
OBJ: /[A-Za-z0-9_](?:[A-Za-z0-9_.@#:]|-(?!>))*/
NUM: /[+-]?(?:\d+(?:\.\d*)?|\.\d+)/
INT: /\d+/
%ignore /\s+/
"""

_PARSER = Lark(_GRAMMAR, parser="lalr", maybe_placeholders=False)


class _Build(Transformer[Token, Formula]):
    """Turn a parse tree into a formula."""

    def implies(self, items: list[Formula]) -> Formula:
        return Implies(items[0], items[1])

    def disj(self, items: list[Formula]) -> Formula:
        return Or(tuple(items))

    def conj(self, items: list[Formula]) -> Formula:
        return And(tuple(items))

    def until(self, items: list[Formula]) -> Formula:
        return Until(items[0], items[1])

    def neg(self, items: list[Formula]) -> Formula:
        return Not(items[0])

    def next(self, items: list[Formula]) -> Formula:
        return Next(items[0])

    def weak_next(self, items: list[Formula]) -> Formula:
        return WeakNext(items[0])

    def eventually(self, items: list[Formula]) -> Formula:
        return Eventually(items[0])

    def always(self, items: list[Formula]) -> Formula:
        return Always(items[0])

    def true(self, items: list[object]) -> Formula:
        return Const(True)

    def false(self, items: list[object]) -> Formula:
        return Const(False)

    def atom(self, items: list[Token]) -> Formula:
        return Prop(Atom(str(items[0]), tuple(str(t) for t in items[1:])))

    def compare(self, items: list[object]) -> Formula:
        prop, op, value = items
        assert isinstance(prop, Prop) and isinstance(value, int | Fraction)  # grammar guarantees
        return Compare(prop.atom, str(op), value)

    def number(self, items: list[Token]) -> Number:
        value = Fraction(str(items[0]))
        if len(items) > 1:
            denominator = int(str(items[1]))
            if denominator == 0:
                raise ValueError("division by zero in a constant")
            value /= denominator
        return int(value) if value.denominator == 1 else value


_BUILD = _Build()


def parse(text: str, path: str | None = None) -> Formula:
    """Parse an LTLf formula.

    :param text: the formula, e.g. ``"F((at can table) & X F (holding can))"``.
    :param path: where the text came from, for error messages.
    :raises InputError: the text is not a formula; the error carries line and column.
    """
    try:
        tree = _PARSER.parse(text)
    except UnexpectedInput as e:
        raise _syntax_error(text, e, path) from e
    try:
        return _BUILD.transform(tree)
    except Exception as e:  # lark wraps errors raised in callbacks
        cause = e.__context__ if e.__context__ is not None else e
        raise InputError(f"bad formula: {cause}", path, 1, 1) from e


def _syntax_error(text: str, e: UnexpectedInput, path: str | None) -> InputError:
    token = getattr(e, "token", None)
    at_end = isinstance(e, UnexpectedEOF) or (token is not None and token.type == "$END")
    if at_end or e.line in (-1, None):
        lines = text.split("\n")
        message = "formula ends too early: an operand or ')' is missing"
        return InputError(message, path, len(lines), len(lines[-1]) + 1)
    if isinstance(e, UnexpectedCharacters):
        what = f"unexpected character {text[e.pos_in_stream or 0]!r}"
    else:
        what = f"unexpected {str(token)!r}" if token is not None else "unexpected input"
        before = re.findall(r"[A-Za-z_]+", text[: getattr(e, "pos_in_stream", None) or 0])
        for word in (str(token), before[-1] if before else ""):
            if word in KEYWORDS:
                what += f" ({word} is a keyword and cannot name an atom)"
                break
    return InputError(f"cannot parse formula: {what}", path, e.line, e.column)


def format_number(value: Number) -> str:
    """Write an exact number as an integer, a finite decimal or ``p/q``."""
    value = Fraction(value)
    if value.denominator == 1:
        return str(value.numerator)
    d = value.denominator
    twos = fives = 0
    while d % 2 == 0:
        d //= 2
        twos += 1
    while d % 5 == 0:
        d //= 5
        fives += 1
    if d != 1:
        return f"{value.numerator}/{value.denominator}"
    digits = max(twos, fives)
    scaled = abs(value) * 10**digits
    sign = "-" if value < 0 else ""
    whole, frac = divmod(int(scaled), 10**digits)
    return f"{sign}{whole}.{frac:0{digits}d}"


_IMPLIES, _OR, _AND, _UNTIL, _UNARY, _PRIMARY = range(1, 7)


_NAME_RE = re.compile(r"[A-Za-z_](?:[A-Za-z0-9_.@#:]|-(?!>))*")
_OBJ_RE = re.compile(r"[A-Za-z0-9_](?:[A-Za-z0-9_.@#:]|-(?!>))*")


def _atom_text(atom: Atom) -> str:
    if atom.name in KEYWORDS or not _NAME_RE.fullmatch(atom.name):
        raise ValueError(f"{atom.name!r} cannot be written as a predicate name in a formula")
    bad = [arg for arg in atom.args if arg in KEYWORDS or not _OBJ_RE.fullmatch(arg)]
    if bad:
        raise ValueError(f"{bad[0]!r} cannot be written as an object name in a formula")
    return str(atom) if atom.args else atom.name


@lru_cache(maxsize=65536)
def _print(formula: Formula) -> tuple[str, int]:
    """Return the text of ``formula`` and its binding level."""
    if isinstance(formula, Const):
        return ("true" if formula.value else "false"), _PRIMARY
    if isinstance(formula, Prop):
        return _atom_text(formula.atom), _PRIMARY
    if isinstance(formula, Compare):
        text = f"{_atom_text(formula.fluent)} {formula.op} {format_number(formula.value)}"
        return text, _UNTIL  # parenthesised under prefix operators, for the reader's sake
    if isinstance(formula, Implies):
        return f"{_at(formula.left, _OR)} -> {_at(formula.right, _IMPLIES)}", _IMPLIES
    if isinstance(formula, Or):
        return " | ".join(_at(a, _AND) for a in formula.args), _OR
    if isinstance(formula, And):
        return " & ".join(_at(a, _UNTIL) for a in formula.args), _AND
    if isinstance(formula, Until):
        return f"{_at(formula.left, _UNARY)} U {_at(formula.right, _UNTIL)}", _UNTIL
    return _print_unary(formula), _UNARY


def _print_unary(formula: Formula) -> str:
    keyword = {Not: "!", Next: "X", WeakNext: "WX", Eventually: "F", Always: "G"}[type(formula)]
    assert isinstance(formula, Not | Next | WeakNext | Eventually | Always)
    text, own = _print(formula.arg)
    if own < _UNARY:
        return f"{keyword}({text})"
    return f"{keyword}{'' if keyword == '!' else ' '}{text}"


def _at(formula: Formula, level: int) -> str:
    text, own = _print(formula)
    return text if own >= level else f"({text})"


def to_str(formula: Formula) -> str:
    """Return the canonical text of ``formula``; :func:`parse` reads it back to an equal formula.

    :raises ValueError: an atom's name is a keyword or has characters the grammar does not read.
    """
    return _print(formula)[0]
