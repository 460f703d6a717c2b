"""Objects shared by every training problem become domain constants of learned preconditions."""

from __future__ import annotations

import itertools
import random

from hypothesis import given, settings
from hypothesis import strategies as st

from cdi_plan.domain import Operator
from cdi_plan.io.pddl_write import domain_to_text
from cdi_plan.learn import LearnerConfig, OperatorLearner
from cdi_plan.model import Atom, State, Transition, parse_atom, parse_lifted_atom

from .random_strips import reproduced


def S(*atoms: str) -> State:
    return State(frozenset(parse_atom(a) for a in atoms))


def A(text: str) -> Atom:
    return parse_lifted_atom(text)


TYPES = {"kitchen": "place", "table1": "place", "table2": "place"}


def _put(tray: str, sandwich: str, where: str, episode: str, extra: tuple[str, ...] = ()):
    """``put_on_tray`` seen at ``where`` (the hidden model needs ``(at ?t kitchen)``)."""
    before = S(f"(at {tray} {where})", f"(at_kitchen_sandwich {sandwich})", *extra)
    after = S(f"(at {tray} {where})", f"(ontray {sandwich} {tray})", *extra)
    return Transition(before, after, Atom("put_on_tray", (sandwich, tray)), episode=episode)


def _learner(data, objects_by_episode, **config) -> OperatorLearner:
    learner = OperatorLearner(LearnerConfig(**config))
    for t in data:
        learner.declare_objects(objects_by_episode[t.episode])
        learner.add(t)
    return learner


PROBLEMS = {
    "0": {**TYPES, "t1": "tray", "s1": "sandwich"},
    "1": {**TYPES, "t2": "tray", "t3": "tray", "s2": "sandwich", "s3": "sandwich"},
}
DATA = [
    _put("t1", "s1", "kitchen", "0", ("(waiting c1 table1)",)),
    _put("t2", "s2", "kitchen", "1", ("(waiting c1 table1)", "(at t3 table2)")),
    _put("t3", "s3", "kitchen", "1", ("(waiting c1 table1)", "(at t2 table1)")),
]


def test_a_fact_about_an_object_of_every_problem_is_a_precondition_over_a_constant() -> None:
    domain = _learner(DATA, PROBLEMS).domain()
    (op,) = domain.operators
    assert op.precondition == {A("(at ?tray kitchen)"), A("(at_kitchen_sandwich ?sandwich)")}
    assert ("kitchen", "place") in domain.constants
    constants = domain_to_text(domain).split("(:constants", 1)[1].split(")", 1)[0]
    assert "kitchen" in constants.split("- place")[0]


def test_every_object_of_every_problem_is_declared_a_constant() -> None:
    # a problem written for the true domain may use one without declaring it (table1 here,
    # which no learned precondition names); objects of one problem only are not constants
    domain = _learner(DATA, PROBLEMS).domain()
    names = dict(domain.constants)
    assert names["table1"] == "place" and names["table2"] == "place"
    assert "t1" not in names and "t2" not in names
    single = _learner(DATA[1:], PROBLEMS).domain()  # one problem: no shared objects to declare
    assert dict(single.constants) == {"kitchen": "place"}


def test_constants_can_be_turned_off() -> None:
    domain = _learner(DATA, PROBLEMS, constants=False).domain()
    (op,) = domain.operators
    assert op.precondition == {A("(at_kitchen_sandwich ?sandwich)")}
    assert domain.constants == ()


def test_an_object_missing_from_one_problem_is_no_constant() -> None:
    problems = {"0": {"t1": "tray", "s1": "sandwich", "hall": "place"}, "1": PROBLEMS["1"]}
    data = [
        _put("t1", "s1", "hall", "0"),
        _put("t2", "s2", "kitchen", "1"),
        _put("t3", "s3", "kitchen", "1"),
    ]
    (op,) = _learner(data, problems).domain().operators
    assert op.precondition == {A("(at_kitchen_sandwich ?sandwich)")}


def test_an_atom_over_shared_objects_only_is_no_precondition() -> None:
    # (waiting c1 table1) holds in every state of both problems: no information
    (op,) = _learner(DATA, PROBLEMS).domain().operators
    assert not any(a.name == "waiting" for a in op.precondition)


def test_a_shared_object_bound_to_a_parameter_is_not_a_constant_of_that_operator() -> None:
    def move(tray: str, a: str, b: str, episode: str) -> Transition:
        return Transition(
            S(f"(at {tray} {a})", "(at t9 kitchen)"),
            S(f"(at {tray} {b})", "(at t9 kitchen)"),
            Atom("move_tray", (tray, a, b)),
            episode=episode,
        )

    problems = {
        "0": {**TYPES, "t1": "tray", "t9": "tray"},
        "1": {**TYPES, "t2": "tray", "t9": "tray"},
    }
    data = [move("t1", "kitchen", "table1", "0"), move("t2", "table2", "kitchen", "1")]
    (op,) = _learner(data, problems).domain().operators
    # t9 sits in the kitchen throughout, but kitchen is one of move_tray's places
    assert op.precondition == {A("(at ?tray ?place1)")}


