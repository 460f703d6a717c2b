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

With ``[task] pool`` and ``held_out`` the task also holds failure states of other episodes
(:func:`~cdi_rl.learning.failures.sample_failures`, the same rule as the hybrid agent's):
training episodes reset into uniform draws from the pool, evaluations run once from each
held-out state. With ``[task] scope = "task"`` the agent learns the whole task instead: every
episode starts at an episode's start (the pool's, the held-out set's, or the failure episode's),
success is the task's goal, and the plan machine is the known domain's plan of the task (the
base plan, which the novelty breaks): the pure-RL and LTL&GO-like baselines.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any, Literal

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
from cdi_rl.envs.executors import ExecutionResult, Executor, SnapshotEnv
from cdi_rl.envs.perception import Perceive, percept
from cdi_rl.envs.pickplace.operators import BASE_OPERATORS, OBJECT_TYPES, TASK_GOAL
from cdi_rl.envs.pickplace.oracles import base_plan
from cdi_rl.envs.pickplace.world import DOMAIN_FILE, PickPlaceWorld
from cdi_rl.envs.registry import load_world
from cdi_rl.learning.episodes import EnvTermination, ResetInto, TaskSuccess
from cdi_rl.learning.failures import FailureState, sample_pool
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
    :ivar train_starts: the snapshots training episodes start in (empty: ``snapshot``).
    :ivar eval_starts: the snapshots every evaluation runs once from (empty: ``snapshot``).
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
    train_starts: tuple[object, ...] = field(default=(), repr=False)
    eval_starts: tuple[object, ...] = field(default=(), repr=False)

    def eval_episodes(self, episodes: int) -> int:
        """Return the episodes of one evaluation: one per held-out state, else ``episodes``."""
        return len(self.eval_starts) or episodes

    def starts(self, split: Literal["train", "eval"]) -> list[object]:
        """Return the snapshots the episodes of ``split`` start in."""
        chosen = self.train_starts if split == "train" else self.eval_starts
        return list(chosen) or [self.snapshot]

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
        world, its oracle does not reach the failed operator's effects, or no other episode
        fails as this one did when a pool or held-out set is asked for.
    """
    world = _pickplace(config)
    det = detector or world.detector(fluents=True)
    env = make_world(config.world, config.novelty)
    ctl = world.controllers
    result = run_plan(env, base_plan(ctl), det, goal=TASK_GOAL, seed=config.failure_seed)
    failed = result.failed
    if failed is None:
        raise InputError(f"the base plan does not fail under novelty {config.novelty!r}")
    index = len(result.results) - 1
    pool, held_out = _failure_states(config, env, base_plan(ctl), index, det, failed)
    if config.scope == "task":
        return _whole_task(config, env, base_plan(ctl), det, failed, pool, held_out)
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
        train_starts=tuple(f.snapshot for f in pool),
        eval_starts=tuple(f.snapshot for f in held_out),
    )


def _failure_states(
    config: TaskConfig,
    env: gym.Env[Any, Any],
    plan: list[Executor],
    index: int,
    det: Detector,
    failed: ExecutionResult,
) -> tuple[list[FailureState], list[FailureState]]:
    """Return the pool and the held-out failure states ``[task]`` asks for (Sample_state)."""
    pool = sample_pool(
        env.unwrapped, plan, index, det, config, facts=failed.start.facts, status=failed.status
    )
    for name, count, kept in (("pool", config.pool, pool.train),
                              ("held_out", config.held_out, pool.held_out)):  # fmt: skip
        if count and not kept:
            raise InputError(
                f"no episode fails as the agent's did ({failed.name}, {failed.status}) for "
                f"task.{name}: lower it or move its seeds"
            )
    return list(pool.train), list(pool.held_out)


def _whole_task(
    config: TaskConfig,
    env: gym.Env[Any, Any],
    plan: list[Executor],
    det: Detector,
    failed: ExecutionResult,
    pool: list[FailureState],
    held_out: list[FailureState],
) -> AdaptationTask:
    """Return the task from its start (``scope = "task"``): the known plan's steps, no waypoints.

    The episodes start where the pool's (the held-out set's) episodes start: the same episodes
    the operator-scope methods meet their failure in.
    """
    unwrapped = env.unwrapped
    if not isinstance(unwrapped, SnapshotEnv):
        raise InputError(f"world {config.world!r} has no snapshots: it cannot reset into a start")

    def start_of(seed: int) -> tuple[object, np.ndarray]:
        obs, _ = env.reset(seed=seed)
        return unwrapped.snapshot(), np.asarray(obs)

    snapshot, obs = start_of(config.failure_seed)
    start = det(obs)
    steps = [ex.termination for ex in plan if isinstance(ex.termination, Goal)]
    trace = [State(start.facts)]
    for cond in steps:
        trace.append(State((trace[-1].facts - cond.negative) | cond.positive))
    if not TASK_GOAL(trace[-1]):
        steps.append(TASK_GOAL)
        trace.append(State(trace[-1].facts | TASK_GOAL.positive))
    names = tuple(ex.name for ex in plan)[: len(steps)]
    return AdaptationTask(
        config=config,
        failed=failed.name,
        status=failed.status,
        start=start,
        snapshot=snapshot,
        goal=TASK_GOAL,
        steps=tuple(steps),
        names=names,
        trace=tuple(trace),
        waypoints=np.zeros((0, len(GRIPPER))),
        origin=np.asarray(obs[list(GRIPPER)], dtype=np.float64),
        train_starts=tuple(start_of(f.seed)[0] for f in pool),
        eval_starts=tuple(start_of(f.seed)[0] for f in held_out),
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
    if config.machine == "plan" and task.config.scope == "task":
        # the known plan's steps, no invariant: what the plan leaves alone (a locked door) is no
        # rule of the task, and a machine that forbids it would end every episode that tries
        return RewardMachine.from_plan(list(task.trace), config=pay, numeric="none",
                                       invariant="none")  # fmt: skip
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
    split: Literal["train", "eval"] = "train",
    seed: int = 0,
) -> gym.Env[Any, Any]:
    """Return the training env: world, recorder, perception, success, horizon, starts, machine.

    :param record: where to write the symbolic transitions experienced (JSON lines).
    :param split: ``train``: episodes start in uniform draws from the task's training starts;
        ``eval``: in each evaluation start in turn.
    :param seed: the training draws' seed.
    """
    det = detector or _pickplace(task.config).detector(fluents=True)
    env: gym.Env[Any, Any] = make_world(task.config.world, task.config.novelty).unwrapped
    if record is not None:
        env = TransitionRecorder(
            env, record, det, object_types=OBJECT_TYPES, episode_prefix=episode_prefix
        )
    env = EnvTermination(TaskSuccess(Perceive(env, det), task.goal))
    order: Literal["random", "cycle"] = "random" if split == "train" else "cycle"
    env = ResetInto(
        TimeLimit(env, max_episode_steps=task.config.horizon), task.starts(split), order=order,
        seed=seed,
    )  # fmt: skip
    return RewardMachineWrapper(
        env, rm, lambda obs, info: percept(info), terminate_on_dead=terminate_on_dead
    )
