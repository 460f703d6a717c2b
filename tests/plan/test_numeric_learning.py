from __future__ import annotations

import random
from fractions import Fraction
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cdi_plan.exceptions import InputError
from cdi_plan.io.pddl_write import domain_to_text
from cdi_plan.io.transitions import iter_records
from cdi_plan.learn import LearnerConfig, OperatorLearner
from cdi_plan.learn.numeric import _candidates
from cdi_plan.learn.numeric_fit import feature_matrix, fit_effect, monomial_columns, monomials
from cdi_plan.learn.numeric_rows import common_features
from cdi_plan.model import Atom, FluentMap, State, Transition, parse_atom, parse_lifted_atom
from cdi_plan.numeric import Expr, NumericCondition, NumericEffect

F = Fraction


def S(facts=(), **fluents) -> State:
    return State(
        frozenset(parse_atom(a) for a in facts),
        FluentMap({parse_atom(k.replace("__", " ").join("()")): v for k, v in fluents.items()}),
    )


def L(text: str) -> Atom:
    return parse_lifted_atom(text)


def _counter_state(values: dict[str, int], max_int: int) -> State:
    fluents = {Atom("value", (k,)): v for k, v in values.items()}
    return State(frozenset(), FluentMap({**fluents, Atom("max_int"): max_int}))


def counters_walk(seed: int, n: int = 400, counters: int = 3, max_int: int = 6) -> list[Transition]:
    rng = random.Random(seed)
    names = [f"c{i}" for i in range(counters)]
    values = dict.fromkeys(names, 0)
    out = []
    for _ in range(n):
        options = [("increment", c) for c in names if values[c] + 1 <= max_int]
        options += [("decrement", c) for c in names if values[c] >= 1]
        action, c = rng.choice(options)
        before = dict(values)
        values[c] += 1 if action == "increment" else -1
        out.append(
            Transition(
                _counter_state(before, max_int), _counter_state(values, max_int), Atom(action, (c,))
            )
        )
    return out


def test_counters_is_learned_exactly_with_a_relational_precondition() -> None:
    learner = OperatorLearner()
    learner.declare_objects({f"c{i}": "counter" for i in range(3)})
    learner.add_all(counters_walk(0))
    domain = learner.domain()
    inc, dec = domain.operator("increment"), domain.operator("decrement")
    v, m = L("(value ?counter)"), L("(max_int)")
    assert inc.numeric_effect == (NumericEffect(v, "increase", Expr.constant(1)),)
    assert dec.numeric_effect == (NumericEffect(v, "increase", Expr.constant(-1)),)
    assert inc.numeric_precondition == (
        NumericCondition(Expr.of([((v,), 1), ((), 1), ((m,), -1)]), "<="),
    )
    assert dec.numeric_precondition == (NumericCondition(Expr.of([((v,), 1), ((), -1)]), ">="),)
    text = domain_to_text(domain)
    assert "(<= (+ (value ?counter) 1) (max_int))" in text
    assert "(decrease (value ?counter) 1)" in text


def test_the_learned_counters_bound_generalises_to_a_larger_maximum() -> None:
    learner = OperatorLearner()
    learner.add_all(counters_walk(1))
    inc = learner.domain().operator("increment")
    big = State(frozenset(), FluentMap({Atom("value", ("c0",)): 40, Atom("max_int"): 50}))
    assert inc.applicable(big, ("c0",))
    assert inc.apply(big, ("c0",)).value(Atom("value", ("c0",))) == 41


def test_safe_mode_keeps_the_observed_box() -> None:
    learner = OperatorLearner(LearnerConfig(numeric_preconditions="safe"))
    learner.add_all(counters_walk(2))
    inc = learner.domain().operator("increment")
    big = State(frozenset(), FluentMap({Atom("value", ("c0",)): 40, Atom("max_int"): 50}))
    assert not inc.applicable(big, ("c0",))  # outside the training range
    for t in counters_walk(2):
        if t.action.name == "increment":
            assert inc.applicable(t.state, t.action.args)


def test_a_product_of_two_fluents_is_found() -> None:
    fuel, dist, burn = L("(fuel ?a)"), L("(distance ?c1 ?c2)"), L("(slow-burn ?a)")
    rng = random.Random(3)
    rows = []
    for _ in range(20):
        pre = {
            fuel: F(rng.randint(500, 900)),
            dist: F(rng.randint(1, 99)),
            burn: F(rng.randint(1, 5)),
            L("(capacity ?a)"): F(1000),
        }
        rows.append((pre, {fuel: pre[fuel] - pre[dist] * pre[burn]}))
    fit = fit_effect(fuel, rows, sorted(rows[0][0]))
    assert fit is not None and fit.determined
    assert fit.effect == NumericEffect(fuel, "increase", Expr.of([((dist, burn), -1)]))


