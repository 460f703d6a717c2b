from fractions import Fraction
from itertools import product

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cdi_plan.exceptions import InputError
from cdi_plan.model import Atom, FluentMap, State
from cdi_rl.automata import (
    Automaton,
    chain_automaton,
    check_deterministic,
    plan_automaton,
    progression_automaton,
    satisfiable_literals,
)
from cdi_rl.ltl import TRUE, Not, Prop, atomics, conj, holds, parse, to_str
from cdi_rl.ltl.plan import chain_formula, plan_formula

from .ltl_strategies import A, B, all_traces, formulas, traces

P = [Prop(Atom(n)) for n in "pqrs"]


def literal_sets(atoms):
    """Conjunctions of literals over ``atoms``, satisfiable and non-trivial."""
    lit = st.tuples(st.sampled_from(atoms), st.booleans())
    return st.lists(lit, min_size=1, max_size=2, unique_by=lambda x: x[0]).map(
        lambda lits: conj(a if pos else Not(a) for a, pos in lits)
    )


def equivalent(x: Automaton, y: Automaton) -> bool:
    """Product search: do two complete DFAs accept the same letters-sequences?"""
    atoms = sorted(set(x.atoms) | set(y.atoms), key=to_str)
    letters = [
        frozenset(a for a, on in zip(atoms, bits, strict=True) if on)
        for bits in product((False, True), repeat=len(atoms))
    ]
    seen, stack = set(), [(x.initial, y.initial)]
    while stack:
        pair = stack.pop()
        if pair in seen:
            continue
        seen.add(pair)
        if (pair[0] in x.accepting) != (pair[1] in y.accepting):
            return False
        stack += [(x.successor(pair[0], s), y.successor(pair[1], s)) for s in letters]
    return True


def minimal(automaton: Automaton) -> bool:
    """No two distinct states accept the same language (checked pairwise by product search)."""
    n = len(automaton.states)
    for u in range(n):
        for v in range(u + 1, n):
            a = Automaton(
                automaton.atoms, automaton.states, u, automaton.accepting, automaton.edges
            )
            b = Automaton(
                automaton.atoms, automaton.states, v, automaton.accepting, automaton.edges
            )
            if equivalent(a, b):
                return False
    return True


def agrees_on_all_traces(automaton: Automaton, formula, max_len: int = 5) -> None:
    for trace in all_traces(atomics(formula), max_len):
        assert automaton.accepts(trace) == holds(formula, trace), [set(t) for t in trace]


@settings(max_examples=25, deadline=None)
@given(formulas(atoms=(A, B), max_leaves=6))
def test_progression_automaton_agrees_with_holds_up_to_length_5(formula):
    automaton = progression_automaton(formula)
    check_deterministic(automaton)
    agrees_on_all_traces(automaton, formula, max_len=5)


@settings(max_examples=40, deadline=None)
@given(formulas(max_leaves=7), st.lists(traces(max_len=8), min_size=20, max_size=20))
def test_progression_automaton_agrees_with_holds_three_atoms(formula, samples):
    automaton = progression_automaton(formula)
    agrees_on_all_traces(automaton, formula, max_len=3)
    for trace in samples:
        assert automaton.accepts(trace) == holds(formula, trace)


@settings(max_examples=25, deadline=None)
@given(formulas(max_leaves=6))
def test_progression_automaton_is_minimal(formula):
    assert minimal(progression_automaton(formula))


@settings(max_examples=30, deadline=None)
@given(st.lists(literal_sets(P[:3]), max_size=3), st.sampled_from([TRUE, P[3], conj(P[2:])]))
def test_chain_automaton_is_exact_and_minimal(checkpoints, invariant):
    """The chain DFA recognises exactly the plan formula (language equivalence with the
    progression DFA, itself checked against ``holds``) and has the minimal number of states."""
    try:
        chain = chain_automaton(checkpoints, invariant)
    except InputError:  # a checkpoint contradicts the invariant (e.g. !s under G s)
        assert any(
            Not(a) in getattr(c, "args", (c,)) for c in checkpoints for a in atomics(invariant)
        )
        return
    formula = chain_formula(checkpoints, invariant)
    check_deterministic(chain)
    assert chain.formula == formula
    agrees_on_all_traces(chain, formula, max_len=3 if len(atomics(formula)) <= 3 else 2)
    progression = progression_automaton(formula)
    assert len(chain.states) == len(progression.states)
    assert equivalent(chain, progression)
    assert minimal(chain)


@pytest.mark.parametrize(
    "labels",
    [["p", "q", "p"], ["p & !q", "q", "!p"], ["p", "p", "p", "p"], ["q & p", "p"]],
)
def test_chain_automaton_on_every_trace_up_to_length_5(labels):
    checkpoints = [parse(t) for t in labels]
    for invariant in (TRUE, P[3]):
        formula = chain_formula(checkpoints, invariant)
        chain = chain_automaton(checkpoints, invariant)
        atoms = atomics(formula)
        if len(atoms) <= 2:
            agrees_on_all_traces(chain, formula, max_len=5)
        else:
            agrees_on_all_traces(chain, formula, max_len=4)


