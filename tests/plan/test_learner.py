from __future__ import annotations

from fractions import Fraction

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cdi_plan.domain import Operator
from cdi_plan.exceptions import InputError, LearningError
from cdi_plan.learn import LearnerConfig, OperatorLearner, constrain
from cdi_plan.model import Atom, State, Transition, parse_atom, parse_lifted_atom

from .random_strips import random_walk, reproduced


def S(*atoms: str) -> State:
    return State(frozenset(parse_atom(a) for a in atoms))


def A(text: str) -> Atom:
    return parse_lifted_atom(text)


def learn(transitions, **config) -> OperatorLearner:
    learner = OperatorLearner(LearnerConfig(**config))
    learner.add_all(transitions)
    return learner


def predicts(op: Operator, t: Transition) -> bool:
    assert t.action is not None
    return (
        op.applicable(t.state, t.action.args) and op.apply(t.state, t.action.args) == t.next_state
    )


PICK = [
    Transition(
        S("(ontable a)", "(clear a)", "(handempty)", "(ontable b)", "(clear b)"),
        S("(holding a)", "(ontable b)", "(clear b)"),
        A("(pick-up a)"),
        cost=5,
    ),
    Transition(
        S("(ontable b)", "(clear b)", "(handempty)", "(on a c)", "(clear a)"),
        S("(holding b)", "(on a c)", "(clear a)"),
        A("(pick-up b)"),
        cost=3,
    ),
]


def test_labelled_preconditions_are_the_intersection_and_effects_the_changes() -> None:
    learner = learn(PICK)
    learner.declare_objects({"a": "block", "b": "block", "c": "block"})
    (op,) = learner.domain().operators
    assert op.name == "pick-up"
    assert op.parameters == (("?block", "block"),)
    assert op.precondition == {A("(clear ?block)"), A("(ontable ?block)"), A("(handempty)")}
    assert op.add == {A("(holding ?block)")}
    assert op.delete == {A("(clear ?block)"), A("(ontable ?block)"), A("(handempty)")}
    assert op.cost == 3


def test_object_filling_two_parameters_keeps_only_consistent_liftings() -> None:
    data = [
        Transition(S("(p a)"), S("(p a)", "(q a a)"), A("(go a a)")),
        Transition(S("(p a)"), S("(p a)", "(q a b)"), A("(go a b)")),
    ]
    (op,) = learn(data).domain().operators
    assert op.precondition == {A("(p ?o1)")}
    assert op.add == {A("(q ?o1 ?o2)")}
    assert all(predicts(op, t) for t in data)


def test_ambiguous_lifting_of_a_repeated_object_is_kept_while_consistent() -> None:
    data = [Transition(S("(p a)"), S("(p a)", "(q a)"), A("(go a a)"))]
    (op,) = learn(data).domain().operators
    assert op.add == {A("(q ?o1)"), A("(q ?o2)")}  # both ground to (q a): sound on the data
    assert predicts(op, data[0])


def test_a_delete_seen_only_through_a_repeated_object_is_not_predicted() -> None:
    # (go b b) deletes (p b): (p ?o1) or (p ?o2); (go a c) shows it is (p ?o1)
    data = [
        Transition(S("(p a)", "(r c)"), S("(r c)"), A("(go a c)")),
        Transition(S("(p b)", "(r b)"), S("(r b)"), A("(go b b)")),
    ]
    (op,) = learn(data).domain().operators
    assert op.delete == {A("(p ?o1)")}
    assert all(predicts(op, t) for t in data)
    # seen only with the repeated object, one of the two liftings is kept
    (op,) = learn(data[1:]).domain().operators
    assert len(op.delete) == 1
    assert predicts(op, data[1])


def test_non_argument_objects_in_effects_become_constants() -> None:
    data = [
        Transition(
            S("(at_gripper gripper pick)"), S("(at_gripper gripper drop)"), A("(reach drop)")
        ),
        Transition(
            S("(at_gripper gripper drop)"), S("(at_gripper gripper pick)"), A("(reach pick)")
        ),
    ]
    learner = learn(data)
    learner.declare_objects({"gripper": "robot", "pick": "location", "drop": "location"})
    domain = learner.domain()
    (op,) = domain.operators
    assert op.add == {A("(at_gripper gripper ?location)")}
    assert op.precondition == set()
    assert ("gripper", "robot") in domain.constants


def test_nullary_atoms_and_static_facts() -> None:
    data = [
        Transition(
            S("(light_on)", "(road a b)", "(at a)"),
            S("(light_on)", "(road a b)", "(at b)"),
            A("(drive a b)"),
        ),
        Transition(
            S("(light_on)", "(road b a)", "(road a b)", "(at b)"),
            S("(light_on)", "(road b a)", "(road a b)", "(at a)"),
            A("(drive b a)"),
        ),
    ]
    (op,) = learn(data).domain().operators
    assert op.precondition == {A("(light_on)"), A("(road ?o1 ?o2)"), A("(at ?o1)")}