def test_assign_and_rational_coefficients() -> None:
    x, c = L("(x ?b)"), L("(cap ?b)")
    rows = [({x: F(v), c: F(w)}, {x: F(w)}) for v, w in ((1, 7), (3, 9), (2, 4))]
    assert fit_effect(x, rows, [c, x]).effect == NumericEffect(x, "assign", Expr.of([((c,), 1)]))
    rows = [({x: F(v)}, {x: F(v) + F(3, 2)}) for v in (0, 1, 5)]
    assert fit_effect(x, rows, [x]).effect == NumericEffect(x, "increase", Expr.constant(F(3, 2)))


def test_no_consistent_effect_is_reported_not_invented() -> None:
    data = [Transition(S(x=v), S(x=v * v + 1), Atom("sq")) for v in (1, 2, 3, 5)]
    learner = OperatorLearner()
    learner.add_all(data)
    (op,) = learner.domain().operators
    assert op.numeric_effect == ()
    (report,) = learner.report().operators
    assert any("no consistent numeric effect on (x)" in n for n in report.numeric_notes)


def test_one_observation_does_not_crash_and_is_flagged() -> None:
    learner = OperatorLearner()
    learner.add(Transition(S(x=1, y=4), S(x=3, y=4), Atom("go")))
    (op,) = learner.domain().operators
    assert op.numeric_effect == (NumericEffect(Atom("x"), "increase", Expr.constant(2)),)
    assert any("1 observation" in n for n in learner.report().operators[0].numeric_notes)


def test_failures_are_evidence_for_a_numeric_precondition() -> None:
    ok = [Transition(S(charge=c), S(charge=c - 2), Atom("drive")) for c in (5, 7, 9, 2, 3)]
    failed = [Transition(S(charge=1), S(charge=1), Atom("drive"), success=False)]
    learner = OperatorLearner()
    learner.add_all(ok + failed)
    op = learner.domain().operator("drive")
    assert op.numeric_precondition == (
        NumericCondition(Expr.of([((Atom("charge"),), 1), ((), -2)]), ">="),
    )


def _reach_walk(past: int) -> list[Transition]:
    """Transitions of ``grab`` (needs ``0 <= pos - target <= 2``) and ``step`` (``pos += 1``).

    For each of six targets, every offset ``pos - target`` from -10 to 2 is visited 10 times
    (``grab`` taken twice where it applies), offset 3 ``past`` times: at that rate, too few
    visits to show the upper side as a precondition (1.2 grabs expected there, 3 needed).
    """
    out = []
    for target in range(-12, 12, 4):
        for offset in [*range(-10, 3), *[3] * past]:
            for i in range(10 if offset <= 2 else 1):
                s = S(pos__r=target + offset, target__t=target)
                if 0 <= offset <= 2 and i % 5 == 0:
                    after = State(s.facts | {parse_atom("(held t)")}, s.fluents)
                    out.append(Transition(s, after, Atom("grab", ("r", "t"))))
                else:
                    after = S(pos__r=target + offset + 1, target__t=target)
                    out.append(Transition(s, after, Atom("step", ("r",))))
    return out


def test_a_one_sided_guard_is_closed_where_the_walks_went_past_it() -> None:
    learner = OperatorLearner()
    learner.declare_objects({"r": "robot", "t": "thing"})
    learner.add_all(_reach_walk(past=1))
    grab = learner.domain().operator("grab")
    pos, target = L("(pos ?robot)"), L("(target ?thing)")
    offset = Expr.of([((pos,), 1), ((target,), -1)])
    assert set(grab.numeric_precondition) == {
        NumericCondition(offset, ">="),  # learned from the evidence
        NumericCondition(offset + Expr.constant(-2), "<="),  # closed at the farthest grab
    }
    for at, applicable in ((102, True), (103, False)):  # relative to the target, not the range
        far = State(frozenset(), FluentMap({Atom("pos", ("r",)): at, Atom("target", ("t",)): 100}))
        assert grab.applicable(far, ("r", "t")) is applicable


def test_a_guard_stays_one_sided_when_executions_reach_the_farthest_state() -> None:
    learner = OperatorLearner()
    learner.declare_objects({"r": "robot", "t": "thing"})
    learner.add_all(_reach_walk(past=0))
    pos, target = L("(pos ?robot)"), L("(target ?thing)")
    offset = Expr.of([((pos,), 1), ((target,), -1)])
    assert learner.domain().operator("grab").numeric_precondition == (
        NumericCondition(offset, ">="),
    )


def _learn_file(path: Path) -> OperatorLearner:
    learner = OperatorLearner()
    for record in iter_records(path.read_text(encoding="utf-8").splitlines(), str(path)):
        learner.declare_objects(record.objects)
        learner.add(record.transition)
    return learner