def test_chain_structure_with_invariant():
    p, q, _r, keep = P
    chain = chain_automaton([p, conj([q, Not(p)]), p], keep)
    assert len(chain.states) == 5  # 0..3 checkpoints reached, plus the sink
    assert chain.accepting == frozenset({3})
    assert chain.dead() == frozenset({4})
    assert chain.distances() == (3, 2, 1, 0, None)
    assert to_str(chain.formula) == "G s & F(p & X F(!p & q & X F p))"
    word = [{keep, p}, {keep, p, q}, {keep, q}, {keep}, {keep, p}]
    assert chain.run(word) == [0, 1, 1, 2, 2, 3]
    assert chain.run([{keep, p}, {p}]) == [0, 1, 4]


def test_unsatisfiable_checkpoints_and_non_literals_are_rejected():
    p, _q, _, keep = P
    with pytest.raises(InputError, match="never hold"):
        chain_automaton([conj([p, Not(keep)])], keep)
    with pytest.raises(InputError, match="conjunction of literals"):
        chain_automaton([parse("p | q")])
    with pytest.raises(InputError, match="never hold"):
        chain_automaton([parse("x <= 1 & x >= 2")])


@pytest.mark.parametrize(
    ("text", "sat"),
    [
        ("x <= 1 & x >= 1", True),
        ("x < 1 & x >= 1", False),
        ("x = 1 & x != 1", False),
        ("x >= 1 & x <= 1 & x != 1", False),
        ("x >= 1 & x <= 2 & x != 1", True),
        ("!(x <= 1) & !(x >= 1)", True),  # x unknown satisfies both negations
        ("x = 0 & !(x <= 1)", False),
        ("x = 3/2 & !(x <= 1)", True),
        ("p & !p", False),
    ],
)
def test_satisfiable_literals(text, sat):
    f = parse(text)
    lits = [(g.arg, False) if isinstance(g, Not) else (g, True) for g in f.args]
    assert satisfiable_literals(lits) is sat


def test_limits_are_reported():
    wide = conj(Prop(Atom(f"a{i}")) for i in range(13))
    with pytest.raises(InputError, match="max_atoms"):
        progression_automaton(wide)
    with pytest.raises(InputError, match="max_states"):
        progression_automaton(parse("F(a & X F(b & X F c))"), max_states=2)


def test_unminimised_progression_is_still_exact():
    f = parse("G(a -> X F b) & F a")
    raw = progression_automaton(f, minimize=False)
    small = progression_automaton(f)
    assert len(raw.states) >= len(small.states)
    agrees_on_all_traces(raw, f, 5)
    assert equivalent(raw, small)


def test_user_specification_with_comparisons():
    f = parse("G((level tank) <= 3) & F((level tank) >= 2 & X (valve open))")
    automaton = progression_automaton(f)
    agrees_on_all_traces(automaton, f, 4)
    level = Atom("level", ("tank",))

    def s(v, *facts):
        return State(frozenset(_atom(x) for x in facts), FluentMap({level: v}))

    assert automaton.accepts([s(1), s(Fraction(5, 2)), s(3, "valve open")])
    assert not automaton.accepts([s(1), s(Fraction(5, 2)), s(4, "valve open")])


# -- plan formulas from symbolic traces ------------------------------------------------------


def _atom(text):
    name, *args = text.split()
    return Atom(name, tuple(args))


def S(*facts, **fluents):
    atoms = frozenset(_atom(f) for f in facts)
    return State(atoms, FluentMap({Atom(k): v for k, v in fluents.items()}))


PICK_PLACE = [
    S("at can table", "handempty", "on table floor"),
    S("holding can", "on table floor"),
    S("holding can", "on table floor", "above drop"),
    S("at can drop", "handempty", "on table floor", "above drop"),
]


def test_plan_formula_of_pick_and_place():
    plan = plan_formula(
        PICK_PLACE,
        [Atom("pick", ("can",)), Atom("move", ("drop",)), Atom("place", ("can", "drop"))],
    )
    text = [to_str(c) for c in plan.checkpoints]
    assert text == [
        "(holding can) & !(at can table) & !handempty",
        "(above drop)",
        "(at can drop) & handempty & !(holding can)",
    ]
    assert to_str(plan.invariant) == "(on table floor)"
    assert plan.steps == (1, 2, 3)
    assert plan.actions[2] == Atom("place", ("can", "drop"))
    assert to_str(plan.formula) == (
        "G (on table floor) & F((holding can) & !(at can table) & !handempty & X F((above drop)"
        " & X F((at can drop) & handempty & !(holding can))))"
    )
    automaton = plan_automaton(plan)
    assert automaton.accepts(PICK_PLACE[1:])
    assert not automaton.accepts(PICK_PLACE[1:3])
    assert automaton.accepts([PICK_PLACE[0], *PICK_PLACE[1:3], PICK_PLACE[2], PICK_PLACE[3]])
    # the agent drops the table: the invariant is broken, the plan can never succeed
    broken = S("holding can")
    assert automaton.run([PICK_PLACE[1], broken])[-1] in automaton.dead()


