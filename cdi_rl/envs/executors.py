"""Executors ``x = <I, pi, beta>``: an initiation test, a policy and a termination test.

Tests are over detector states (a :class:`~cdi_plan.problem.Goal` is such a test); the policy
maps observations to actions; a step budget bounds a run. :func:`execute` runs one executor and
:func:`run_plan` a sequence of them. Nothing here belongs to one world: a world supplies its
executors through :meth:`cdi_rl.envs.world.World.executor`.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any, Literal, Protocol, runtime_checkable

import gymnasium as gym
import numpy as np

from cdi_plan.model import Atom, State, parse_atom
from cdi_plan.problem import Goal

__all__ = [
    "ExecutionResult",
    "Executor",
    "GroundOperator",
    "LabelRecorder",
    "PlanRun",
    "Policy",
    "SnapshotEnv",
    "Status",
    "SymbolicDetector",
    "condition",
    "execute",
    "run_plan",
]

Policy = Callable[[np.ndarray], np.ndarray]
"""A policy: observation -> action."""
SymbolicDetector = Callable[[np.ndarray], State]
"""The detection function: observation -> symbolic state."""


@runtime_checkable
class SnapshotEnv(Protocol):
    """A world environment that can be put back into an earlier state.

    ``reset(options={"snapshot": s})`` starts an episode in the state :meth:`snapshot` returned;
    any other reset draws a fresh start from the seed.
    """

    def snapshot(self) -> object:
        """Return the world's state now (an opaque, picklable value)."""
        ...


class LabelRecorder(Protocol):
    """Records each executor run as one labelled transition (a ``TransitionRecorder``)."""

    def begin(self, action: Atom) -> None:
        """Start a run of ``action``."""
        ...

    def end(self, success: bool = True) -> None:
        """Close the run: it succeeded, or not."""
        ...


Status = Literal["success", "not_applicable", "timeout", "episode_end"]
"""How an execution ended: β reached, I false at the start, budget spent, episode over first."""


@dataclass(frozen=True, slots=True)
class GroundOperator:
    """A grounded STRIPS operator with negative preconditions.

    :ivar action: the grounded action, e.g. ``(pick gripper can pick_bin)``.
    :ivar precondition: what must hold before.
    :ivar add: atoms made true.
    :ivar delete: atoms made false.
    """

    action: Atom
    precondition: Goal
    add: frozenset[Atom]
    delete: frozenset[Atom]

    @property
    def name(self) -> str:
        """Return the operator's name."""
        return self.action.name

    @property
    def effect(self) -> Goal:
        """Return the effects as a condition: what holds once the operator has succeeded."""
        return Goal(self.add, self.delete - self.add)

    def applicable(self, state: State) -> bool:
        """Return whether the preconditions hold in ``state``."""
        return self.precondition(state)

    def apply(self, state: State) -> State:
        """Return the successor of ``state`` under the operator's boolean effects."""
        return State((state.facts - self.delete) | self.add, state.fluents)


@dataclass(frozen=True, slots=True)
class Executor:
    """An executor ``<I, pi, beta>`` with a step budget.

    :ivar name: a readable name (the operator's name for base executors).
    :ivar initiation: ``I``, true in states the executor may start from.
    :ivar policy: ``pi``, observation -> action.
    :ivar termination: ``beta``, true once the executor has achieved its goal.
    :ivar budget: the most environment steps one run may take.
    :ivar action: the grounded action it executes, when it stands for one.
    :ivar start: called before each run, for a policy with memory (e.g. a learned one that
        tracks its reward machine); ``None`` for stateless policies.
    """

    name: str
    initiation: Callable[[State], bool]
    policy: Policy
    termination: Callable[[State], bool]
    budget: int = 60
    action: Atom | None = None
    start: Callable[[], None] | None = None


