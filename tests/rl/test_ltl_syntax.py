from fractions import Fraction

import pytest
from hypothesis import given

from cdi_plan.exceptions import InputError
from cdi_plan.model import Atom
from cdi_rl.ltl import (
    Always,
    And,
    Compare,
    Const,
    Eventually,
    Implies,
    Next,
    Not,
    Or,
    Prop,
    Until,
    WeakNext,
    format_number,
    parse,
    to_str,
)

from .ltl_strategies import LOW, ON, formulas

a, b, c = (Prop(Atom(n)) for n in "abc")


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("a", a),
        ("(a)", a),
        ("(at can table)", Prop(Atom("at", ("can", "table")))),
        ("(at can-1 cell_3)", Prop(Atom("at", ("can-1", "cell_3")))),
        ("light-on", Prop(Atom("light-on"))),
        ("true & false", And((Const(True), Const(False)))),
        ("!a", Not(a)),
        ("X a", Next(a)),
        ("WX a", WeakNext(a)),
        ("F a", Eventually(a)),
        ("G a", Always(a)),
        ("a U b", Until(a, b)),
        ("a -> b", Implies(a, b)),
        ("a->b", Implies(a, b)),
        ("a & b & c", And((a, b, c))),
        ("a & (b & c)", And((a, And((b, c))))),
        ("a | b & c", Or((a, And((b, c))))),
        ("a -> b -> c", Implies(a, Implies(b, c))),
        ("a U b U c", Until(a, Until(b, c))),
        ("X a U b", Until(Next(a), b)),
        ("F a & b", And((Eventually(a), b))),
        ("!X F a", Not(Next(Eventually(a)))),
        ("(at can drop) <= 1", Compare(Atom("at", ("can", "drop")), "<=", 1)),
        ("x > -2.5", Compare(Atom("x"), ">", Fraction(-5, 2))),
        ("(lvl t) != 1/3", Compare(Atom("lvl", ("t",)), "!=", Fraction(1, 3))),
        (
            "F((at can table) & X F (holding can))",
            Eventually(
                And(
                    (
                        Prop(Atom("at", ("can", "table"))),
                        Next(Eventually(Prop(Atom("holding", ("can",))))),
                    )
                )
            ),
        ),
    ],
)
def test_parse_examples(text, expected):
    assert parse(text) == expected


@pytest.mark.parametrize(
    ("formula", "text"),
    [
        (Eventually(And((a, Next(Eventually(b))))), "F(a & X F b)"),
        (Not(And((a, b))), "!(a & b)"),
        (Implies(Implies(a, b), c), "(a -> b) -> c"),
        (Until(Until(a, b), c), "(a U b) U c"),
        (Eventually(LOW), "F((level tank) <= 1)"),
        (Prop(Atom("on", ("x", "2"))), "(on x 2)"),
        (And((ON, Not(ON))), "(on can table) & !(on can table)"),
    ],
)
def test_canonical_text(formula, text):
    assert to_str(formula) == text
    assert parse(text) == formula


def test_unprintable_names_are_refused():
    for atom in (Atom("X"), Atom("a b"), Atom("p", ("x)",)), Atom("1p"), Atom("p", ("U",))):
        with pytest.raises(ValueError, match="cannot be written"):
            to_str(Prop(atom))


@given(formulas(atoms=(a, b, ON, LOW, Prop(Atom("on", ("u", "1")))), max_leaves=12))
def test_parse_inverts_print(formula):
    assert parse(to_str(formula)) == formula


@given(formulas(max_leaves=10))
def test_print_is_a_fixpoint(formula):
    text = to_str(formula)
    assert to_str(parse(text)) == text


@pytest.mark.parametrize(
    ("value", "text"),
    [(3, "3"), (Fraction(-5, 2), "-2.5"), (Fraction(1, 3), "1/3"), (Fraction(1, 80), "0.0125")],
)
def test_numbers_are_exact(value, text):
    assert format_number(value) == text
    assert parse(f"x = {text}") == Compare(Atom("x"), "=", value)


@pytest.mark.parametrize(
    ("text", "line", "column", "fragment"),
    [
        ("a &", 1, 4, "ends too early"),
        ("F(a", 1, 4, "ends too early"),
        ("a b", 1, 3, "unexpected 'b'"),
        ("a && b", 1, 4, "unexpected '&'"),
        ("a & $", 1, 5, "unexpected character '$'"),
        ("F(a &\n  ) ", 2, 3, "unexpected ')'"),
        ("G & a", 1, 3, "unexpected '&'"),
        ("(F) -> a", 1, 3, "keyword"),
        ("x <= 1/0", 1, 1, "division by zero"),
    ],
)
def test_errors_give_position(text, line, column, fragment):
    with pytest.raises(InputError) as info:
        parse(text, path="spec.ltl")
    err = info.value
    assert (err.path, err.line, err.column) == ("spec.ltl", line, column)
    assert fragment in err.message
    assert str(err).startswith(f"spec.ltl:{line}:{column}:")
    assert err.__cause__ is not None


def test_compare_rejects_floats_and_unknown_ops():
    with pytest.raises(TypeError):
        Compare(Atom("x"), "<=", 0.5)
    with pytest.raises(ValueError, match="unknown comparison"):
        Compare(Atom("x"), "=<", 1)
    assert Compare(Atom("x"), "=", Fraction(4, 2)).value == 2
    assert isinstance(Compare(Atom("x"), "=", Fraction(4, 2)).value, int)


def test_junctions_need_two_arguments():
    with pytest.raises(ValueError):
        And((a,))
    with pytest.raises(ValueError):
        Or(())