def test_plan_formula_options():
    trace = [S("a", x=1), S("a", "b", x=3), S("a", "b", x=2), S("b", x=2)]
    plan = plan_formula(trace, deletes=False, invariant="none")
    assert [to_str(c) for c in plan.checkpoints] == ["b & x >= 3", "x <= 2"]
    assert plan.steps == (1, 2) and plan.invariant == TRUE  # step 3 only deletes: dropped
    equal = plan_formula(trace, numeric="equal")
    assert [to_str(c) for c in equal.checkpoints] == ["b & x = 3", "x = 2", "!a"]
    assert to_str(plan_formula(trace, numeric="none", invariant="none").checkpoints[0]) == "b"
    new = plan_formula([S(), S(y=Fraction(1, 2))], invariant="none")
    assert to_str(new.checkpoints[0]) == "y = 0.5"
    pre = plan_formula(trace[:2], preconditions=[parse("a & !b & x <= 1")], invariant="none")
    assert to_str(pre.checkpoints[0]) == "b & x >= 3 & a"  # !b and x <= 1 no longer hold
    assert to_str(plan_formula(trace[:2], invariant=[Atom("a")]).invariant) == "a"
    with pytest.raises(InputError, match="invariant atoms"):
        plan_formula(trace, invariant=[Atom("b")])


def test_empty_plan_accepts_at_once():
    for trace in ([S("a")], [S("a"), S("a")]):
        plan = plan_formula(trace, invariant="none")
        automaton = plan_automaton(plan)
        assert plan.formula == TRUE and plan.checkpoints == ()
        assert automaton.initial in automaton.accepting and len(automaton.states) == 1
        assert automaton.accepts([]) and holds(plan.formula, [])


def test_bad_plan_inputs():
    with pytest.raises(InputError, match="initial state"):
        plan_formula([])
    with pytest.raises(InputError, match="actions"):
        plan_formula([S(), S("a")], [])
    with pytest.raises(InputError, match="invariant must be"):
        plan_formula([S(), S("a")], invariant="all")


@pytest.mark.parametrize(("length", "invariant"), [(1, P[3]), (1, TRUE), (2, TRUE), (3, TRUE)])
def test_chain_agrees_with_flloat_automaton(length, invariant):
    """flloat (test-only, exponential) builds the same language for short plans."""
    ltlf = pytest.importorskip("flloat.parser.ltlf")
    checkpoints = [P[i % 2] for i in range(length)]
    formula = chain_formula(checkpoints, invariant)
    theirs = ltlf.LTLfParser()(to_str(formula)).to_automaton()
    ours = chain_automaton(checkpoints, invariant)
    atoms = [P[0], P[1], P[3]]
    for trace in all_traces(atoms, max_len=3):
        if not trace:
            continue  # flloat's automata disagree on the empty word convention
        word = [{a.atom.name: a in letter for a in atoms} for letter in trace]
        assert theirs.accepts(word) == ours.accepts(trace)


POOL = [Atom("at", (o, p)) for o in ("can", "box") for p in ("table", "drop")] + [Atom("lit")]


@st.composite
def plan_traces(draw):
    """Random symbolic traces: each step flips some atoms and may change a fluent."""
    keep = Atom("on", ("table", "floor"))
    facts = set(draw(st.sets(st.sampled_from(POOL))))
    level = draw(st.integers(0, 3))
    states = [State(frozenset(facts | {keep}), FluentMap({Atom("level"): level}))]
    for _ in range(draw(st.integers(0, 5))):
        facts ^= set(draw(st.sets(st.sampled_from(POOL), max_size=2)))
        level += draw(st.integers(-1, 1))
        states.append(State(frozenset(facts | {keep}), FluentMap({Atom("level"): level})))
    return states


@settings(max_examples=60, deadline=None)
@given(plan_traces(), st.sampled_from(["bound", "equal"]), st.booleans(), st.data())
def test_a_plan_trace_satisfies_its_own_formula(trace, numeric, deletes, data):
    plan = plan_formula(trace, numeric=numeric, deletes=deletes)
    automaton = plan_automaton(plan)
    executed = trace[1:]
    assert holds(plan.formula, executed)
    assert automaton.accepts(executed)
    assert automaton.run(executed)[-1] == len(plan.checkpoints)
    # the automaton agrees with the semantics on real states, comparisons included
    shuffled = data.draw(st.permutations(executed))
    dropped = executed[: data.draw(st.integers(0, len(executed)))]
    stutter = [s for s in executed for _ in range(2)]
    for other in (shuffled, dropped, stutter, list(reversed(executed))):
        assert automaton.accepts(other) == holds(plan.formula, other)
