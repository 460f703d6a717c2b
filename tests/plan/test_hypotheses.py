"""Imagined repairs of a failed operator: candidates, operators, confirmation, planning."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pytest

from cdi_plan.imagine.domain import ImaginaryConfig, ImaginaryDomain
from cdi_plan.imagine.hypotheses import (
    candidate_literals,
    ground_atoms,
    hypothesis_operator,
    literal_name,
)
from cdi_plan.io.pddl_read import parse_domain_text, read_domain
from cdi_plan.model import State, Transition, parse_atom
from cdi_plan.problem import Goal, Problem

REPO = Path(__file__).resolve().parents[2]

TYPES = {
    "gripper": "arm", "can": "item", "pick_bin": "location", "drop_bin": "location",
    "door": "doorway", "lock": "zone", "switch": "zone",
}  # fmt: skip
FAILED = parse_atom("reach_drop(gripper,can,pick_bin,drop_bin)")


def facts(*atoms: str) -> State:
    return State(frozenset(parse_atom(a) for a in atoms))


S_F = facts("at_gripper(gripper,pick_bin)", "grasped(can)", "near(gripper,can)", "locked(door)",
            "light_on")  # fmt: skip
UNLOCKED = facts("at_gripper(gripper,pick_bin)", "grasped(can)", "near(gripper,can)", "light_on")
AT_DROP = facts("at_gripper(gripper,drop_bin)", "grasped(can)", "near(gripper,can)", "light_on",
                "open(door)")  # fmt: skip


@pytest.fixture(scope="module")
def known() -> object:
    return read_domain(REPO / "domains" / "pickplace.pddl")


def test_ground_atoms_respect_types(known: object) -> None:
    atoms = set(ground_atoms(known, TYPES))  # type: ignore[arg-type]
    assert parse_atom("locked(door)") in atoms
    assert parse_atom("at(can,drop_bin)") in atoms
    assert parse_atom("at(gripper,drop_bin)") not in atoms  # gripper is no item
    assert parse_atom("light_on") in atoms


def test_candidates_are_false_in_the_failure_state_achievable_and_not_the_operator_own(
    known: object,
) -> None:
    op = known.operator("reach_drop")  # type: ignore[attr-defined]
    vocab = list(ground_atoms(known, TYPES))  # type: ignore[arg-type]
    reach = {("locked", False), ("light_on", False), ("at_gripper", True)}
    cands = candidate_literals(op, FAILED, S_F.facts, vocab, reach)
    assert (parse_atom("locked(door)"), False) in cands
    assert (parse_atom("light_on"), False) in cands
    # at_gripper(gripper, drop_bin) is reach_drop's own effect: no hypothesis about it
    assert all(a.name != "at_gripper" for a, _ in cands)
    assert not candidate_literals(op, FAILED, S_F.facts, vocab, set())


def test_hypothesis_operator_is_ground_and_dearer(known: object) -> None:
    op = known.operator("reach_drop")  # type: ignore[attr-defined]
    lit = (parse_atom("locked(door)"), False)
    h = hypothesis_operator(op, FAILED, lit, name="x", extra_cost=2)
    assert h.parameters == ()
    assert parse_atom("locked(door)") in h.negative_precondition
    assert parse_atom("grasped(can)") in h.precondition
    assert h.add == {parse_atom("at_gripper(gripper,drop_bin)")}
    assert h.cost == 3
    assert literal_name(lit) == "not-locked-door"
    assert h.applicable(UNLOCKED, ()) and not h.applicable(S_F, ())


def test_imaginary_domain_offers_then_confirms_the_repair(known: object) -> None:
    im = ImaginaryDomain(known, object_types=TYPES)  # type: ignore[arg-type]
    im.fail(FAILED, S_F)
    assert im.hypotheses() == ()  # nothing learned achieves any candidate yet
    im.observe(Transition(S_F, UNLOCKED, cost=12))  # the agent found the lock
    (hyp,) = im.hypotheses()
    assert hyp.literal == (parse_atom("locked(door)"), False) and not hyp.confirmed
    name = "reach_drop-if-not-locked-door"
    assert im.origin(name) == "reach_drop"
    text = im.to_text()
    assert f"(:action {name}" in text
    parse_domain_text(text)  # valid PDDL
    im.observe(Transition(UNLOCKED, AT_DROP, cost=30))  # reach_drop then worked
    (hyp,) = im.hypotheses()
    assert hyp.confirmed
    assert im.domain().operator(name).cost == 1  # confirmed: the operator's own cost


def test_hypotheses_can_be_turned_off(known: object) -> None:
    im = ImaginaryDomain(known, ImaginaryConfig(hypotheses=False), object_types=TYPES)  # type: ignore[arg-type]
    im.fail(FAILED, S_F)
    im.observe(Transition(S_F, UNLOCKED, cost=12))
    assert im.hypotheses() == ()


@pytest.mark.java
def test_enhsp_imagines_the_trick_before_the_failed_operator(known: object) -> None:
    from cdi_plan.planning.planner import plan

    im = ImaginaryDomain(known, object_types=TYPES)  # type: ignore[arg-type]
    im.fail(FAILED, S_F)
    im.observe(Transition(S_F, UNLOCKED, cost=12))
    domain = im.domain()
    constants = dict(domain.constants)
    objects = [(o, t) for o, t in TYPES.items() if o not in constants and o in S_F.objects()]
    goal = Goal(frozenset({parse_atom("at_gripper(gripper,drop_bin)"), parse_atom("grasped(can)")}),
                frozenset({parse_atom("at_gripper(gripper,pick_bin)")}))  # fmt: skip
    problem = Problem.build("p", domain.name, objects, S_F, goal)
    result = plan(domain, problem, timeout=60)
    assert result.found
    assert [a.name for a in result.steps] == ["not-locked", "reach_drop-if-not-locked-door"]


def test_cost_factors_stay_bounded_and_big_costs_print_as_integers(known: object) -> None:
    im = ImaginaryDomain(known, object_types=TYPES)  # type: ignore[arg-type]
    for _ in range(2000):  # far more episodes than θ = 1.05 may compound
        im.scale(["pick"], 1.05)
    assert im.domain().operator("pick").cost == 1000
    text = im.to_text()
    assert "(increase (total-cost) 1000)" in text and "e+" not in text
    parse_domain_text(text)


def test_a_hypothesis_about_what_the_known_model_ignores_is_cheaper(known: object) -> None:
    im = ImaginaryDomain(known, object_types=TYPES)  # type: ignore[arg-type]
    im.fail(FAILED, S_F)
    im.observe(Transition(S_F, UNLOCKED, cost=12))  # unlocking: locked() is no known op's
    let_go = facts(
        "at_gripper(gripper,pick_bin)", "locked(door)", "light_on", "gripper_open(gripper)",
        "at(can,pick_bin)",
    )  # fmt: skip
    im.observe(Transition(S_F, let_go, cost=2))  # letting go: gripper_open is pick's business
    dom = im.domain()
    assert dom.operator("reach_drop-if-not-locked-door").cost == 2  # 1 + 1
    assert dom.operator("reach_drop-if-gripper_open-gripper").cost == 11  # 1 + 10


def test_a_failure_in_another_state_refutes_the_repairs_that_held_there(known: object) -> None:
    im = ImaginaryDomain(known, object_types=TYPES)  # type: ignore[arg-type]
    im.fail(FAILED, S_F)
    lowered = facts(*map(str, S_F.facts), "at(can,pick_bin)")
    im.observe(Transition(S_F, UNLOCKED, cost=12))
    im.observe(Transition(S_F, lowered, cost=2))
    names = {literal_name(h.literal) for h in im.hypotheses()}
    assert names == {"not-locked-door", "at-can-pick_bin", "at-can-drop_bin"}
    im.fail(FAILED, lowered)  # reach_drop failed again with the can touching the bin
    assert {literal_name(h.literal) for h in im.hypotheses()} == names - {"at-can-pick_bin"}
    version = im.version
    im.fail(FAILED, lowered)  # the same evidence again changes nothing
    assert im.version == version


def test_repairs_follow_every_input_as_if_computed_afresh(known: object) -> None:
    elsewhere = facts("at_gripper(gripper,pick_bin)", "grasped(can)", "near(gripper,can)",
                      "locked(door)")  # fmt: skip
    inputs: list[Callable[[ImaginaryDomain], None]] = [
        lambda d: d.fail(FAILED, S_F),
        lambda d: d.observe(Transition(S_F, S_F)),  # nothing changed
        lambda d: d.observe(Transition(S_F, UNLOCKED, cost=12)),
        lambda d: d.observe(Transition(S_F, UNLOCKED, cost=9)),  # the same effect again
        lambda d: d.fail(FAILED, elsewhere),  # o_f failed elsewhere too
        lambda d: d.scale(["reach_drop"], 1.05),
        lambda d: d.observe(Transition(UNLOCKED, AT_DROP, cost=30)),  # then it worked
    ]
    im = ImaginaryDomain(known, object_types=TYPES)  # type: ignore[arg-type]
    counts = []
    for i, step in enumerate(inputs):
        step(im)
        fresh = ImaginaryDomain(known, object_types=TYPES)  # type: ignore[arg-type]
        for earlier in inputs[: i + 1]:
            earlier(fresh)
        assert im.hypothesis_operators() == fresh.hypothesis_operators(), i
        assert im.domain() == fresh.domain(), i
        hyps = im.hypotheses()
        counts.append((len(hyps), sum(h.confirmed for h in hyps)))
    # (repairs offered, confirmed): the unlocking offers one, reach_drop working confirms it
    assert counts == [(0, 0), (0, 0), (1, 0), (1, 0), (1, 0), (1, 0), (1, 1)]