def test_a_band_guard_is_learned_without_a_spurious_offset(fixtures: Path) -> None:
    """``scan`` needs ``0 <= x + y - h <= 8`` and ``0 <= y - x - h <= 8`` (fixture README).

    The walk also gives ``x + h * y >= -4`` (a constant from the data) more evidence than any
    side of the band; kept, it hid the far side ``y - x - h <= 8``. Checked far from the
    training levels (-4..4), where a copied constant or an open side shows.
    """
    domain = _learn_file(fixtures / "numeric" / "survey" / "walk.jsonl").domain()
    assert [op.name for op in domain.operators if op.numeric_precondition] == ["scan"]
    scan = domain.operator("scan")
    for h in (-60, 100):
        for x in range(-20, 21):
            for y in range(h - 25, h + 26):
                fluents = {Atom("x", ("r",)): x, Atom("y", ("r",)): y, Atom("h", ("s0",)): h}
                state = State(frozenset(), FluentMap(fluents))
                band = 0 <= x + y - h <= 8 and 0 <= y - x - h <= 8
                assert scan.applicable(state, ("r", "s0")) is band, (x, y, h)


def test_each_candidate_half_space_is_counted_once(fixtures: Path) -> None:
    """``x - y - h >= m`` and ``y + h - x <= -m`` are one candidate bound, not two.

    Their number ``K`` sets the evidence a constant from the data needs (``ln K`` more), and
    counting each half-space twice (once from ``x``, once from ``y``) asked too much.
    """
    learner = _learn_file(fixtures / "numeric" / "survey" / "walk.jsonl")
    acc = learner._labelled["scan"]
    rows = acc.numeric.lifted(frozenset(acc.constants))
    features = common_features(rows)
    monos = monomials(features)
    data = monomial_columns(feature_matrix([pre for pre, _ in rows], features), features, monos)
    cands = _candidates(monos, lambda f: f.name in ("x", "y"), False, data)
    half_spaces = set()
    for cand in cands:
        coefs = tuple(sorted(cand.coefs))
        op = cand.op
        if coefs[0][1] < 0:
            coefs, op = tuple((j, -c) for j, c in coefs), {">=": "<=", "<=": ">="}[op]
        half_spaces.add((coefs, op, cand.snapped))
    assert len(cands) > 10
    assert len(half_spaces) == len(cands)


def test_degenerate_numeric_data_does_not_crash() -> None:
    """Constant and collinear columns, repeated rows, failures inside every bound."""
    same = [Transition(S(a=1, b=2), S(a=2, b=2), Atom("go")) for _ in range(3)]
    line = [Transition(S(a=k, b=2 * k), S(a=k + 1, b=2 * k), Atom("go")) for k in range(5)]
    failed = [Transition(S(a=1, b=2), S(a=1, b=2), Atom("go"), success=False)]
    for data in (same, line, same + failed, line + failed, failed):
        learner = OperatorLearner()
        learner.add_all(data)
        domain_to_text(learner.domain())


def test_a_fluent_cannot_become_undefined_in_labelled_data() -> None:
    with pytest.raises(InputError, match=r"\(x\) is defined before \(go\) but undefined after"):
        OperatorLearner().add(Transition(S(x=1), S(), Atom("go")))


def test_effects_mode_learns_purely_numeric_operators() -> None:
    data = []
    for d in (5, 4, 3, 7, 2):
        data.append(Transition(S(dist__can=d), S(dist__can=d - 1)))
        data.append(Transition(S(dist__can=d), S(dist__can=d + 1)))
    learner = OperatorLearner(LearnerConfig(mode="effects"))
    learner.add_all(data)
    ops = {op.name: op for op in learner.domain().operators}
    assert set(ops) == {"decrease-dist", "increase-dist"}
    down = ops["decrease-dist"]
    assert down.parameters == (("?o", "object"),)
    assert down.numeric_effect == (NumericEffect(L("(dist ?o)"), "increase", Expr.constant(-1)),)


@settings(max_examples=40, deadline=None)
@given(
    st.integers(-5, 5),
    st.integers(-5, 5),
    st.integers(0, 3),
    st.lists(st.tuples(st.integers(-20, 20), st.integers(-20, 20)), min_size=4, max_size=12),
)
def test_learned_numeric_effects_reproduce_their_data(a: int, b: int, c: int, points) -> None:
    """x' = x + a*y + b, z' = c*y: the learner must reproduce every transition exactly."""
    data = [
        Transition(S(x=x, y=y, z=0), S(x=x + a * y + b, y=y, z=c * y), Atom("act"))
        for x, y in points
    ]
    learner = OperatorLearner()
    learner.add_all(data)
    (op,) = learner.domain().operators
    for t in data:
        assert op.apply(t.state, ()).fluents == t.next_state.fluents


def test_numeric_domains_are_read_by_unified_planning(tmp_path: Path) -> None:
    from unified_planning.io import PDDLReader

    learner = OperatorLearner()
    learner.add_all(counters_walk(4))
    path = tmp_path / "counters.pddl"
    path.write_text(domain_to_text(learner.domain()))
    problem = PDDLReader().parse_problem(str(path))
    assert {a.name for a in problem.actions} == {"increment", "decrement"}
