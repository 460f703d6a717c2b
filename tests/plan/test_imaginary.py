from __future__ import annotations

from dataclasses import replace
from fractions import Fraction
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cdi_plan.domain import Domain, Operator, Signature
from cdi_plan.exceptions import InputError, LearningError
from cdi_plan.imagine.domain import ImaginaryConfig, ImaginaryDomain
from cdi_plan.imagine.pruning import dominates, equivalent, prune
from cdi_plan.io.pddl_names import NameMap
from cdi_plan.io.pddl_read import parse_domain_text, read_domain, read_problem
from cdi_plan.learn import LearnerConfig, OperatorLearner
from cdi_plan.model import Atom, State, Transition
from cdi_plan.planning.planner import plan
from tests.plan.planning_strategies import operators

ROOT = Path(__file__).resolve().parents[2]
KITCHEN, LAB, HALL = (Atom("robot-at", (r,)) for r in ("kitchen", "lab", "hall"))


def rooms() -> tuple[Domain, object]:
    domain = read_domain(ROOT / "domains" / "rooms.pddl")
    return domain, read_problem(ROOT / "problems" / "rooms-open.pddl", domain)


def state(*atoms: Atom) -> State:
    return State(frozenset(atoms))


def a(name: str, *args: str) -> Atom:
    return Atom(name, args)


def crawl(src: Atom, dst: Atom, extra: frozenset[Atom] = frozenset()) -> Transition:
    """A novel way between two rooms (no door involved), 7 low-level steps."""
    before = state(src, a("handempty"), *extra)
    return Transition(before, state(dst, a("handempty"), *extra), None, 7)


# -- pruning ------------------------------------------------------------------------------------


def op(name: str, pre: set[Atom], cost: int | None = None, params: int = 1) -> Operator:
    names = ("?x", "?y")[:params]
    return Operator(
        name,
        tuple((v, "room") for v in names),
        frozenset(pre),
        add=frozenset({a("at", names[-1])}),
        delete=frozenset({a("was", names[0])}),
        cost=cost,
    )


def test_dominance_needs_equal_effects_fewer_preconditions_and_no_higher_cost() -> None:
    weak = op("weak", {a("p", "?x")}, 2)
    strong = op("strong", {a("p", "?x"), a("q", "?x")}, 3)
    assert dominates(weak, strong) and not dominates(strong, weak)
    assert not dominates(weak.with_cost(4), strong)
    assert dominates(weak.with_cost(3), strong)
    other_effect = Operator("o", weak.parameters, weak.precondition, add=frozenset({a("b", "?x")}))
    assert not dominates(weak, other_effect)
    excluded = weak.exclude(("hall",))
    assert not dominates(excluded, strong)  # it is not applicable everywhere strong is
    assert dominates(excluded, strong.exclude(("hall",)))


def test_dominance_is_up_to_parameter_renaming() -> None:
    x = Operator(
        "x",
        (("?a", "room"), ("?b", "room")),
        frozenset({a("link", "?a", "?b")}),
        add=frozenset({a("at", "?b")}),
        delete=frozenset({a("at", "?a")}),
    )
    y = Operator(
        "y",
        (("?to", "room"), ("?from", "room")),
        frozenset({a("link", "?from", "?to"), a("lit", "?to")}),
        add=frozenset({a("at", "?to")}),
        delete=frozenset({a("at", "?from")}),
    )
    assert dominates(x, y) and not dominates(y, x)
    swapped = Operator(
        "z", y.parameters, frozenset({a("link", "?to", "?from")}), add=y.add, delete=y.delete
    )
    assert not dominates(swapped, y)  # the renaming must respect the effects
    assert equivalent(
        x,
        Operator(
            "w", y.parameters, frozenset({a("link", "?from", "?to")}), add=y.add, delete=y.delete
        ),
    )


