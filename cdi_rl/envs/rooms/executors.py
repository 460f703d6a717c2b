"""Executors ``<I, pi, beta>`` of the rooms world, one per grounded action of its known domain.

``I`` and ``beta`` are the grounded operator's preconditions and effects, read from the
domain (``domains/delivery.pddl``), never restated here; ``pi`` is a scripted controller. Several
groundings share an operator (``move`` through ``d1`` and through ``d2``; ``pick`` of the
parcel and of the key), so executors are keyed by the grounded action's text,
``"(move robot mid east d2)"``.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping, Sequence

from cdi_plan.domain import Domain, ground
from cdi_plan.exceptions import InputError
from cdi_plan.model import Atom, State, parse_atom
from cdi_plan.problem import Goal
from cdi_rl.envs.executors import (
    Executor,
    GroundOperator,
    PlanRun,
    Policy,
)
from cdi_rl.envs.rooms.config import DOORS, ITEMS, ROBOT, ROOMS
from cdi_rl.envs.rooms.controllers import RoomsControllers

__all__ = [
    "BASE_PLAN",
    "GOAL",
    "ground_operator",
    "groundings",
    "plan_executors",
    "rooms_executors",
    "solved",
]

BASE_PLAN: tuple[Atom, ...] = tuple(
    parse_atom(text)
    for text in (
        "(move robot west mid d1)",
        "(reach robot parcel mid)",
        "(pick robot parcel mid)",
        "(move robot mid east d2)",
        "(drop robot parcel east)",
    )
)
"""The plan that solves the base task from its initial state (``problems/delivery.pddl``)."""

GOAL = Goal(frozenset({Atom("at", ("parcel", "east"))}))
"""The task's goal: the parcel lies in ``east``."""


def ground_operator(domain: Domain, action: Atom) -> GroundOperator:
    """Return the grounding ``action`` of its operator in ``domain``.

    :raises InputError: the domain has no such operator, or the arity differs.
    """
    try:
        op = domain.operator(action.name)
    except KeyError:
        raise InputError(f"the domain {domain.name!r} has no operator {action.name!r}") from None
    if len(action.args) != len(op.parameters):
        raise InputError(f"{action} has {len(action.args)} arguments; {op.name} takes "
                         f"{len(op.parameters)}")  # fmt: skip
    b = op.binding(action.args)
    pre = frozenset(ground(a, b) for a in op.precondition)
    neg = frozenset(ground(a, b) for a in op.negative_precondition)
    add = frozenset(ground(a, b) for a in op.add)
    delete = frozenset(ground(a, b) for a in op.delete)
    return GroundOperator(action, Goal(pre, neg), add, delete)


def groundings() -> Iterator[Atom]:
    """Yield the groundings a scripted executor exists for.

    ``reach``, ``pick`` and ``drop`` of each item in each room; ``move`` through each doorway
    between the two rooms it joins, both ways.
    """
    for name in ("reach", "pick", "drop"):
        for item in ITEMS:
            for room in ROOMS:
                yield Atom(name, (ROBOT, item, room))
    for door, (a, b) in DOORS.items():
        yield Atom("move", (ROBOT, a, b, door))
        yield Atom("move", (ROBOT, b, a, door))


def _policy(action: Atom, c: RoomsControllers) -> Policy:
    if action.name == "move":
        _, _, to, door = action.args
        return c.move(door, to)
    item = action.args[1]
    if action.name == "reach":
        return c.reach(item)
    if action.name == "pick":
        return c.pick(item)
    return c.drop


def rooms_executors(
    domain: Domain, controllers: RoomsControllers | None = None, budget: int = 60
) -> dict[str, Executor]:
    """Return the scripted executor of every grounding of :func:`groundings`, by its text.

    Each executor is named by its grounded action (``(pick robot key west)``).
    """
    c = controllers if controllers is not None else RoomsControllers()
    out: dict[str, Executor] = {}
    for action in groundings():
        op = ground_operator(domain, action)
        out[str(action)] = Executor(
            str(action), op.precondition, _policy(action, c), op.effect, budget, action
        )
    return out


def plan_executors(executors: Mapping[str, Executor], plan: Sequence[Atom]) -> list[Executor]:
    """Return the executors of ``plan``'s actions.

    :raises InputError: an action has no scripted executor.
    """
    missing = [str(a) for a in plan if str(a) not in executors]
    if missing:
        raise InputError(f"no scripted executor for {', '.join(missing)}")
    return [executors[str(a)] for a in plan]


def solved(result: PlanRun, goal: Goal = GOAL) -> bool:
    """Return whether every executor of ``result`` succeeded and its last state meets ``goal``.

    The same test as :attr:`cdi_rl.envs.executors.PlanRun.success` of a run made with
    ``goal``.
    """
    last: State | None = result.results[-1].end if result.results else None
    return last is not None and goal.satisfied(last) and all(r.success for r in result.results)
