"""The evaluator: AMLGym's syntactic precision and recall, on pddl package domains."""

from __future__ import annotations

import functools
from pathlib import Path

import pddl
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pddl.logic.base import And

from cdi_plan.evaluate import CATEGORIES, EvaluationReport, Score, evaluate, evaluate_files
from cdi_plan.exceptions import InputError
from cdi_plan.io.pddl_read import parse_pddl_domain, read_pddl_domain

FIXTURES = Path(__file__).parents[1] / "fixtures"
DOMAINS = sorted(p.parent for p in (FIXTURES / "domains").glob("*/domain.pddl"))
BW = FIXTURES / "domains" / "blocksworld" / "domain.pddl"
LEARNED = FIXTURES / "evaluate" / "blocksworld-learned.pddl"
RENAMED = FIXTURES / "evaluate" / "blocksworld-learned-renamed.pddl"


def _domain(actions: str, predicates: str = "(p ?x) (q ?x ?y) (r)", extra: str = "") -> str:
    return f"""(define (domain t) (:requirements :strips :typing :negative-preconditions
      :disjunctive-preconditions :equality) (:types thing) {extra} (:predicates {predicates})
      {actions})"""


def _eval_text(learned: str, true: str) -> EvaluationReport:
    return evaluate(parse_pddl_domain(learned), parse_pddl_domain(true))


@pytest.mark.parametrize("domain", DOMAINS, ids=lambda d: d.name)
def test_true_domain_scores_one_against_itself(domain: Path) -> None:
    report = evaluate_files(domain / "domain.pddl", domain / "domain.pddl")
    assert report.precision == report.recall == 1.0
    assert all(
        op.learned is not None and not op.missing and not op.extra for op in report.operators
    )
    assert len(report.operators) == len(pddl.parse_domain(domain / "domain.pddl").actions)


def test_matches_amlgym_on_an_imperfect_blocksworld() -> None:
    # Reference values computed with amlgym 1.0.13 (amlgym.metrics.syntactic_precision and
    # syntactic_recall, which round to 2 decimals) on exactly these two files.
    amlgym_precision = {"pos_pre": 0.88, "neg_pre": 0.75, "add": 1.0, "del": 0.92, None: 0.9}
    amlgym_recall = {"pos_pre": 0.62, "neg_pre": 1.0, "add": 0.75, "del": 0.67, None: 0.68}
    report = evaluate_files(LEARNED, BW)
    for category in (*CATEGORIES, None):
        assert round(report.macro_precision(category), 2) == amlgym_precision[category]
        assert round(report.macro_recall(category), 2) == amlgym_recall[category]
    # and the exact values, counted by hand from the file's comments
    assert report.macro_precision("pos_pre") == (1 + 1 + 1 / 2 + 1) / 4
    assert report.macro_recall("del") == (2 / 3 + 1 + 1 + 0) / 4
    assert report.precision == (6 / 7 + 1 + 6 / 8 + 1) / 4
    assert report.recall == (6 / 7 + 1 + 6 / 7 + 0) / 4


def test_per_operator_details_and_unmatched_conventions() -> None:
    report = evaluate_files(LEARNED, BW)
    ops = {op.name: op for op in report.operators}
    assert list(ops) == ["pick_up", "put_down", "stack", "unstack"]
    assert report.extra_operators == ("noop",)
    assert ops["pick_up"].missing == (("del", "(handempty)"),)
    assert ops["pick_up"].extra == (("neg_pre", "(holding ?x)"),)
    assert ops["stack"].score("pos_pre") == Score(tp=1, fp=1, fn=1)
    assert ops["stack"].score("del") == Score(tp=2, fp=1, fn=0)
    unstack = ops["unstack"]
    assert unstack.learned is None
    assert unstack.score().precision == 1.0 and unstack.score().recall == 0.0
    assert unstack.score("neg_pre") == Score() and unstack.score("neg_pre").recall == 1.0
    assert ops["put_down"].score() == Score(tp=5, fp=0, fn=0)


def test_names_variables_and_types_do_not_matter_positions_do() -> None:
    plain, renamed = evaluate_files(LEARNED, BW), evaluate_files(RENAMED, BW)
    assert [op.scores for op in plain.operators] == [op.scores for op in renamed.operators]
    assert [op.learned for op in renamed.operators] == ["Pick-Up", "put_down", "STACK", None]
    swapped = BW.read_text().replace(
        ":parameters (?x - block ?y - block)\n\t     :precondition (and (holding ?x)",
        ":parameters (?y - block ?x - block)\n\t     :precondition (and (holding ?x)",
    )
    assert swapped != BW.read_text()
    report = _eval_text(swapped, BW.read_text())
    stack = next(op for op in report.operators if op.name == "stack")
    assert stack.score() == Score(tp=1, fp=6, fn=6)  # only the nullary (handempty) matches
    assert report.precision < 1


