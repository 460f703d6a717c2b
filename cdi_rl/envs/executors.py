"""Executors ``x = <I, pi, beta>``: an initiation test, a policy and a termination test.

Tests are over detector states; the policy maps observations to actions; a step budget bounds a
run. :func:`base_executors` gives the scripted executors of the four base operators, whose tests are
the operators' preconditions and effects.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Literal

import gymnasium as gym
import numpy as np

from cdi_plan.model import Atom, State
from cdi_rl.envs.controllers import Controllers, Policy
from cdi_rl.envs.detector import Detector
from cdi_rl.envs.operators import BASE_OPERATORS, GroundOperator

if TYPE_CHECKING:
    from cdi_rl.envs.recording import TransitionRecorder

__all__ = [
    "ExecutionResult",
    "Executor",
    "PlanResult",
    "Status",
    "base_executors",
    "execute",
    "run_plan",
]

Status = Literal["success", "not_applicable", "timeout", "episode_end"]
"""How an execution ended: β reached, I false at the start, budget spent, episode over first."""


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

    @classmethod
    def for_operator(cls, op: GroundOperator, policy: Policy, budget: int = 60) -> Executor:
        """Return the executor whose ``I`` and ``beta`` are ``op``'s preconditions and effects."""
        return cls(op.name, op.precondition, policy, op.effect, budget, op.action)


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
    env: gym.Env[Any, Any], executor: Executor, obs: np.ndarray, detector: Detector
) -> ExecutionResult:
    """Run ``executor`` from ``obs`` until ``beta``, the end of its budget or of the episode."""
    take = getattr(env.unwrapped, "snapshot", None)
    snap = take() if callable(take) else None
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
class PlanResult:
    """The outcome of running executors one after another.

    :ivar results: one result per executor run, up to and including the first failure.
    :ivar goal_reached: whether the final state satisfies the task goal ``at(can,drop_bin)``.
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


GOAL = Atom("at", ("can", "drop_bin"))
"""The task's goal atom."""


def run_plan(
    env: gym.Env[Any, Any],
    plan: Sequence[Executor],
    detector: Detector,
    *,
    seed: int | None = None,
    obs: np.ndarray | None = None,
    recorder: TransitionRecorder | None = None,
) -> PlanResult:
    """Reset ``env`` (unless ``obs`` is given) and run ``plan``, stopping at the first failure.

    :param recorder: when given (it must wrap ``env``, or be it), each executor that stands for
        an action is recorded as one labelled transition.
    """
    if obs is None:
        obs, _ = env.reset(seed=seed)
    results: list[ExecutionResult] = []
    state = detector(obs)
    for executor in plan:
        label = recorder is not None and executor.action is not None
        if label:
            recorder.begin(executor.action)  # type: ignore[union-attr,arg-type]
        result = execute(env, executor, obs, detector)
        if label:
            recorder.end(result.success)  # type: ignore[union-attr]
        results.append(result)
        obs, state = result.obs, result.end
        if not result.success:
            break
    return PlanResult(tuple(results), state.holds(GOAL))


def base_executors(controllers: Controllers | None = None, budget: int = 60) -> dict[str, Executor]:
    """Return the scripted executors of the base operators, by operator name."""
    c = controllers if controllers is not None else Controllers()
    policies: dict[str, Policy] = {
        "reach_pick": c.reach_pick,
        "pick": c.pick,
        "reach_drop": c.reach_drop,
        "drop": c.drop,
    }
    return {
        name: Executor.for_operator(op, policies[name], budget)
        for name, op in BASE_OPERATORS.items()
    }