def test_negative_preconditions_only_when_asked() -> None:
    data = [
        Transition(S("(p a)"), S("(p a)", "(q a)"), A("(go a)")),
        Transition(S("(p b)", "(r a)"), S("(p b)", "(q b)", "(r a)"), A("(go b)")),
    ]
    assert learn(data).domain().operators[0].negative_precondition == set()
    neg = learn(data, negative_preconditions=True).domain().operators[0].negative_precondition
    assert neg == {A("(q ?o)"), A("(r ?o)")}


def test_negative_candidates_include_predicates_seen_later() -> None:
    data = [
        Transition(S("(p a)"), S("(p a)", "(q a)"), A("(go a)")),
        Transition(S("(p b)"), S("(z b)"), A("(other b)")),
    ]
    op = learn(data, negative_preconditions=True).domain().operator("go")
    assert A("(z ?o)") in op.negative_precondition


DOOR_WORLD = [
    Transition(S("(at r a)", "(light)"), S("(at r b)", "(light)")),
    Transition(S("(at r b)", "(light)"), S("(at r c)", "(light)")),
    Transition(S("(at r c)", "(locked d)"), S("(at r c)")),
]
DOOR_OBJECTS = {"r": "robot", "a": "room", "b": "room", "c": "room", "d": "door"}


def _door_learner(**config: object) -> OperatorLearner:
    learner = OperatorLearner(LearnerConfig(mode="effects", negative_preconditions=True, **config))
    learner.declare_objects(DOOR_OBJECTS)
    learner.add_all(DOOR_WORLD)
    return learner


def test_negative_preconditions_may_name_declared_objects() -> None:
    (move,) = (o for o in _door_learner(precondition_objects=True).domain().operators if o.add)
    assert A("(locked d)") in move.negative_precondition  # never seen with the door locked
    assert A("(light)") in move.precondition
    # rooms bound to the parameters are not constants: the parameters stand for them
    assert not any(o in ("a", "b", "c") for x in move.negative_precondition for o in x.args)
    # positive preconditions stay over the parameters
    assert all(o.startswith("?") for x in move.precondition for o in x.args)
    (plain,) = (o for o in _door_learner().domain().operators if o.add)
    assert A("(locked d)") not in plain.negative_precondition


def test_declaring_objects_late_recomputes() -> None:
    early = _door_learner(precondition_objects=True)
    late = OperatorLearner(
        LearnerConfig(mode="effects", negative_preconditions=True, precondition_objects=True)
    )
    late.add_all(DOOR_WORLD)
    late.declare_objects(DOOR_OBJECTS)
    assert late.domain() == early.domain()


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 10_000))
def test_negative_preconditions_over_objects_are_sound_on_their_data(seed: int) -> None:
    data = [Transition(t.state, t.next_state) for t in random_walk(seed)]
    learner = OperatorLearner(
        LearnerConfig(mode="effects", negative_preconditions=True, precondition_objects=True)
    )
    learner.declare_objects({o: "object" for t in data for o in t.state.objects()})
    learner.add_all(data)
    assert_reproduces(learner, data)


def test_effects_mode_merges_identical_effects_and_keeps_lowest_cost() -> None:
    learner = learn([Transition(t.state, t.next_state, None, t.cost) for t in PICK], mode="effects")
    (op,) = learner.domain().operators
    assert op.name == "holding-not-clear-handempty-ontable"
    assert op.cost == 3
    assert op.precondition == {A("(clear ?o)"), A("(ontable ?o)"), A("(handempty)")}
    assert learner.report().operators[0].support == 2


def test_effects_mode_ignores_unchanged_transitions() -> None:
    learner = learn([Transition(S("(p a)"), S("(p a)"))], mode="effects")
    assert learner.domain().operators == () and learner.report().unchanged == 1


def test_labelled_mode_needs_actions() -> None:
    with pytest.raises(InputError, match="'action' is missing"):
        learn([Transition(S("(p a)"), S("(q a)"))], mode="labelled")


def test_failure_excludes_the_grounding_until_it_succeeds() -> None:
    ok = Transition(S("(at_gripper pick)"), S("(at_gripper table)"), A("(reach table)"))
    ok2 = Transition(S("(at_gripper pick)"), S("(at_gripper bin)"), A("(reach bin)"))
    failed = Transition(
        S("(at_gripper pick)"), S("(at_gripper pick)"), A("(reach table)"), success=False
    )
    learner = learn([ok2, failed])
    domain = learner.domain()
    (op,) = domain.operators
    assert op.excluded == {("table",)}
    assert ("table", "object") in domain.constants
    assert not op.applicable(ok.state, ("table",)) and op.applicable(ok.state, ("bin",))
    later = Transition(
        S("(at_gripper pick)", "(open door)"),
        S("(at_gripper table)", "(open door)"),
        A("(reach table)"),
    )
    learner.add(later)
    domain = learner.domain()
    grounded = domain.operator("reach_table")
    assert grounded.parameters == ()
    assert grounded.precondition == {A("(at_gripper pick)"), A("(open door)")}
    assert grounded.add == {A("(at_gripper table)")}
    assert domain.operator("reach").excluded == {("table",)}
    report = {o.name: o for o in learner.report().operators}
    assert report["reach_table"].source == "grounded"
    assert report["reach"].excluded == ("table",)