@dataclass(frozen=True, slots=True)
class ExecutionResult:
    """The outcome of one executor run.

    :ivar name: the executor's name.
    :ivar status: how it ended.
    :ivar steps: environment steps taken.
    :ivar start: the detector state it started from.
    :ivar end: the detector state it ended in.
    :ivar obs: the last observation.
    :ivar terminated: whether the environment terminated on the last step.
    :ivar truncated: whether the environment truncated on the last step.
    :ivar snapshot: the world's snapshot when the run started (``env.unwrapped.snapshot()``), to
        reset into that state later, e.g. the failure state ``s_f``; ``None`` for worlds without
        snapshots.
    """

    name: str
    status: Status
    steps: int
    start: State
    end: State
    obs: np.ndarray = field(repr=False, compare=False)
    terminated: bool = False
    truncated: bool = False
    snapshot: Any = field(default=None, repr=False, compare=False)

    @property
    def success(self) -> bool:
        """Return whether the termination test was reached."""
        return self.status == "success"


def execute(
    env: gym.Env[Any, Any], executor: Executor, obs: np.ndarray, detector: SymbolicDetector
) -> ExecutionResult:
    """Run ``executor`` from ``obs`` until ``beta``, the end of its budget or of the episode."""
    world = env.unwrapped
    snap = world.snapshot() if isinstance(world, SnapshotEnv) else None
    start = state = detector(obs)
    if not executor.initiation(state):
        return ExecutionResult(executor.name, "not_applicable", 0, start, state, obs, snapshot=snap)
    if executor.start is not None:
        executor.start()
    steps = 0
    terminated = truncated = False
    status: Status = "success"
    while not executor.termination(state):
        if steps >= executor.budget or terminated or truncated:
            status = "timeout" if steps >= executor.budget else "episode_end"
            break
        obs, _, terminated, truncated, _ = env.step(executor.policy(obs))
        state = detector(obs)
        steps += 1
    return ExecutionResult(
        executor.name, status, steps, start, state, obs, terminated, truncated, snap
    )


@dataclass(frozen=True, slots=True)
class PlanRun:
    """The outcome of running executors one after another (a plan of them).

    :ivar results: one result per executor run, up to and including the first failure.
    :ivar goal_reached: whether the final state satisfies the task's goal.
    """

    results: tuple[ExecutionResult, ...]
    goal_reached: bool

    @property
    def success(self) -> bool:
        """Return whether every executor succeeded and the goal holds."""
        return self.goal_reached and all(r.success for r in self.results)

    @property
    def failed(self) -> ExecutionResult | None:
        """Return the first failed execution, if any."""
        return next((r for r in self.results if not r.success), None)

    @property
    def steps(self) -> int:
        """Return the environment steps taken in all."""
        return sum(r.steps for r in self.results)


def run_plan(
    env: gym.Env[Any, Any],
    plan: Sequence[Executor],
    detector: SymbolicDetector,
    *,
    goal: Goal,
    seed: int | None = None,
    obs: np.ndarray | None = None,
    recorder: LabelRecorder | None = None,
) -> PlanRun:
    """Reset ``env`` (unless ``obs`` is given) and run ``plan``, stopping at the first failure.

    :param goal: the task's goal, tested in the last state reached.
    :param recorder: when given (it must wrap ``env``, or be it), each executor that stands for
        an action is recorded as one labelled transition.
    """
    if obs is None:
        obs, _ = env.reset(seed=seed)
    results: list[ExecutionResult] = []
    state = detector(obs)
    for executor in plan:
        action = executor.action if recorder is not None else None
        if recorder is not None and action is not None:
            recorder.begin(action)
        result = execute(env, executor, obs, detector)
        if recorder is not None and action is not None:
            recorder.end(result.success)
        results.append(result)
        obs, state = result.obs, result.end
        if not result.success:
            break
    return PlanRun(tuple(results), goal(state))


def condition(positive: Iterable[str] = (), negative: Iterable[str] = ()) -> Goal:
    """Build a test from atom strings such as ``"at(can,pick_bin)"``."""
    return Goal(
        frozenset(parse_atom(a) for a in positive), frozenset(parse_atom(a) for a in negative)
    )