def test_extra_parameters_make_false_positives() -> None:
    true = _domain("(:action a :parameters (?x) :precondition (p ?x) :effect (r))")
    learned = _domain(
        "(:action a :parameters (?x ?y) :precondition (and (p ?x) (q ?x ?y)) :effect (r))"
    )
    op = _eval_text(learned, true).operators[0]
    assert op.score("pos_pre") == Score(tp=1, fp=1, fn=0)


def test_equality_is_symmetric_constants_and_case_are_normalised() -> None:
    consts = "(:constants Table - thing)"
    true = _domain(
        "(:action A :parameters (?x ?y) :precondition (and (not (= ?x ?y)) (q ?x Table))"
        " :effect (not (r)))",
        extra=consts,
    )
    learned = _domain(
        "(:action a :parameters (?u ?v) :precondition (and (not (= ?v ?u)) (Q ?u table))"
        " :effect (not (R)))",
        predicates="(p ?x) (Q ?x ?y) (R)",
        extra=consts.replace("Table", "table"),
    )
    report = _eval_text(learned, true)
    assert report.precision == report.recall == 1.0
    assert report.operators[0].score("neg_pre") == Score(tp=1)


def test_numeric_parts_are_scored_apart_from_the_classical_categories() -> None:
    tank = (FIXTURES / "walk" / "tank.pddl").read_text()
    other = tank.replace("(increase (level ?t) 0.5)", "(increase (level ?t) 7)").replace(
        "(< (level ?t) 2)", "(< (level ?t) 9)"
    )
    assert other != tank
    report = _eval_text(other, tank)
    for category in CATEGORIES:
        assert report.macro_precision(category) == report.macro_recall(category) == 1.0
    fill = next(op for op in report.operators if op.name == "fill")
    assert fill.score("pos_pre") == Score(tp=1)
    assert fill.score("num_pre") == Score(fp=1, fn=1)
    assert fill.score("num_eff") == Score(fp=1, fn=1)
    assert fill.numeric_missing == (
        ("num_pre", "(level ?t) - 2 < 0"),
        ("num_eff", "(level ?t) := (level ?t) + 1/2"),
    )
    assert fill.score() == Score(tp=1, fp=2, fn=2)  # pooled over all six categories
    # total-cost effects (action costs) are not scored
    assert next(op for op in report.operators if op.name == "Open-Valve").score() == Score(tp=2)


# ---- numeric canonical forms

_NUM_FUNCTIONS = "(:functions (fuel ?a) (dist ?a ?b) (burn ?a) (cap ?a) (total-cost))"


def _num_op(pre: str, eff: str = "(p ?x)", params: str = "?x ?y") -> str:
    return f"""(define (domain t) (:requirements :strips :numeric-fluents :action-costs)
      (:predicates (p ?x)) {_NUM_FUNCTIONS}
      (:action a :parameters ({params}) :precondition (and {pre}) :effect (and {eff})))"""


def _num_scores(learned: tuple[str, str], true: tuple[str, str]) -> tuple[Score, Score]:
    return _eval_text(_num_op(*learned), _num_op(*true)).operators[0].numeric


@pytest.mark.parametrize(
    ("learned", "true"),
    [
        # sides swapped, factors of a product reordered
        ("(<= (* (burn ?x) (dist ?x ?y)) (fuel ?x))", "(>= (fuel ?x) (* (dist ?x ?y) (burn ?x)))"),
        # a positive factor, terms moved across
        ("(<= (* 2 (fuel ?x)) (+ (* 2 (cap ?x)) 4))", "(<= (- (fuel ?x) (cap ?x)) 2)"),
        ("(not (>= (fuel ?x) (cap ?x)))", "(< (fuel ?x) (cap ?x))"),
        ("(> (cap ?x) (fuel ?x))", "(< (fuel ?x) (cap ?x))"),
        ("(= (* -3 (fuel ?x)) -6)", "(= (fuel ?x) 2)"),
        ("(<= (/ (fuel ?x) 4) 0.25)", "(<= (fuel ?x) 1)"),
        ("(<= (- (fuel ?x)) (- 3))", "(>= (fuel ?x) 3)"),
        # N-SAM's style: normalised coefficients written with 4 decimals
        (
            "(<= (+ (* (fuel ?x) 0.7071) (* (cap ?x) -0.7071)) -0.7071)",
            "(<= (+ (fuel ?x) 1) (cap ?x))",
        ),
    ],
)
def test_equivalent_numeric_preconditions_match(learned: str, true: str) -> None:
    assert _num_scores((learned, "(p ?x)"), (true, "(p ?x)"))[0] == Score(tp=1)