def test_a_failure_in_a_state_satisfying_the_grounded_operator_resets_it() -> None:
    failed = Transition(S("(at pick)"), S("(at pick)"), A("(reach table)"), success=False)
    later = Transition(
        S("(at pick)", "(open door)"), S("(at table)", "(open door)"), A("(reach table)")
    )
    learner = learn(
        [
            failed,
            later,
            Transition(
                S("(at pick)", "(open door)"),
                S("(at pick)", "(open door)"),
                A("(reach table)"),
                success=False,
            ),
        ]
    )
    assert [o.name for o in learner.domain().operators] == ["reach"]


def test_constrain_api() -> None:
    domain = learn([PICK[0]]).domain()
    constrained = constrain(domain, A("(pick-up a)"), {"a": "block"})
    assert constrained.operators[0].excluded == {("a",)}
    assert ("a", "block") in constrained.constants
    with pytest.raises(LearningError, match="no operator"):
        constrain(domain, A("(fly a)"))
    with pytest.raises(LearningError, match="takes 1"):
        constrain(domain, A("(pick-up a b)"))


def test_conflicting_object_types_are_rejected() -> None:
    learner = OperatorLearner()
    learner.declare_objects({"a": "block"})
    with pytest.raises(InputError, match="declared of type 'table' but earlier of type 'block'"):
        learner.declare_objects({"a": "table"})


def test_fractional_costs_keep_the_minimum_exactly() -> None:
    data = [
        Transition(t.state, t.next_state, t.action, Fraction(c, 10))
        for t, c in zip(PICK, (15, 7), strict=True)
    ]
    assert learn(data).domain().operators[0].cost == Fraction(7, 10)


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 10_000))
def test_learned_model_reproduces_its_training_data(seed: int) -> None:
    data = random_walk(seed)
    domain = learn(data).domain()
    for t in data:
        assert t.action is not None
        assert predicts(domain.operator(t.action.name), t), t


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 10_000))
def test_effects_mode_reproduces_its_training_data(seed: int) -> None:
    data = [Transition(t.state, t.next_state) for t in random_walk(seed)]
    learner = learn(data, mode="effects")
    assert_reproduces(learner, data)


def assert_reproduces(learner: OperatorLearner, data: list[Transition]) -> None:
    """Every transition that changes something is some learned grounding's exact effect."""
    ops = learner.domain().operators
    for t in data:
        if t.added or t.deleted:
            assert reproduced(ops, t), t


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 10_000), st.integers(1, 59))
def test_incremental_equals_batch(seed: int, cut: int) -> None:
    data = random_walk(seed)
    a = learn(data)
    b = OperatorLearner()
    b.add_all(data[:cut])
    b.domain()
    b.add_all(data[cut:])
    assert a.domain() == b.domain()


def test_grounded_operator_gets_the_atoms_that_held_only_where_it_failed() -> None:
    failed = Transition(
        S("(at pick)", "(locked door)"),
        S("(at pick)", "(locked door)"),
        A("(reach drop)"),
        success=False,
    )
    unlock = Transition(S("(at pick)", "(locked door)"), S("(at pick)"), A("(unlock door)"))
    ok = Transition(S("(at pick)"), S("(at drop)"), A("(reach drop)"))
    other = Transition(S("(at drop)"), S("(at pick)"), A("(reach pick)"))
    domain = learn([other, failed, unlock, ok]).domain()
    grounded = domain.operator("reach_drop")
    assert grounded.negative_precondition == {A("(locked door)")}
    assert grounded.precondition == {A("(at pick)")}
    assert domain.operator("reach").excluded == {("drop",)}


@settings(max_examples=15, deadline=None)
@given(st.integers(0, 10_000), st.sampled_from(["labelled", "effects"]))
def test_the_domain_asked_after_every_input_is_the_one_learned_from_scratch(
    seed: int, mode: str
) -> None:
    data = random_walk(seed, steps=25)
    if mode == "effects":
        data = [Transition(t.state, t.next_state, cost=t.cost) for t in data]
    objects = sorted({o for t in data for o in t.state.objects()})
    config = LearnerConfig(mode=mode, negative_preconditions=True, precondition_objects=True)
    learner = OperatorLearner(config)
    for i, t in enumerate(data, 1):
        learner.add(t)
        if i == 10:
            learner.declare_objects({o: "thing" for o in objects[::2]})
        fresh = OperatorLearner(config)  # the same inputs in the same order, asked once
        fresh.add_all(data[: min(i, 10)])
        if i >= 10:
            fresh.declare_objects({o: "thing" for o in objects[::2]})
            fresh.add_all(data[10:i])
        assert learner.domain() == fresh.domain()