def test_prune_keeps_the_cheapest_weakest_and_known_first_on_ties() -> None:
    known = op("known", {a("p", "?x")}, 2)
    twin = op("twin", {a("p", "?x")}, 2)
    dominated = op("dominated", {a("p", "?x"), a("q", "?x")}, 5)
    cheaper = op("cheaper", {a("p", "?x"), a("q", "?x")}, 1)
    kept = prune([known, twin, dominated, cheaper], keep_first=1)
    assert [o.name for o in kept] == ["known", "cheaper"]
    assert [o.name for o in prune([twin, known], keep_first=0)] == ["twin"]
    weaker_later = op("weaker", set(), 2)
    assert [o.name for o in prune([known, weaker_later])] == ["weaker"]


@settings(max_examples=80, deadline=None)
@given(st.lists(operators("op", True), min_size=1, max_size=6))
def test_prune_drops_only_dominated_operators_and_keeps_a_dominator(ops: list[Operator]) -> None:
    ops = [_rename(o, i) for i, o in enumerate(ops)]
    kept = prune(ops)
    assert kept and set(kept) <= set(ops)
    for o in ops:
        if o not in kept:
            assert any(dominates(k, o) for k in kept)
    for i, x in enumerate(kept):
        for y in kept[i + 1 :]:
            assert not dominates(x, y) and not dominates(y, x)


def _rename(o: Operator, i: int) -> Operator:
    return replace(o, name=f"op{i}")


# -- the imaginary domain -----------------------------------------------------------------------


def test_without_data_it_is_the_known_domain() -> None:
    domain, _ = rooms()
    im = ImaginaryDomain(domain)
    assert im.domain() == domain and im.version == 0
    assert parse_domain_text(im.to_text()) == domain


def test_a_failure_constrains_the_known_operator() -> None:
    domain, problem = rooms()
    im = ImaginaryDomain(domain, object_types=problem.object_types())  # type: ignore[attr-defined]
    im.observe(
        Transition(
            state(KITCHEN), state(KITCHEN), a("move", "d2", "kitchen", "lab"), 9, success=False
        )
    )
    move = im.domain().operator("move")
    assert move.excluded == {("d2", "kitchen", "lab")}
    assert {("d2", "door"), ("kitchen", "room"), ("lab", "room")} <= set(im.domain().constants)
    assert im.version == 1 and im.failures == (a("move", "d2", "kitchen", "lab"),)
    im.fail(a("move", "d2", "kitchen", "lab"))
    assert im.version == 1  # the same failure twice changes nothing
    with pytest.raises(LearningError):
        im.fail(a("teleport", "lab"))
    with pytest.raises(InputError, match="needs the action"):
        im.observe(Transition(state(), state(), None, success=False))


def test_learned_operators_join_and_a_lifted_failure_is_not_re_enabled() -> None:
    domain, problem = rooms()
    im = ImaginaryDomain(domain, object_types=problem.object_types())  # type: ignore[attr-defined]
    im.fail(a("move", "d2", "kitchen", "lab"))
    im.observe(crawl(HALL, KITCHEN))
    learned = [o for o in im.domain().operators if o.name not in im.known_names]
    assert len(learned) == 1 and learned[0].cost == 7
    # its effects are those the failed move(d2 kitchen lab) should have had: excluded too
    assert learned[0].excluded == {("lab", "kitchen")}
    im.observe(crawl(KITCHEN, LAB))  # some transition achieved them: the exclusion goes
    learned = [o for o in im.domain().operators if o.name not in im.known_names]
    assert learned[0].excluded == frozenset()
    assert im.domain().operator("move").excluded == {("d2", "kitchen", "lab")}


def test_learned_names_are_stable_as_learning_goes_on() -> None:
    domain, problem = rooms()
    im = ImaginaryDomain(domain, object_types=problem.object_types())  # type: ignore[attr-defined]
    im.observe(crawl(HALL, KITCHEN))
    first = {o.name: o.effect_key for o in im.domain().operators if o.name not in im.known_names}
    holding = Transition(state(HALL, a("handempty")), state(HALL, a("holding", "k1")), None, 2)
    im.observe(holding)
    im.observe(crawl(KITCHEN, LAB, frozenset({a("open", "d1")})))
    later = {o.name: o for o in im.domain().operators if o.name not in im.known_names}
    for name in first:
        assert name in later
    assert len(later) == 2


