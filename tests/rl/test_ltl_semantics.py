from fractions import Fraction

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cdi_plan.model import Atom, FluentMap, State
from cdi_rl.ltl import (
    ALIVE,
    END,
    FALSE,
    TRUE,
    Compare,
    Prop,
    atomics,
    conj,
    disj,
    evaluate_now,
    holds,
    holds_empty,
    neg,
    parse,
    progress,
    simplify,
    to_str,
)

from .ltl_strategies import SMALL_ATOMS, A, B, C, formulas, reference, traces


def letters(*names: str) -> frozenset:
    return frozenset(Prop(Atom(n)) for n in names)


@pytest.mark.parametrize(
    ("text", "trace", "expected"),
    [
        ("F(a & X F b)", ["a", "b"], True),
        ("F(a & X F b)", ["ab"], False),  # b must come strictly later
        ("F(a & X F b)", ["b", "a"], False),
        ("X a", ["", "a"], True),
        ("X a", ["a"], False),  # strong next: no next position
        ("WX a", ["a"], True),  # weak next: last position
        ("WX a", ["", ""], False),
        ("X true", ["a"], False),
        ("X true", ["a", ""], True),
        ("G a", ["a", "a"], True),
        ("G a", ["a", ""], False),
        ("a U b", ["a", "a", "b"], True),
        ("a U b", ["a", "", "b"], False),
        ("a U b", ["a", "a"], False),  # strong until
        ("G(a -> X b)", ["a", "b"], True),
        ("G(a -> X b)", ["b", "a"], False),
        ("G(a -> WX b)", ["b", "a"], True),
    ],
)
def test_examples(text, trace, expected):
    word = [letters(*step) for step in trace]
    assert holds(parse(text), word) is expected
    assert reference(parse(text), word) is expected


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("a", False),
        ("!a", True),
        ("X a", False),
        ("WX a", True),
        ("F true", False),
        ("G false", True),
        ("a U b", False),
        ("true", True),
        ("!(a U b)", True),
    ],
)
def test_empty_trace_is_the_end_of_a_trace(text, expected):
    assert holds(parse(text), []) is expected
    assert holds_empty(parse(text)) is expected


@settings(max_examples=300, deadline=None)
@given(formulas(max_leaves=10), traces(max_len=5))
def test_holds_matches_textbook_definition(formula, trace):
    for i in range(len(trace) + 1):
        assert holds(formula, trace, i) == reference(formula, trace, i)


@settings(max_examples=300, deadline=None)
@given(formulas(max_leaves=10), st.frozensets(st.sampled_from(SMALL_ATOMS)), traces(max_len=4))
def test_progression_law(formula, letter, rest):
    """holds(f, x·w) == holds(progress(f, x), w), the empty w included."""
    assert holds(formula, [letter, *rest]) == holds(progress(formula, letter), rest)


@settings(max_examples=200, deadline=None)
@given(formulas(max_leaves=10), traces(max_len=4))
def test_simplification_preserves_meaning(formula, trace):
    assert holds(simplify(formula), trace) == holds(formula, trace)
    assert holds(neg(formula), trace) != holds(formula, trace)


def test_simplifying_constructors():
    assert conj([]) == TRUE and disj([]) == FALSE
    assert conj([A, TRUE, A]) == A
    assert conj([A, neg(A)]) == FALSE and disj([A, neg(A)]) == TRUE
    assert conj([B, A]) == conj([A, B]) == conj([conj([A, B]), A])
    assert neg(parse("X a")) == parse("WX !a")
    assert neg(parse("F a & G b")) == parse("F !b | G !a")
    assert progress(parse("X a"), frozenset()) == conj([A, ALIVE])
    assert progress(parse("WX a"), frozenset()) == disj([A, END])


def test_states_evaluate_atoms_and_comparisons():
    level = Atom("level", ("tank",))
    s = State(frozenset({Atom("at", ("can", "table"))}), FluentMap({level: Fraction(1, 2)}))
    unknown = State(frozenset())
    assert evaluate_now(parse("(at can table) & (level tank) <= 1/2"), s)
    assert not evaluate_now(parse("(level tank) < 0.5"), s)
    assert evaluate_now(parse("(level tank) != 1"), s)
    # a comparison on an unknown fluent is false, and so its negation is true
    assert not evaluate_now(parse("(level tank) != 1"), unknown)
    assert evaluate_now(parse("!((level tank) <= 1)"), unknown)
    assert holds(parse("F((level tank) >= 0.5)"), [unknown, s])
    with pytest.raises(ValueError, match="temporal"):
        evaluate_now(parse("X a"), s)


def test_atomics_in_first_occurrence_order():
    f = parse("F(b & X (c U a)) | b")
    assert atomics(f) == (B, C, A)
    assert atomics(parse("x <= 1")) == (Compare(Atom("x"), "<=", 1),)


def test_position_out_of_range():
    with pytest.raises(ValueError, match="outside"):
        holds(A, [letters("a")], 2)


@settings(max_examples=150, deadline=None)
@given(formulas(max_leaves=7), traces(max_len=5).filter(bool))
def test_agrees_with_flloat_on_nonempty_traces(formula, trace):
    """flloat (test-only) evaluates the same LTLf semantics on non-empty traces."""
    parser = _flloat_parser()
    theirs = parser(_flloat_text(formula))
    word = [{n: Prop(Atom(n)) in letter for n in "abc"} for letter in trace]
    assert theirs.truth(word, 0) == holds(formula, trace)


def _flloat_parser():
    ltlf = pytest.importorskip("flloat.parser.ltlf")
    global _PARSER
    if _PARSER is None:
        _PARSER = ltlf.LTLfParser()
    return _PARSER


_PARSER = None


def _flloat_text(formula) -> str:
    """Our canonical text is flloat's syntax once bare atoms are lowercase names."""
    return to_str(formula)
