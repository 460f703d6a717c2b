"""The oracle task's β is the hybrid agent's: o_f's effects and what the rest of the plan needs."""

from __future__ import annotations

from cdi_plan.model import State, parse_atom
from cdi_rl.configs import TaskConfig
from cdi_rl.learning.task import make_task


def test_the_oracle_task_needs_the_can_held_at_the_drop_bin() -> None:
    task = make_task(TaskConfig(novelty="locked"))
    assert task.failed == "reach_drop"
    assert parse_atom("grasped(can)") in task.goal.positive  # drop needs it
    at_drop = {parse_atom("at_gripper(gripper,drop_bin)"), parse_atom("light_on")}
    assert not task.goal(State(frozenset(at_drop)))  # there, but the can was dropped
    assert task.goal(State(frozenset(at_drop | {parse_atom("grasped(can)")})))


def test_the_dark_task_needs_what_pick_needs() -> None:
    task = make_task(TaskConfig(novelty="lightoff"))
    assert task.failed == "reach_pick"
    assert parse_atom("at(can,pick_bin)") in task.goal.positive
    assert parse_atom("grasped(can)") in task.goal.negative


def test_the_oracle_task_is_for_pick_and_place_worlds() -> None:
    import pytest

    from cdi_plan.exceptions import InputError

    with pytest.raises(InputError, match="pick-and-place"):
        make_task(TaskConfig(world="rooms", novelty="locked"))