def _learned_like(domain: Domain, transitions: list[Transition]) -> Operator:
    learner = OperatorLearner(LearnerConfig(mode="effects"))
    learner.declare_objects({"hall": "room", "kitchen": "room", "lab": "room"})
    learner.add_all(transitions)
    (only,) = learner.domain().operators
    return only


def test_a_learned_twin_of_a_known_operator_is_merged_keeping_the_lowest_cost() -> None:
    base, _ = rooms()
    data = [crawl(HALL, KITCHEN), crawl(KITCHEN, LAB)]
    twin = _learned_like(base, data)
    known = base.with_operators((*base.operators, twin.with_cost(9)))
    objects = {"hall": "room", "kitchen": "room", "lab": "room"}
    im = ImaginaryDomain(known, object_types=objects)
    im.observe_all(data)
    names = [o.name for o in im.domain().operators]
    assert names == sorted(o.name for o in known.operators)  # merged: nothing new
    assert im.domain().operator(twin.name).cost == 7
    im.scale([twin.name], Fraction(21, 20))  # the θ rule acts on the merged operator's name
    assert im.domain().operator(twin.name).cost == Fraction(147, 20)


def test_pruning_drops_a_known_operator_a_learned_one_dominates() -> None:
    base, _ = rooms()
    data = [crawl(HALL, KITCHEN), crawl(KITCHEN, LAB)]
    learned = _learned_like(base, data)
    stricter = replace(
        learned,
        name="walk",
        negative_precondition=learned.negative_precondition | {a("open", "d1")},
        cost=8,
    )
    known = base.with_operators((*base.operators, stricter))
    objects = {"hall": "room", "kitchen": "room", "lab": "room", "d1": "door"}
    known = Domain(
        known.name,
        known.types,
        known.predicates,
        known.functions,
        (("d1", "door"),),
        known.operators,
    )
    plain = LearnerConfig(mode="effects")  # no negative preconditions: it dominates ``walk``
    pruned = ImaginaryDomain(known, ImaginaryConfig(learner=plain), object_types=objects)
    pruned.observe_all(data)
    kept = ImaginaryDomain(known, ImaginaryConfig(learner=plain, prune=False), object_types=objects)
    kept.observe_all(data)
    assert "walk" not in [o.name for o in pruned.domain().operators]
    assert "walk" in [o.name for o in kept.domain().operators]
    assert len(kept.domain().operators) == len(pruned.domain().operators) + 1


def test_scale_applies_to_names_seen_later_and_text_round_trips() -> None:
    domain, problem = rooms()
    im = ImaginaryDomain(domain, object_types=problem.object_types())  # type: ignore[attr-defined]
    im.scale(["move", "robot-at-not-robot-at"], Fraction(1, 2))
    assert im.domain().operator("move").cost == 2
    im.observe(crawl(HALL, KITCHEN))
    assert im.domain().operator("robot-at-not-robot-at").cost == Fraction(7, 2)
    with pytest.raises(ValueError):
        im.scale(["move"], 0)
    assert parse_domain_text(im.to_text()) == im.domain()


def test_write_gives_readable_pddl(tmp_path: Path) -> None:
    domain, problem = rooms()
    im = ImaginaryDomain(domain, object_types=problem.object_types())  # type: ignore[attr-defined]
    im.fail(a("move", "d2", "kitchen", "lab"))
    im.observe(crawl(HALL, KITCHEN))
    im.write(tmp_path / "im.pddl")
    assert read_domain(tmp_path / "im.pddl") == im.domain()


def test_an_arity_that_contradicts_the_known_domain_is_rejected() -> None:
    domain, _ = rooms()
    im = ImaginaryDomain(domain)
    with pytest.raises(InputError, match="takes 1"):
        im.observe(Transition(state(a("robot-at", "r", "x")), state(), None))


def test_unchanged_transitions_do_not_invalidate() -> None:
    domain, _ = rooms()
    im = ImaginaryDomain(domain)
    im.observe(Transition(state(HALL), state(HALL), None))
    assert im.version == 0


