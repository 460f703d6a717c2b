"""Hybrid planning and learning (the paper's Algorithm 1), and the agent's persistent knowledge.

:class:`HybridAgent` plans the task in its known domain (ENHSP), executes each step with its
executor and watches two failures: an executor that does not reach its termination test (its
operator's effects) within its budget, or one whose initiation test is false where the plan
expected it to hold. On a failure it builds the Stretch-IPT (:class:`~cdi_rl.cdi.StretchIPT`:
``o_f``, ``s_f`` and the world's snapshot there, ``β`` = ``o_f``'s effects plus what the rest of
the plan needs of the state after it, by regression), calls Curiosity-Driven Imagination
(:func:`~cdi_rl.cdi.discover`), restores ``s_f``, executes the discovered operator's executor and
re-plans the rest. Nothing here is specific to a novelty: failure detection, the constraint on
``o_f`` and ``β`` come from the domain and the executors' tests.

:class:`Knowledge` is what the agent keeps: its domain (the known one with the failed groundings
ruled out, plus every discovered operator) and the discovered executors (policy, machine,
tests), saved in a folder so that the next run of the same world plans with them and succeeds
without learning.
"""

from __future__ import annotations

import json
import shutil
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

import numpy as np

from cdi_plan.domain import Domain, Operator, ground
from cdi_plan.exceptions import InputError
from cdi_plan.io.pddl_read import read_domain, read_problem
from cdi_plan.io.pddl_write import write_domain
from cdi_plan.learn import constrain
from cdi_plan.model import Atom, State, parse_atom
from cdi_plan.problem import Goal, Problem
from cdi_rl.cdi import Discovery, LearnedPolicy, StretchIPT, discover
from cdi_rl.configs import TrainConfig
from cdi_rl.envs import Detector, base_executors, make_world, run_plan
from cdi_rl.envs.executors import ExecutionResult, Executor, execute
from cdi_rl.envs.layout import WorldConfig
from cdi_rl.envs.operators import Condition
from cdi_rl.envs.oracles import base_plan
from cdi_rl.envs.recording import OBJECT_TYPES
from cdi_rl.experience import Entry, Experience

__all__ = [
    "DEFAULT_DOMAIN",
    "TASK_GOAL",
    "HybridAgent",
    "HybridResult",
    "Knowledge",
    "StepRecord",
    "regress",
]

DEFAULT_DOMAIN = Path(__file__).resolve().parents[1] / "domains" / "pickplace.pddl"
"""The known domain of the pick-and-place worlds."""
DEFAULT_PROBLEM = Path(__file__).resolve().parents[1] / "problems" / "pickplace.pddl"
"""The task as stated: its initial state is what the agent believes when perception shows no
plan (e.g. in the dark)."""
TASK_GOAL = Goal(frozenset({Atom("at", ("can", "drop_bin"))}))
"""The task: the can in the drop bin."""


def _ground(op: Operator, action: Atom) -> tuple[frozenset[Atom], ...]:
    b = op.binding(action.args)
    pre = frozenset(ground(a, b) for a in op.precondition)
    neg = frozenset(ground(a, b) for a in op.negative_precondition)
    add = frozenset(ground(a, b) for a in op.add)
    delete = frozenset(ground(a, b) for a in op.delete) - add
    return pre, neg, add, delete


def regress(domain: Domain, failed: Atom, rest: tuple[Atom, ...], goal: Goal) -> Condition:
    """Return ``β`` for ``failed``: its effects and what ``rest`` needs to reach ``goal``."""
    need, forbid = set(goal.positive), set(goal.negative)
    for action in reversed(rest):
        pre, neg, add, delete = _ground(domain.operator(action.name), action)
        need = (need - add) | pre
        forbid = (forbid - delete) | neg
    _, _, add, delete = _ground(domain.operator(failed.name), failed)
    positive = add | (need - delete)
    negative = delete | (forbid - add)
    return Condition(frozenset(positive), frozenset(negative - positive))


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