def test_an_object_seen_late_in_a_problem_becomes_a_candidate_again() -> None:
    noise = Transition(S("(at t2 hall)"), S("(at t2 hall)", "(lit t2)"), Atom("light", ("t2",)))
    late = Transition(
        S("(at t2 kitchen)"), S("(at t2 kitchen)", "(lit t2)"), Atom("light", ("t2",))
    )
    data = [
        Transition(noise.state, noise.next_state, noise.action, episode="0"),
        _put("t3", "s3", "kitchen", "1"),  # kitchen is not shared at this point
        _put("t4", "s4", "kitchen", "1"),
        Transition(late.state, late.next_state, late.action, episode="0"),  # now it is
    ]
    domain = _learner(data, {key: {} for key in "01"}).domain()
    put = domain.operator("put_on_tray")
    assert A("(at ?o2 kitchen)") in put.precondition  # recomputed over both observations
    assert _sound(put, [t for t in data if t.action and t.action.name == "put_on_tray"])


def _sound(op: Operator, data: list[Transition]) -> bool:
    return all(
        t.action is not None
        and op.applicable(t.state, t.action.args)
        and op.apply(t.state, t.action.args) == t.next_state
        for t in data
    )


# -- the law: whatever the constants, the learned model reproduces every training transition


HIDDEN_CONSTANT = "k"


def _hidden(rng: random.Random, name: str) -> Operator:
    """A random operator over ``?0, ?1`` whose preconditions may name the constant ``k``."""
    terms = ["?0", "?1", HIDDEN_CONSTANT]

    def atoms(p: float, with_constant: bool) -> set[Atom]:
        pool = terms if with_constant else terms[:2]
        out = {Atom("p", (t,)) for t in pool if rng.random() < p}
        out |= {
            Atom("q", (a, b))
            for a, b in itertools.product(pool, repeat=2)
            if a != b and rng.random() < p
        }
        return {a for a in out if any(t.startswith("?") for t in a.args)}

    add = atoms(0.3, False)
    return Operator(
        name,
        (("?0", "object"), ("?1", "object")),
        frozenset(atoms(0.3, True)),
        frozenset(),
        frozenset(add),
        frozenset(atoms(0.3, False) - add),
    )


def _walks(seed: int) -> tuple[list[Transition], dict[str, dict[str, str]]]:
    rng = random.Random(seed)
    ops = [_hidden(rng, f"a{i}") for i in range(3)]
    data: list[Transition] = []
    problems: dict[str, dict[str, str]] = {}
    for episode in range(4):
        objects = [HIDDEN_CONSTANT, *(f"o{episode}{i}" for i in range(rng.randint(2, 3)))]
        problems[str(episode)] = dict.fromkeys(objects, "object")
        ground = [Atom("p", (o,)) for o in objects]
        ground += [Atom("q", (a, b)) for a, b in itertools.permutations(objects, 2)]
        state = State(frozenset(a for a in ground if rng.random() < 0.6))
        for _ in range(25):
            movable = [o for o in objects if o != HIDDEN_CONSTANT]
            options = [
                (op, args)
                for op in ops
                for args in itertools.permutations(movable, 2)
                if op.applicable(state, args)
            ]
            if not options:
                break
            op, args = rng.choice(options)
            nxt = op.apply(state, args)
            data.append(Transition(state, nxt, Atom(op.name, args), episode=str(episode)))
            state = nxt
    return data, problems


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 10_000), st.sampled_from(["labelled", "effects"]))
def test_the_learned_model_with_constants_reproduces_its_training_data(
    seed: int, mode: str
) -> None:
    data, problems = _walks(seed)
    learner = _learner(data, problems, mode=mode)
    ops = learner.domain().operators
    for t in data:
        assert t.action is not None
        if mode == "labelled":
            op = learner.domain().operator(t.action.name)
            assert op.applicable(t.state, t.action.args), (op, t)
            assert op.apply(t.state, t.action.args) == t.next_state
        else:
            assert not (t.added or t.deleted) or reproduced(ops, t), t


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 10_000))
def test_a_constant_precondition_of_the_hidden_model_is_recovered(seed: int) -> None:
    data, problems = _walks(seed)
    rng = random.Random(seed)  # the operators _walks drew first
    hidden = {f"a{i}": _hidden(rng, f"a{i}") for i in range(3)}
    for op in _learner(data, problems).domain().operators:
        seen = [
            {t.action.args[i] for t in data if t.action and t.action.name == op.name}
            for i in range(2)
        ]
        varied = {f"?{i}" for i in range(2) if len(seen[i]) > 1}  # one object: no evidence
        truth = {
            a
            for a in hidden[op.name].precondition
            if HIDDEN_CONSTANT in a.args and {t for t in a.args if t != HIDDEN_CONSTANT} <= varied
        }
        assert truth <= {_positional(a, op) for a in op.precondition}, (op, truth)


def _positional(atom: Atom, op: Operator) -> Atom:
    index = {v: f"?{i}" for i, v in enumerate(op.variables)}
    return Atom(atom.name, tuple(index.get(t, t) for t in atom.args))