@pytest.mark.java
def test_planning_in_the_imaginary_domain_avoids_the_failure_then_uses_the_new_way() -> None:
    domain, problem = rooms()
    im = ImaginaryDomain(domain, object_types=problem.object_types())  # type: ignore[attr-defined]
    im.fail(a("move", "d2", "kitchen", "lab"))
    assert plan(im.domain(), problem).status.value == "unsolvable"  # type: ignore[arg-type]
    im.observe(crawl(KITCHEN, LAB))
    result = plan(im.domain(), problem, engine="enhsp-opt")  # type: ignore[arg-type]
    assert result.found, result.message
    names = [s.name for s in result.steps]
    assert "robot-at-not-robot-at" in names
    assert a("move", "d2", "kitchen", "lab") not in result.steps
    assert Signature("robot-at", ("room",)) in im.domain().predicates


def test_success_before_the_failure_does_not_lift_the_carried_exclusion() -> None:
    domain, problem = rooms()
    im = ImaginaryDomain(domain, object_types=problem.object_types())  # type: ignore[attr-defined]
    im.observe(crawl(KITCHEN, LAB))  # worked once, then the novelty struck
    im.fail(a("move", "d2", "kitchen", "lab"))
    (learned,) = [o for o in im.domain().operators if o.name not in im.known_names]
    assert learned.excluded == {("lab", "kitchen")}
    im.observe(crawl(KITCHEN, LAB))  # and works again afterwards
    (learned,) = [o for o in im.domain().operators if o.name not in im.known_names]
    assert learned.excluded == frozenset()


def test_a_failed_learned_operator_is_excluded_until_its_effects_happen() -> None:
    domain, problem = rooms()
    im = ImaginaryDomain(domain, object_types=problem.object_types())  # type: ignore[attr-defined]
    im.observe(crawl(HALL, KITCHEN))
    (name,) = [o.name for o in im.domain().operators if o.name not in im.known_names]
    im.fail(a(name, "lab", "kitchen"))
    assert im.domain().operator(name).excluded == {("lab", "kitchen")}
    im.observe(crawl(KITCHEN, LAB))
    assert im.domain().operator(name).excluded == frozenset()
    with pytest.raises(LearningError, match="no operator 'fly'"):
        im.fail(a("fly", "lab"))


def _explains(domain: Domain, t: Transition) -> Fraction | None:
    """Return the lowest cost at which some grounding of ``domain`` turns ``t.state`` into
    ``t.next_state``, or ``None``."""
    import itertools

    from tests.plan.random_strips import OBJECTS

    best: Fraction | None = None
    for o in domain.operators:
        for args in itertools.product(OBJECTS, repeat=len(o.parameters)):
            if o.applicable(t.state, args) and o.apply(t.state, args) == t.next_state:
                cost = Fraction(1 if o.cost is None else o.cost)
                best = cost if best is None or cost < best else best
    return best


@settings(max_examples=25, deadline=None)
@given(st.integers(min_value=0, max_value=10_000))
def test_pruning_keeps_every_explained_transition_at_no_higher_cost(seed: int) -> None:
    import random

    from tests.plan.random_strips import PREDICATES, random_operator, random_walk

    walk = [replace(t, action=None) for t in random_walk(seed, steps=30)]
    rng = random.Random(seed)  # the walk's hidden operators, known here at a fixed cost
    hidden = [random_operator(rng, f"a{i}").with_cost(5) for i in range(3)]
    known = Domain(
        "walk",
        predicates=tuple(Signature(p, ("object",) * k) for p, k in PREDICATES.items()),
        operators=tuple(hidden),
    )
    full = ImaginaryDomain(known, ImaginaryConfig(prune=False))
    pruned = ImaginaryDomain(known)
    full.observe_all(walk)
    pruned.observe_all(walk)
    assert len(pruned.domain().operators) <= len(full.domain().operators)
    names = NameMap()  # printed names are sanitised (?0 -> ?n0) and unique across kinds
    parsed = parse_domain_text(pruned.to_text(names))
    assert sorted(o.name for o in parsed.operators) == sorted(
        names("action", o.name) for o in pruned.domain().operators
    )
    for t in walk:
        before = _explains(full.domain(), t)
        if before is not None:
            after = _explains(pruned.domain(), t)
            assert after is not None and after <= before