@dataclass
class Knowledge:
    """The agent's domain and its learned executors.

    :ivar domain: the known domain with failed groundings ruled out and discovered operators.
    :ivar learned: discovered operator name -> its executor.
    :ivar repairs: repaired operator name (a failed grounding with the preconditions it was
        found to need, ``reach_drop-if-not-locked-door``) -> the known operator whose executor
        runs it.
    """

    domain: Domain
    learned: dict[str, Executor] = field(default_factory=dict)
    repairs: dict[str, str] = field(default_factory=dict)

    def add(self, failed: Atom | None, operator: Operator, executor: Executor | None) -> None:
        """Add a discovered operator (ruling the failed grounding out when given).

        :param executor: its executor (``None``: one the agent already has, see
            :meth:`add_repair`).
        """
        domain = self.domain
        if failed is not None:
            domain = constrain(domain, failed, OBJECT_TYPES)
        constants = dict(domain.constants)
        for obj in operator.constants():
            constants.setdefault(obj, OBJECT_TYPES.get(obj, "object"))
        ops = [o for o in domain.operators if o.name != operator.name] + [operator]
        self.domain = Domain(
            domain.name,
            domain.types,
            domain.predicates,
            domain.functions,
            tuple(sorted(constants.items())),
            tuple(sorted(ops, key=lambda o: o.name)),
        )
        if executor is not None:
            self.learned[operator.name] = executor

    def add_repair(self, operator: Operator, origin: str) -> None:
        """Add a repaired grounding, run by the executor of the known operator ``origin``."""
        self.add(None, operator, None)
        self.repairs[operator.name] = origin

    def save(self, folder: Path) -> None:
        """Write ``domain.pddl``, ``repairs.json`` and one sub-folder per learned executor."""
        folder.mkdir(parents=True, exist_ok=True)
        write_domain(folder / "domain.pddl", self.domain)
        if self.repairs:
            text = json.dumps(self.repairs, indent=1, sort_keys=True) + "\n"
            (folder / "repairs.json").write_text(text, "utf-8")
        for name, ex in self.learned.items():
            policy = ex.policy
            if not isinstance(policy, LearnedPolicy):
                continue  # a scripted executor: the code that made it makes it again
            sub = folder / "executors" / name
            sub.mkdir(parents=True, exist_ok=True)
            policy.model.save(sub / "policy.zip")
            from cdi_rl.rm_io import write_json

            write_json(sub / "machine.json", policy.machine)
            meta = {
                "name": name,
                "initiation": _cond_json(ex.initiation),
                "termination": _cond_json(ex.termination),
                "budget": ex.budget,
                "slots": policy.slots,
            }
            (sub / "executor.json").write_text(json.dumps(meta, indent=1) + "\n", "utf-8")

    @classmethod
    def load(cls, folder: Path, detector: Any) -> Knowledge:
        """Read a folder written by :meth:`save`.

        :raises InputError: the folder has no ``domain.pddl``.
        """
        if not (folder / "domain.pddl").exists():
            raise InputError(f"{folder}: no domain.pddl (not a knowledge folder)")
        from stable_baselines3 import SAC

        from cdi_rl.rm_io import read_json

        knowledge = cls(read_domain(folder / "domain.pddl"))
        if (folder / "repairs.json").exists():
            knowledge.repairs = dict(json.loads((folder / "repairs.json").read_text("utf-8")))
        for sub in (
            sorted((folder / "executors").glob("*")) if (folder / "executors").exists() else []
        ):
            meta = json.loads((sub / "executor.json").read_text("utf-8"))
            machine = read_json(sub / "machine.json")
            model = SAC.load(sub / "policy.zip", device="cpu")
            policy = LearnedPolicy(model, machine, int(meta["slots"]), detector)
            knowledge.learned[meta["name"]] = Executor(
                meta["name"],
                _cond_from(meta["initiation"]),
                policy,
                _cond_from(meta["termination"]),
                int(meta["budget"]),
                Atom(meta["name"]),
                policy.start,
            )
        return knowledge


def _cond_json(cond: Any) -> dict[str, list[str]]:
    if not isinstance(cond, Condition):
        raise TypeError("only Condition tests can be saved")
    return {
        "positive": sorted(map(str, cond.positive)),
        "negative": sorted(map(str, cond.negative)),
    }


def _cond_from(data: Mapping[str, list[str]]) -> Condition:
    return Condition(
        frozenset(parse_atom(a) for a in data["positive"]),
        frozenset(parse_atom(a) for a in data["negative"]),
    )