@pytest.mark.parametrize(
    ("learned", "true"),
    [
        (
            "(decrease (fuel ?x) (* (dist ?x ?y) (burn ?x)))",
            "(increase (fuel ?x) (* -1 (dist ?x ?y) (burn ?x)))",
        ),
        ("(decrease (fuel ?x) 2)", "(assign (fuel ?x) (- (fuel ?x) 2))"),
        ("(increase (fuel ?x) (- (cap ?x) (fuel ?x)))", "(assign (fuel ?x) (cap ?x))"),
        ("(scale-up (fuel ?x) 2)", "(increase (fuel ?x) (fuel ?x))"),
        ("(scale-down (fuel ?x) 4)", "(assign (fuel ?x) (* 0.25 (fuel ?x)))"),
    ],
)
def test_equivalent_numeric_effects_match(learned: str, true: str) -> None:
    assert _num_scores(("", learned), ("", true))[1] == Score(tp=1)


@pytest.mark.parametrize(
    ("learned", "true"),
    [
        ("(>= (fuel ?x) (cap ?x))", "(> (fuel ?x) (cap ?x))"),  # strictness matters
        ("(>= (fuel ?x) (cap ?x))", "(<= (fuel ?x) (cap ?x))"),  # so does the direction
        ("(>= (fuel ?y) (cap ?x))", "(>= (fuel ?x) (cap ?x))"),  # and the parameter
        ("(<= (fuel ?x) 16)", "(<= (fuel ?x) (cap ?x))"),  # a copied bound is not the relation
    ],
)
def test_different_numeric_preconditions_do_not_match(learned: str, true: str) -> None:
    assert _num_scores((learned, "(p ?x)"), (true, "(p ?x)"))[0] == Score(fp=1, fn=1)


def test_numeric_parameters_are_matched_by_position() -> None:
    learned = _num_op(
        "(>= (fuel ?u) (* (dist ?u ?v) (burn ?u)))",
        "(decrease (fuel ?u) (* (dist ?u ?v) (burn ?u))) (increase (total-cost) 3)",
        params="?u ?v",
    )
    true = _num_op(
        "(>= (fuel ?x) (* (dist ?x ?y) (burn ?x))) (<= (fuel ?x) (cap ?x))",
        "(decrease (fuel ?x) (* (dist ?x ?y) (burn ?x))) (increase (total-cost) 1)",
    )
    op = _eval_text(learned, true).operators[0]
    assert op.numeric == (Score(tp=1, fn=1), Score(tp=1))
    assert op.numeric_missing == (("num_pre", "-(cap ?x) + (fuel ?x) <= 0"),)
    data = _eval_text(learned, true).to_json()
    assert data["categories"]["num_pre"] == {"precision": 1.0, "recall": 0.5}
    assert ["num_pre", "-(cap ?x) + (fuel ?x) <= 0"] in data["operators"][0]["missing"]


def test_division_by_a_fluent_is_refused() -> None:
    text = _num_op("(<= (/ (fuel ?x) (cap ?x)) 1)")
    with pytest.raises(InputError, match="division by a non-constant"):
        _eval_text(text, text)


def test_terms_typed_object_are_read() -> None:
    text = """(define (domain t) (:requirements :strips :typing :numeric-fluents)
      (:types plane city - object) (:predicates (at ?x - object ?c - city))
      (:functions (fuel ?p - plane))
      (:action go :parameters (?p - plane ?c - city ?x - object)
        :precondition (and (at ?p ?c) (at ?x ?c) (>= (fuel ?p) 1))
        :effect (and (decrease (fuel ?p) 1))))"""
    report = evaluate(parse_pddl_domain(text), parse_pddl_domain(text))
    assert report.precision == report.recall == 1.0
    assert report.operators[0].numeric == (Score(tp=1), Score(tp=1))


