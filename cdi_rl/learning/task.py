"""The learning task of a novelty: the failed operator, from the failure state, with its machine.

:func:`make_task` runs the base plan in the novelty's world (seeded) and takes its first failure:
the failed operator ``o_f``, the failure state ``s_f`` and the world's snapshot there. The
imagined plan from ``s_f`` is the novelty's oracle read symbolically: the trick steps the oracle
puts in front of ``o_f`` (e.g. ``unlock``), then ``o_f`` itself, each as the condition it
establishes, applied to ``s_f`` to give a symbolic trace. The oracle's run from the same episode
start gives, for each checkpoint, the gripper's position where it first held (the waypoints of
the dense potential). :func:`task_machine` turns the trace into a reward machine and
:func:`make_task_env` builds the env an agent trains in: every episode starts in ``s_f``, success
is ``o_f``'s effects, and the machine's one-hot is appended to the observation.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any

import gymnasium as gym
import numpy as np
from gymnasium.wrappers import TimeLimit

from cdi_plan.exceptions import InputError
from cdi_plan.io.pddl_read import read_domain
from cdi_plan.model import State
from cdi_plan.problem import Goal
from cdi_plan.regress import regress
from cdi_rl.configs import RewardsConfig, TaskConfig
from cdi_rl.envs import Detector, TransitionRecorder, make_world, oracle_plan, run_plan
from cdi_rl.envs.executors import Executor
from cdi_rl.envs.perception import Perceive, percept
from cdi_rl.envs.pickplace.operators import BASE_OPERATORS, OBJECT_TYPES, TASK_GOAL
from cdi_rl.envs.pickplace.oracles import base_plan
from cdi_rl.envs.pickplace.world import DOMAIN_FILE, PickPlaceWorld
from cdi_rl.envs.registry import load_world
from cdi_rl.learning.episodes import EnvTermination, ResetInto, TaskSuccess
from cdi_rl.learning.rewards import DenseWaypoints
from cdi_rl.rm.machine import RewardConfig, RewardMachine
from cdi_rl.rm.wrapper import RewardMachineWrapper

__all__ = [
    "AdaptationTask",
    "make_task",
    "make_task_env",
    "task_machine",
]

GRIPPER = (0, 1, 2)
"""Observation entries of the gripper position in the tabletop layout."""
MIN_LEG = 0.05
"""Shortest leg length (m) used to normalise the dense potential."""


@dataclass(frozen=True, slots=True)
class AdaptationTask:
    """A failed operator to learn, from the state where it failed.

    :ivar config: the task's configuration.
    :ivar failed: the name of the failed operator ``o_f``.
    :ivar status: how its executor failed (``timeout``, ``not_applicable``, ...).
    :ivar start: the failure state ``s_f`` (with fluents, as the detector saw it).
    :ivar snapshot: the world's snapshot at ``s_f``.
    :ivar goal: ``β``: ``o_f``'s effects and what the rest of the base plan needs of them
        (:func:`cdi_plan.regress.regress`, as the hybrid agent's Stretch-IPT has it).
    :ivar steps: the imagined plan's steps from ``s_f``, as the condition each establishes;
        the last is ``goal``.
    :ivar names: the names of those steps.
    :ivar trace: the symbolic trace of the imagined plan (facts only), ``s_f`` first.
    :ivar waypoints: the gripper position where the oracle first reached each step.
    :ivar origin: the gripper position in ``s_f``.
    """

    config: TaskConfig
    failed: str
    status: str
    start: State
    snapshot: Any
    goal: Goal
    steps: tuple[Goal, ...]
    names: tuple[str, ...]
    trace: tuple[State, ...]
    waypoints: np.ndarray
    origin: np.ndarray

    def dense_waypoints(self) -> DenseWaypoints:
        """Return the waypoints with their leg lengths, for the dense potential."""
        points = np.asarray(self.waypoints, dtype=np.float64)
        previous = np.vstack([self.origin[None, :], points[:-1]])
        legs = np.maximum(np.linalg.norm(points - previous, axis=1), MIN_LEG)
        return DenseWaypoints(points, legs, GRIPPER)

    def success(self, obs: np.ndarray, detector: Detector) -> bool:
        """Return whether a world observation satisfies the failed operator's effects."""
        return self.goal(detector(obs))


def make_task(config: TaskConfig, detector: Detector | None = None) -> AdaptationTask:
    """Run the base plan, take its failure and build the task (see the module docstring).

    Any pick-and-place simulator (``tabletop``, ``robosuite``): its detector and controllers.

    :raises InputError: a world that is not pick-and-place, the base plan does not fail in this
        world, or its oracle does not reach the failed operator's effects.
    """
    world = _pickplace(config)
    det = detector or world.detector(fluents=True)
    env = make_world(config.world, config.novelty)
    ctl = world.controllers
    result = run_plan(env, base_plan(ctl), det, goal=TASK_GOAL, seed=config.failure_seed)
    failed = result.failed
    if failed is None:
        raise InputError(f"the base plan does not fail under novelty {config.novelty!r}")
    op = BASE_OPERATORS[failed.name]
    plan = base_plan(ctl)
    rest = tuple(ex.action for ex in plan[len(result.results) :] if ex.action is not None)
    goal = regress(read_domain(DOMAIN_FILE), op.action, rest, TASK_GOAL)  # the hybrid agent's β
    done = {r.name for r in result.results if r.success}
    oracle = oracle_plan(config.novelty, ctl)
    steps = _imagined_steps(oracle, done, op.action)
    trace = [State(failed.start.facts)]
    for _, cond in steps:
        trace.append(State((trace[-1].facts - cond.negative) | cond.positive))
    fresh = oracle_plan(config.novelty, ctl)  # its own executors (a policy may keep state)
    points = _waypoints(env, fresh, [c for _, c in steps], det, config.failure_seed)
    obs, _ = env.reset(options={"snapshot": failed.snapshot})
    return AdaptationTask(
        config=config,
        failed=failed.name,
        status=failed.status,
        start=failed.start,
        snapshot=failed.snapshot,
        goal=goal,
        steps=tuple(c for _, c in steps),
        names=tuple(n for n, _ in steps),
        trace=tuple(trace),
        waypoints=points,
        origin=np.asarray(obs[list(GRIPPER)], dtype=np.float64),
    )


def _imagined_steps(
    oracle: list[Executor], done: set[str], failed_action: Any
) -> list[tuple[str, Goal]]:
    steps: list[tuple[str, Goal]] = []
    for ex in oracle:
        if ex.action is not None and ex.action.name in done:
            continue
        if not isinstance(ex.termination, Goal):
            raise InputError(f"executor {ex.name!r} has no symbolic termination condition")
        name = BASE_OPERATORS[ex.action.name].name if ex.action is not None else ex.name
        steps.append((name, ex.termination))
        if ex.action == failed_action:
            return steps
    raise InputError("the oracle plan never executes the failed operator")


def _pickplace(config: TaskConfig) -> PickPlaceWorld:
    """Return the task's world, a pick-and-place one (the oracle task knows its operators)."""
    world = load_world(config.world, config.novelty)
    if not isinstance(world, PickPlaceWorld):
        raise InputError(
            f"the oracle task (cdi-train, her, the *-oracle methods) is defined for the "
            f"pick-and-place worlds, not {config.world!r}; cdi-adapt runs in any world"
        )
    return world


def _waypoints(
    env: gym.Env[Any, Any], oracle: list[Executor], steps: list[Goal], det: Detector, seed: int
) -> np.ndarray:
    """Return where the gripper is when the oracle first reaches each step, in order."""
    obs, _ = env.reset(seed=seed)
    points: list[np.ndarray] = []
    for ex in oracle:
        for _ in range(ex.budget):
            if len(points) < len(steps) and steps[len(points)](det(obs)):
                points.append(np.asarray(obs[list(GRIPPER)], dtype=np.float64))
            if ex.termination(det(obs)):
                break
            obs, _, terminated, truncated, _ = env.step(ex.policy(obs))
            if terminated or truncated:
                break
    if len(points) < len(steps) and steps[len(points)](det(obs)):
        points.append(np.asarray(obs[list(GRIPPER)], dtype=np.float64))
    if len(points) < len(steps):
        raise InputError("the oracle does not reach every step of the imagined plan")
    return np.vstack(points)


def task_machine(task: AdaptationTask, config: RewardsConfig) -> RewardMachine:
    """Return the task's reward machine: the imagined plan's, or the goal's alone."""
    pay = RewardConfig(checkpoint=config.checkpoint, goal=config.goal, step=config.step)
    if config.machine == "plan":
        return RewardMachine.from_plan(list(task.trace), config=pay, numeric="none")
    goal_state = State((task.trace[0].facts - task.goal.negative) | task.goal.positive)
    return RewardMachine.from_plan(
        [task.trace[0], goal_state], config=pay, numeric="none", invariant="none"
    )


def make_task_env(
    task: AdaptationTask,
    rm: RewardMachine,
    *,
    terminate_on_dead: bool = True,
    record: str | Path | IO[str] | None = None,
    episode_prefix: str = "",
    detector: Detector | None = None,
) -> gym.Env[Any, Any]:
    """Return the training env: world, recorder, perception, success, horizon, ``s_f``, machine.

    :param record: where to write the symbolic transitions experienced (JSON lines).
    """
    det = detector or _pickplace(task.config).detector(fluents=True)
    env: gym.Env[Any, Any] = make_world(task.config.world, task.config.novelty).unwrapped
    if record is not None:
        env = TransitionRecorder(
            env, record, det, object_types=OBJECT_TYPES, episode_prefix=episode_prefix
        )
    env = EnvTermination(TaskSuccess(Perceive(env, det), task.goal))
    env = ResetInto(TimeLimit(env, max_episode_steps=task.config.horizon), [task.snapshot])
    return RewardMachineWrapper(
        env, rm, lambda obs, info: percept(info), terminate_on_dead=terminate_on_dead
    )