class HybridAgent:
    """Plan, execute, detect failures, discover operators (see the module docstring).

    :param config: the learning configuration (``[task] world/novelty/horizon``, SAC, ICM,
        rewards, ``[cdi]``); ``steps`` is the budget of each CDI run.
    :param knowledge: the agent's knowledge (default: the known domain alone).
    :param out: the folder CDI runs write to (``cdi-<n>/``), or ``None``.
    :param progress: a stream for the live display.
    """

    def __init__(
        self,
        config: TrainConfig,
        knowledge: Knowledge | None = None,
        *,
        out: Path | None = None,
        progress: IO[str] | None = None,
        planner: Any = None,
    ) -> None:
        self.config = config
        self.world, self.novelty = config.task.world, config.task.novelty
        probe = make_world(self.world, self.novelty)
        base = probe.unwrapped
        self.world_config = getattr(base, "world_config", None) or WorldConfig()
        self.controllers = base.controllers() if hasattr(base, "controllers") else None
        probe.close()
        self.detector = Detector(world=self.world_config)
        self.facts = Detector(world=self.world_config, config=_facts_only())
        known = read_domain(DEFAULT_DOMAIN)
        self.knowledge = knowledge or Knowledge(known)
        for ex in self.knowledge.learned.values():
            if isinstance(ex.policy, LearnedPolicy):
                ex.policy.detector = self.facts  # this world's detector
        self.stated_init = State(read_problem(DEFAULT_PROBLEM, known).init.facts)
        self.base = base_executors(self.controllers)
        self.out, self.progress = out, progress
        self.planner = planner or _default_planner(config)
        self.discoveries: list[Discovery] = []
        self.log: list[str] = []

    # -- prior experience ---------------------------------------------------------------

    def prior(self) -> list[Entry]:
        """Return the entries of the experience before the novelty, for waypoints.

        That experience is the base plan run in the base world: where the known operators'
        effects were first reached. Its transitions are not given to ``sigma_im``: pieces of
        the base world's runs would be imagined to work in the new one.
        """
        env = Experience(make_world(self.world, "base").unwrapped, self.facts)
        for seed in range(self.config.cdi.prior_episodes):
            run_plan(env, base_plan(self.controllers), self.facts, seed=seed)
        env.pop(close=True)
        return list(env.entries)

    # -- the task -----------------------------------------------------------------------

    def _problem(self, state: State, domain: Domain) -> Problem:
        constants = dict(domain.constants)
        goal_objects = {o for a in TASK_GOAL.atoms() for o in a.args}
        objects = {o for o in OBJECT_TYPES if o in state.objects()} | goal_objects
        return Problem.build(
            "task",
            domain.name,
            [(o, OBJECT_TYPES[o]) for o in sorted(objects) if o not in constants],
            State(state.facts),
            TASK_GOAL,
        )

    def _plan(self, state: State) -> tuple[Atom, ...] | None:
        domain = self.knowledge.domain
        result = self.planner(domain, self._problem(state, domain))
        return tuple(result.steps) if result.found else None

    def _executor(self, action: Atom) -> Executor:
        if action.name in self.knowledge.learned:
            return self.knowledge.learned[action.name]
        ex = self.base.get(self.knowledge.repairs.get(action.name, action.name))
        if ex is None:
            raise InputError(f"no executor for {action}: the domain's operator has none")
        return ex

    def run(self, seed: int = 0, *, learn: bool = True) -> HybridResult:
        """Run the task once from ``reset(seed)``; learn on failures when ``learn``."""
        env = make_world(self.world, self.novelty).unwrapped
        obs, _ = env.reset(seed=seed)
        records: list[StepRecord] = []
        found: list[Discovery] = []
        state = self.detector(obs)
        plan = self._plan(state)
        if plan is None:
            plan = self._plan(self.stated_init)
            if plan is None:
                return HybridResult(False, (), (), "the task has no plan in the known domain")
            self.log.append("no plan from the perceived state: planning from the stated task")
        for _ in range(8):  # re-plans after discoveries
            if TASK_GOAL.satisfied(state):
                break
            failure: tuple[int, ExecutionResult] | None = None
            for i, action in enumerate(plan):
                result = execute(env, self._executor(action), obs, self.detector)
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
            nxt = self._plan(state) if done.success else None
            if nxt is None:
                why = (
                    "no plan after discovery" if done.success else "the discovered executor failed"
                )
                return HybridResult(False, tuple(records), tuple(found), why)
            plan = nxt
        success = TASK_GOAL.satisfied(state)
        return HybridResult(
            success, tuple(records), tuple(found), "" if success else "goal not reached"
        )

    def _why(self, discovery: Discovery) -> str:
        """Say why CDI returned no operator."""
        if discovery.imagined:
            return f"no operator for {discovery.failed} within {discovery.steps} steps"
        where = ""
        if self.out is not None:
            where = f" (sigma_im: {self.out / f'cdi-{len(self.discoveries) - 1}'}/imaginary.pddl)"
        return (
            "the failed operator's effects are unreachable even in imagination: "
            f"no imaginary plan in {discovery.steps} steps{where}"
        )

    def _discover(self, plan: tuple[Atom, ...], i: int, result: ExecutionResult) -> Discovery:
        failed = plan[i]
        domain = self.knowledge.domain
        goal = regress(domain, failed, plan[i + 1 :], TASK_GOAL)
        env = make_world(self.world, self.novelty).unwrapped
        obs, _ = env.reset(options={"snapshot": result.snapshot})
        ipt = StretchIPT(
            failed,
            result.status,
            result.start,
            result.snapshot,
            goal,
            plan[i + 1 :],
            self.world,
            self.novelty,
            np.asarray(obs, dtype=np.float64),
        )
        entries = self.prior()
        n = len(self.discoveries)
        folder = self.out / f"cdi-{n}" if self.out is not None else None
        record = None
        if folder is not None:
            if folder.exists():
                shutil.rmtree(folder)
            folder.mkdir(parents=True)
            record = (folder / "transitions.jsonl").open("w", encoding="utf-8")
        try:
            discovery = discover(
                ipt,
                domain,
                self.config,
                make_world=lambda: make_world(self.world, self.novelty).unwrapped,
                detector=self.facts,
                object_types=OBJECT_TYPES,
                prior_entries=entries,
                planner=self.planner,
                progress=self.progress,
                record=record,
                constrain_failed=result.status != "not_applicable",
                controllers=self.controllers,
                csv_path=folder / "eval.csv" if folder is not None else None,
                executor=self._executor(ipt.failed),
            )
        finally:
            if record is not None:
                record.close()
        self.discoveries.append(discovery)
        if discovery.operator is not None:
            policy = discovery.policy
            ex = Executor(
                discovery.operator.name,
                discovery.initiation,
                policy,
                discovery.termination,
                self.config.task.horizon,
                Atom(discovery.operator.name),
                policy.start,
            )
            self.knowledge.add(
                failed if result.status != "not_applicable" else None, discovery.operator, ex
            )
            if discovery.repair is not None:
                self.knowledge.add_repair(discovery.repair, failed.name)
        if folder is not None:
            _write_discovery(folder, ipt, discovery)
        return discovery