@pytest.mark.parametrize("requirements", ["", "(:requirements :strips)"])
def test_undeclared_typing_fluents_and_costs_are_declared(requirements: str) -> None:
    # as in unified-planning's test domains, which its reader and ENHSP accept
    text = f"""(define (domain t) {requirements} (:types plane)
      (:functions (fuel ?p - plane) (total-cost))
      (:action go :parameters (?p - plane)
        :precondition (>= (fuel ?p) 1)
        :effect (and (decrease (fuel ?p) 1) (increase (total-cost) 2))))"""
    domain = parse_pddl_domain(text)
    names = {str(r) for r in domain.requirements}
    assert {":typing", ":numeric-fluents", ":action-costs"} <= names
    assert evaluate(domain, domain).recall == 1.0


@settings(max_examples=40, deadline=None)
@given(
    st.lists(st.integers(-5, 5), min_size=3, max_size=3),
    st.integers(-9, 9),
    st.integers(1, 7),
)
def test_scaled_and_swapped_conditions_match(coefs: list[int], const: int, k: int) -> None:
    fluents = ("(fuel ?x)", "(cap ?x)", "(* (dist ?x ?y) (burn ?x))")
    lhs = "(+ " + " ".join(f"(* {c} {f})" for c, f in zip(coefs, fluents, strict=True)) + ")"
    scaled = "(+ " + " ".join(f"(* {c * k} {f})" for c, f in zip(coefs, fluents, strict=True))
    true = f"(<= {lhs} {const})"
    learned = f"(>= {const * k} {scaled}))"
    assert _num_scores((learned, "(p ?x)"), (true, "(p ?x)"))[0] == Score(tp=1)


def test_disjunctions_are_refused_with_the_right_file(tmp_path: Path) -> None:
    bad = tmp_path / "learned.pddl"
    bad.write_text(
        _domain("(:action a :parameters (?x) :precondition (or (p ?x) (r)) :effect (r))")
    )
    good = tmp_path / "true.pddl"
    good.write_text(_domain("(:action a :parameters (?x) :precondition (p ?x) :effect (r))"))
    with pytest.raises(InputError, match=r"learned\.pddl: learned domain, action a, prec"):
        evaluate_files(bad, good)
    with pytest.raises(InputError, match=r"learned\.pddl: true domain, action a"):
        evaluate_files(good, bad)
    nothing = tmp_path / "empty.pddl"
    nothing.write_text(_domain(""))
    with pytest.raises(InputError, match=r"empty\.pddl: the true domain has no actions"):
        evaluate_files(good, nothing)


@pytest.mark.parametrize("precondition", ["", ":precondition ()", ":precondition ( )"])
def test_missing_precondition_is_read_as_empty(tmp_path: Path, precondition: str) -> None:
    f = tmp_path / "d.pddl"
    f.write_text(_domain(f"(:action a :parameters (?x) {precondition} :effect (p ?x))"))
    report = evaluate(read_pddl_domain(f), read_pddl_domain(f))
    assert report.operators[0].score("add") == Score(tp=1)


@functools.cache
def _true_bw() -> pddl.core.Domain:
    return pddl.parse_domain(BW)


def _operands(formula: object) -> list[object]:
    return list(formula.operands) if isinstance(formula, And) else [formula]


@st.composite
def _dropped(draw: st.DrawFn) -> tuple[pddl.core.Domain, list[float]]:
    """Blocksworld with a random subset of each operator's literals removed."""
    true = _true_bw()
    actions, recalls = [], []
    for action in sorted(true.actions, key=lambda a: a.name):
        pre, eff = _operands(action.precondition), _operands(action.effect)
        keep_pre = draw(st.lists(st.booleans(), min_size=len(pre), max_size=len(pre)))
        keep_eff = draw(st.lists(st.booleans(), min_size=len(eff), max_size=len(eff)))
        kept_pre = [x for x, k in zip(pre, keep_pre, strict=True) if k]
        kept_eff = [x for x, k in zip(eff, keep_eff, strict=True) if k]
        recalls.append((len(kept_pre) + len(kept_eff)) / (len(pre) + len(eff)))
        actions.append(
            pddl.core.Action(action.name, list(action.parameters), And(*kept_pre), And(*kept_eff))
        )
    domain = pddl.core.Domain(
        "learned",
        requirements=true.requirements,
        types=true.types,
        predicates=true.predicates,
        actions=actions,
    )
    return domain, recalls


@settings(max_examples=25, deadline=None)
@given(_dropped())
def test_dropping_literals_keeps_precision_and_lowers_recall_exactly(
    case: tuple[pddl.core.Domain, list[float]],
) -> None:
    learned, recalls = case
    report = evaluate(learned, _true_bw())
    assert report.precision == 1.0
    assert report.recall == pytest.approx(sum(recalls) / len(recalls))
