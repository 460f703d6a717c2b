"""Hybrid planning and learning (the paper's Algorithm 1).

:class:`HybridAgent` plans the task in its known domain (ENHSP), executes each step with its
executor and watches two failures: an executor that does not reach its termination test (its
operator's effects) within its budget, or one whose initiation test is false where the plan
expected it to hold. On a failure it builds the Stretch-IPT (:class:`~cdi_rl.cdi.values.StretchIPT`:
``o_f``, ``s_f`` and the world's snapshot there, ``β`` = ``o_f``'s effects plus what the rest of
the plan needs of the state after it, by regression), calls Curiosity-Driven Imagination
(:func:`~cdi_rl.cdi.discover.discover`), restores ``s_f``, executes the discovered operator's
executor and re-plans the rest. Nothing here is specific to a world or a novelty: the task, the
domain, the executors and the detector come from a :class:`~cdi_rl.envs.world.World`; failure
detection, the constraint on ``o_f`` and ``β`` come from the domain and the executors' tests.
What the agent keeps is its :class:`~cdi_rl.cdi.knowledge.Knowledge`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import gymnasium as gym
import numpy as np

from cdi_plan.domain import Domain
from cdi_plan.exceptions import InputError
from cdi_plan.model import Atom, State, parse_atom
from cdi_plan.planning.protocol import PlanFunction
from cdi_plan.problem import Problem
from cdi_plan.regress import regress
from cdi_rl.cdi.discover import Prior, discover
from cdi_rl.cdi.experience import Entry, Experience
from cdi_rl.cdi.knowledge import Knowledge
from cdi_rl.cdi.planner import default_planner
from cdi_rl.cdi.run_files import RunFiles
from cdi_rl.cdi.values import Discovery, LearnedPolicy, StretchIPT
from cdi_rl.configs import TrainConfig
from cdi_rl.envs.executors import ExecutionResult, Executor, execute, run_plan
from cdi_rl.envs.perception import Perceive
from cdi_rl.envs.world import World
from cdi_rl.learning.failures import FailurePool, sample_pool

__all__ = ["Failure", "HybridAgent", "HybridResult", "StepRecord"]

MAX_REPLANS = 8
"""Re-plans of one task run after discoveries."""


@dataclass(frozen=True, slots=True)
class StepRecord:
    """One executed plan step: its action, how it ended, its steps."""

    action: str
    status: str
    steps: int


@dataclass(frozen=True, slots=True)
class HybridResult:
    """The outcome of one task run.

    :ivar success: the task's goal holds at the end.
    :ivar steps: the executed steps, discovered operators included.
    :ivar discoveries: the CDI runs made on the way.
    :ivar message: why the run stopped, when it failed.
    """

    success: bool
    steps: tuple[StepRecord, ...]
    discoveries: tuple[Discovery, ...] = field(default=(), repr=False)
    message: str = ""


@dataclass(frozen=True, slots=True)
class Failure:
    """Where a run of the plan failed.

    :ivar plan: the plan run.
    :ivar index: the step that failed.
    :ivar result: how its executor ended (status, ``s_f``, the world's snapshot there).
    """

    plan: tuple[Atom, ...]
    index: int
    result: ExecutionResult


class HybridAgent:
    """Plan, execute, detect failures, discover operators (see the module docstring).

    :param config: the learning configuration (``[task] horizon``, SAC, ICM, rewards,
        ``[cdi]``); ``steps`` is the budget of each CDI run.
    :param world: the world under the novelty.
    :param knowledge: the agent's knowledge (default: the world's known domain alone).
    :param files: where CDI runs write their files (default: nowhere, no display).
    :param planner: plans in the known and imaginary domains (default: from ``[cdi]``).
    """

    def __init__(
        self,
        config: TrainConfig,
        world: World,
        knowledge: Knowledge | None = None,
        *,
        files: RunFiles | None = None,
        planner: PlanFunction | None = None,
    ) -> None:
        self.config, self.world = config, world
        self.detector = world.detector(fluents=True)
        self.facts = world.detector()
        self.knowledge = knowledge or Knowledge(world.known_domain)
        for ex in self.knowledge.learned.values():
            if isinstance(ex.policy, LearnedPolicy):
                ex.policy.detector = self.facts  # this world's detector
        self.stated_init = State(world.task.init.facts)
        self.files = files if files is not None else RunFiles(None)
        self.planner = planner or default_planner(config.cdi)
        self.discoveries: list[Discovery] = []
        self.log: list[str] = []

    # -- prior experience ---------------------------------------------------------------

    def prior(self) -> list[Entry]:
        """Return the entries of the experience before the novelty, for waypoints.

        That experience is the task's plan in the known domain run in the base world: where
        the known operators' effects were first reached. Its transitions are not given to
        ``sigma_im``: pieces of the base world's runs would be imagined to work in the new one.
        """
        env = Experience(Perceive(self.world.make_env("base"), self.facts))
        known = self.world.known_domain
        for seed in range(self.config.cdi.prior_episodes):
            obs, _ = env.reset(seed=seed)
            plan = self._plan_in(known, self.facts(obs))
            if plan is None:
                raise InputError("the task has no plan in the known domain in the base world")
            steps = [self.executor(a) for a in plan]
            run_plan(env, steps, self.facts, goal=self.world.task.goal, obs=obs)
        env.pop(close=True)
        return list(env.entries)

    # -- the task -----------------------------------------------------------------------

    def _problem(self, state: State, domain: Domain) -> Problem:
        constants = dict(domain.constants)
        task = self.world.task
        types = self.world.object_types
        goal_objects = {o for a in task.goal.atoms() for o in a.args}
        objects = {o for o in types if o in state.objects()} | goal_objects
        return Problem.build(
            "task",
            domain.name,
            [(o, types.get(o, "object")) for o in sorted(objects) if o not in constants],
            State(state.facts),
            task.goal,
        )

    def _plan_in(self, domain: Domain, state: State) -> tuple[Atom, ...] | None:
        result = self.planner(domain, self._problem(state, domain))
        return tuple(result.steps) if result.found else None

    def plan(self, state: State) -> tuple[Atom, ...] | None:
        """Return a plan of the task from ``state`` in the agent's domain (``None``: none)."""
        return self._plan_in(self.knowledge.domain, state)

    def executor(self, action: Atom) -> Executor:
        """Return a plan step's executor: learned, a repair's original grounding, the world's.

        :raises InputError: the world has no executor for it.
        """
        if action.name in self.knowledge.learned:
            return self.knowledge.learned[action.name]
        origin = self.knowledge.repairs.get(action.name)  # a repair: its original grounding
        if origin is None:
            ex = self.world.executor(action)
        elif origin.startswith("("):
            ex = self.world.executor(parse_atom(origin))
        else:  # an operator name (knowledge saved before the grounding was kept)
            ex = self.world.executor(Atom(origin, action.args))
        if ex is None:
            raise InputError(f"no executor for {action}: the domain's operator has none")
        return ex

    def first_failure(self, seed: int = 0) -> Failure | None:
        """Run the task's plan once from ``reset(seed)``, learning nothing; return its failure.

        ``None``: the plan succeeded (or the task has no plan). The baselines that learn from
        the failure states without Algorithm 2 start here (:mod:`cdi_rl.experiments.bridge`).
        """
        env = self.world.make_env()
        obs, _ = env.reset(seed=seed)
        plan = self.plan(self.detector(obs))
        for i, action in enumerate(plan or ()):
            result = execute(env, self.executor(action), obs, self.detector)
            if not result.success:
                env.close()
                return Failure(tuple(plan or ()), i, result)
            obs = result.obs
        env.close()
        return None

    def run(self, seed: int = 0, *, learn: bool = True) -> HybridResult:
        """Run the task once from ``reset(seed)``; learn on failures when ``learn``."""
        goal = self.world.task.goal
        env = self.world.make_env()
        obs, _ = env.reset(seed=seed)
        records: list[StepRecord] = []
        found: list[Discovery] = []
        state = self.detector(obs)
        plan = self.plan(state)
        if plan is None:
            plan = self.plan(self.stated_init)
            if plan is None:
                return HybridResult(False, (), (), "the task has no plan in the known domain")
            self.log.append("no plan from the perceived state: planning from the stated task")
        for _ in range(MAX_REPLANS):
            if goal(state):
                break
            failure: tuple[int, ExecutionResult] | None = None
            for i, action in enumerate(plan):
                result = execute(env, self.executor(action), obs, self.detector)
                records.append(StepRecord(str(action), result.status, result.steps))
                obs, state = result.obs, result.end
                if not result.success:
                    failure = (i, result)
                    break
            if failure is None:
                break
            if not learn:
                return HybridResult(False, tuple(records), tuple(found), "a step failed")
            i, result = failure
            discovery = self._discover(plan, i, result)
            found.append(discovery)
            if discovery.operator is None:
                return HybridResult(False, tuple(records), tuple(found), self._why(discovery))
            obs, _ = env.reset(options={"snapshot": result.snapshot})
            ex = self.knowledge.learned[discovery.operator.name]
            done = execute(env, ex, obs, self.detector)
            records.append(StepRecord(str(ex.action or ex.name), done.status, done.steps))
            obs, state = done.obs, done.end
            nxt = self.plan(state) if done.success else None
            if nxt is None:
                why = (
                    "no plan after discovery" if done.success else "the discovered executor failed"
                )
                return HybridResult(False, tuple(records), tuple(found), why)
            plan = nxt
        success = goal(state)
        return HybridResult(
            success, tuple(records), tuple(found), "" if success else "goal not reached"
        )

    def _why(self, discovery: Discovery) -> str:
        """Say why CDI returned no operator."""
        if discovery.imagined:
            return f"no operator for {discovery.failed} within {discovery.steps} steps"
        folder = self.files.folder(len(self.discoveries) - 1)
        where = f" (sigma_im: {folder}/imaginary.pddl)" if folder is not None else ""
        return (
            "the failed operator's effects are unreachable even in imagination: "
            f"no imaginary plan in {discovery.steps} steps{where}"
        )

    def _stretch_ipt(
        self,
        plan: tuple[Atom, ...],
        i: int,
        result: ExecutionResult,
        env: gym.Env[np.ndarray, np.ndarray],
    ) -> StretchIPT:
        failed = plan[i]
        goal = regress(self.knowledge.domain, failed, plan[i + 1 :], self.world.task.goal)
        obs, _ = env.reset(options={"snapshot": result.snapshot})
        return StretchIPT(
            failed=failed,
            status=result.status,
            start=result.start,
            snapshot=result.snapshot,
            goal=goal,
            rest=plan[i + 1 :],
            origin=np.asarray(obs, dtype=np.float64),
        )

    def _discover(self, plan: tuple[Atom, ...], i: int, result: ExecutionResult) -> Discovery:
        ipt = self._stretch_ipt(plan, i, result, self.world.make_env())
        entries = self.prior()
        n = len(self.discoveries)
        discovery = discover(
            ipt,
            self.world,
            self.knowledge.domain,
            self.config,
            planner=self.planner,
            prior=Prior(entries=tuple(entries)),
            executor=self.executor(ipt.failed),
            constrain_failed=result.status != "not_applicable",
            observer=self.files.observer(n),
            pool=self.failure_pool(plan, i, result),
        )
        self.discoveries.append(discovery)
        if discovery.operator is not None:
            self._learn(ipt.failed, result, discovery)
        self.files.write_discovery(n, ipt, discovery)
        return discovery

    def failure_pool(
        self, plan: tuple[Atom, ...], i: int, result: ExecutionResult
    ) -> FailurePool | None:
        """Return the failure states to train from and the held-out ones (``[task] pool``).

        Other episodes of the world, run with the same plan, that fail at the same step in the
        same way from a state with the same facts (Sample_state).
        """
        c = self.config.task
        if c.pool == 0 and c.held_out == 0:
            return None
        steps = [self.executor(a) for a in plan]
        env = self.world.make_env()
        pool = sample_pool(
            env, steps, i, self.detector, c, facts=result.start.facts, status=result.status
        )
        env.close()
        self.log.append(
            f"{plan[i]}: {len(pool.train)} training and {len(pool.held_out)} held-out failure "
            f"states ({pool.skipped} episodes skipped)"
        )
        return pool

    def _learn(self, failed: Atom, result: ExecutionResult, discovery: Discovery) -> None:
        """Add the discovered operator, its executor and the confirmed repair to the knowledge."""
        operator = discovery.operator
        if operator is None:
            return
        types = self.world.object_types
        ex = Executor(
            operator.name,
            discovery.initiation,
            discovery.policy,
            discovery.termination,
            self.config.task.horizon,
            Atom(operator.name),
            discovery.policy.start,
        )
        ruled_out = failed if result.status != "not_applicable" else None
        self.knowledge.add(ruled_out, operator, ex, types)
        if discovery.repair is not None:
            self.knowledge.add_repair(discovery.repair, str(failed), types)
