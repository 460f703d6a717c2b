"""The base operators of the pick-and-place domain, grounded, as in ``domains/pickplace.pddl``.

A condition is a :class:`~cdi_plan.problem.Goal` (a conjunction of ground literals) tested on a
detector state; an operator's preconditions give an executor's initiation test and its effects the
termination test.
"""

from __future__ import annotations

from cdi_plan.model import Atom, parse_atom
from cdi_plan.problem import Goal
from cdi_rl.envs.executors import GroundOperator

__all__ = ["BASE_OPERATORS", "BASE_PLAN", "OBJECT_TYPES", "TASK_GOAL"]


def _op(action: str, pre: str, neg: str, add: str, delete: str) -> GroundOperator:
    def atoms(text: str) -> frozenset[Atom]:
        return frozenset(parse_atom(a) for a in text.split())

    return GroundOperator(
        parse_atom(action), Goal(atoms(pre), atoms(neg)), atoms(add), atoms(delete)
    )


BASE_OPERATORS: dict[str, GroundOperator] = {
    op.name: op
    for op in (
        _op(
            "reach_pick(gripper,can,pick_bin)",
            "at(can,pick_bin) gripper_open(gripper)",
            "grasped(can)",
            "at_gripper(gripper,pick_bin) near(gripper,can)",
            "",
        ),
        _op(
            "pick(gripper,can,pick_bin)",
            "at_gripper(gripper,pick_bin) near(gripper,can) at(can,pick_bin) gripper_open(gripper)",
            "grasped(can)",
            "grasped(can)",
            "at(can,pick_bin) gripper_open(gripper)",
        ),
        _op(
            "reach_drop(gripper,can,pick_bin,drop_bin)",
            "at_gripper(gripper,pick_bin) grasped(can)",
            "",
            "at_gripper(gripper,drop_bin)",
            "at_gripper(gripper,pick_bin)",
        ),
        _op(
            "drop(gripper,can,drop_bin)",
            "at_gripper(gripper,drop_bin) grasped(can)",
            "",
            "at(can,drop_bin) gripper_open(gripper)",
            "grasped(can) near(gripper,can)",
        ),
    )
}
"""The four base operators grounded on the one can and the two bins, by name."""

BASE_PLAN: tuple[str, ...] = ("reach_pick", "pick", "reach_drop", "drop")
"""The plan that solves the base task ``at(can,drop_bin)`` from the initial state."""

TASK_GOAL = Goal(frozenset({Atom("at", ("can", "drop_bin"))}))
"""The task: the can in the drop bin."""

OBJECT_TYPES: dict[str, str] = {
    "gripper": "arm",
    "can": "item",
    "pick_bin": "location",
    "drop_bin": "location",
    "door": "doorway",
    "lock": "zone",
    "switch": "zone",
}
"""The PDDL type of each object the pick-and-place detector names."""