def _write_discovery(folder: Path, ipt: StretchIPT, d: Discovery) -> None:
    from cdi_plan.io.pddl_write import domain_to_text
    from cdi_rl.cdi import write_rows
    from cdi_rl.rm_io import write_json

    write_rows(folder / "eval.csv", d.rows)
    d.imaginary.write(folder / "imaginary.pddl")
    write_json(folder / "machine.json", d.plan.machine)
    info = {
        "failed": str(ipt.failed),
        "status": ipt.status,
        "failure_state": sorted(map(str, ipt.start.facts)),
        "beta": _cond_json(ipt.goal),
        "found": d.found,
        "steps": d.steps,
        "success_rate": d.success_rate,
        "imaginary_plan": [str(a) for a in d.plan.steps],
        "log": list(d.log),
        "hypotheses": [
            {
                "literal": ("" if h.literal[1] else "not ") + str(h.literal[0]),
                "confirmed": h.confirmed,
            }
            for h in d.imaginary.hypotheses()
        ],
    }
    for key, op in (("operator", d.operator), ("repair", d.repair)):
        if op is not None:
            info[key] = domain_to_text(Domain("discovered", (), (), (), (), (op,)))
    (folder / "discovery.json").write_text(json.dumps(info, indent=1) + "\n", "utf-8")


def _facts_only() -> Any:
    from cdi_rl.envs.detector import DetectorConfig

    return DetectorConfig(fluents=False)


def _default_planner(config: TrainConfig) -> Any:
    from cdi_plan.planning.cache import PlanCache
    from cdi_plan.planning.planner import Planner, PlannerConfig
    from cdi_plan.planning.result import PlanResult, PlanStatus

    c = config.cdi
    cache = PlanCache()
    planner = Planner(PlannerConfig(c.planner, c.planner_timeout), cache=cache)
    if not c.planner_fallback or c.planner_fallback == c.planner:
        return planner.plan
    fallback = Planner(PlannerConfig(c.planner_fallback, c.planner_timeout), cache=cache)

    def plan(domain: Domain, problem: Problem) -> PlanResult:
        result = planner.plan(domain, problem)
        if result.status is PlanStatus.TIMEOUT:
            return fallback.plan(domain, problem)
        return result

    return plan
