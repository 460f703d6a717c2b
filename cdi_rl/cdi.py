"""Curiosity-Driven Imagination (the paper's Algorithm 2): learn the operator a novelty broke.

Given a Stretch-IPT (:class:`StretchIPT`: the failed grounding ``o_f``, the failure state
``s_f`` with the world's snapshot there, and ``β``, the condition ``o_f`` should have
established), :func:`discover`

1. initialises a SAC policy (``[sac]``), an ICM (``[icm]``) and the imaginary domain
   ``sigma_im`` (:class:`~cdi_plan.imaginary.ImaginaryDomain`) from the known domain, with the
   prior experience ``T_k`` (the base plan run in the base world) and ``o_f`` constrained: its
   grounding is ruled out and, with ``[cdi] hypotheses``, offered back under each imagined
   repair (``o_f`` plus one literal false in ``s_f``, see :mod:`cdi_plan.hypotheses`);
2. runs episodes that all start in ``s_f`` (``I``; the world's snapshot) and end on ``β``, the
   horizon, or a dead machine state. On the re-planning schedule ``f_p`` (and when ``sigma_im``
   changed while no plan was found) it plans from ``s_f`` to ``β`` in ``sigma_im`` with ENHSP,
   turns the plan's symbolic trace into a reward machine and installs it; without a plan the
   machine has the one checkpoint ``β``. SAC learns from the machine's reward when a
   transition reaches the next checkpoint and from the ICM's curiosity otherwise (``[rewards]
   combine = "paper"``), relabelled counterfactually, with a dense potential towards each
   checkpoint's waypoint learned from experience (:mod:`cdi_rl.experience`);
3. tests the imagined repairs: when an episode first reaches a state where a repair's
   preconditions hold (``s_f``'s failed operator plus its literal), the world is snapshotted
   there and, at the episode's end, ``o_f``'s own executor is run from it on a copy of the
   world: a success confirms the repair, a failure refutes it (``sigma_im`` keeps only the
   repairs false there too); the test steps count towards the budget. Once a repair is
   confirmed, ``β`` becomes its preconditions (``[cdi] delegate_repairs``): the policy learns
   to bring the world there and ``o_f``'s executor does the rest;
4. after each episode adds its symbolic transitions to ``T_k`` and ``sigma_im`` (the operator
   learner), applies the θ cost rule to the operators of the current plan from the episode's
   return, and (inside SAC's updates) trains the ICM;
5. every ``[eval] every`` steps runs the deterministic policy; once its success rate reaches
   ``[cdi] eta`` it abstracts ``x = <I, pi, β>`` into ``o_discovery`` (preconditions: the
   facts of ``s_f``; effects: ``β`` against ``s_f``) and returns it as a :class:`Discovery`.

Needs torch and stable-baselines3 (the ``rl`` extra) and Java for ENHSP (the ``planner`` extra).
"""

from __future__ import annotations

import csv
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from fractions import Fraction
from itertools import pairwise
from pathlib import Path
from typing import IO, Any

import gymnasium as gym
import numpy as np
import torch
from gymnasium.wrappers import TimeLimit
from stable_baselines3 import SAC
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.utils import set_random_seed

from cdi_plan.domain import Domain, Operator
from cdi_plan.imagine.costs import CostRule, CostRuleConfig, ReplanSchedule
from cdi_plan.imagine.domain import ImaginaryConfig, ImaginaryDomain
from cdi_plan.imagine.hypotheses import literal_name
from cdi_plan.io.transitions import transition_to_json
from cdi_plan.model import Atom, State, Transition
from cdi_plan.problem import Goal, Problem
from cdi_rl.agent import sac_kwargs
from cdi_rl.buffers import MachineReplayBuffer
from cdi_rl.configs import TrainConfig
from cdi_rl.curiosity import Curiosity
from cdi_rl.envs.executors import Executor, execute
from cdi_rl.envs.observation import field_slice
from cdi_rl.envs.operators import Condition
from cdi_rl.experience import Episode, Experience, Waypoints
from cdi_rl.reward_machine import RewardConfig, RewardMachine
from cdi_rl.sample_rewards import DenseWaypoints, SampleRewards
from cdi_rl.task import EnvTermination, ResetInto, TaskSuccess
from cdi_rl.train_callbacks import EVAL_FIELDS, evaluate
from cdi_rl.wrappers import RewardMachineWrapper

__all__ = [
    "ADAPT_FIELDS",
    "Discovery",
    "ImaginedPlan",
    "LearnedPolicy",
    "StretchIPT",
    "discover",
]

ADAPT_FIELDS = (*EVAL_FIELDS[: EVAL_FIELDS.index("train_success") + 1],
                "learned_operators", "plan", "wall_s")  # fmt: skip
"""Columns of ``eval.csv`` of an adaptation: the training run's first ones, then its own."""


@dataclass(frozen=True, slots=True)
class StretchIPT:
    """What Algorithm 1 hands to CDI when an executor fails.

    :ivar failed: the failed grounding ``o_f``, e.g. ``reach_drop(gripper,can,pick_bin,drop_bin)``.
    :ivar status: how its executor failed (``timeout``, ``not_applicable``, ``wrong_effects``).
    :ivar start: the failure state ``s_f`` as the detector saw it.
    :ivar snapshot: the world's snapshot at ``s_f`` (episodes reset into it).
    :ivar goal: ``β``: ``o_f``'s effects and what the rest of the plan needs of them.
    :ivar rest: the plan's steps after ``o_f``.
    :ivar world: the world's registry name.
    :ivar novelty: the novelty the world was made with (for making more copies of it).
    :ivar origin: the observation at ``s_f``.
    """

    failed: Atom
    status: str
    start: State
    snapshot: Any
    goal: Condition
    rest: tuple[Atom, ...]
    world: str
    novelty: str
    origin: np.ndarray = field(repr=False, compare=False)


@dataclass(frozen=True, slots=True)
class ImaginedPlan:
    """An imaginary plan from ``s_f`` and the machine built from it.

    :ivar steps: the plan's actions (empty: no plan, the machine has the one checkpoint ``β``).
    :ivar trace: the symbolic states from ``s_f`` (facts only), one more than ``steps``.
    :ivar machine: the reward machine.
    :ivar waypoints: the dense potential's waypoints.
    """

    steps: tuple[Atom, ...]
    trace: tuple[State, ...]
    machine: RewardMachine
    waypoints: DenseWaypoints

    def text(self) -> str:
        """Return the plan as ``a1 -> a2`` (``(none)`` without one)."""
        return " -> ".join(str(a) for a in self.steps) or "(none)"


class LearnedPolicy:
    """``π`` of ``o_discovery``: the SAC policy with the reward machine it was trained with.

    The policy reads the machine's one-hot, so it tracks the machine along a run: :meth:`start`
    puts it in its initial state, each call steps it on the observation's symbolic state.
    """

    def __init__(self, model: Any, machine: RewardMachine, slots: int, detector: Any) -> None:
        self.model, self.machine, self.slots, self.detector = model, machine, slots, detector
        self._state = machine.initial
        self._first = True

    def start(self) -> None:
        """Begin a run."""
        self._state, self._first = self.machine.initial, True

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        """Return the deterministic action for ``obs``."""
        if self._first:
            self._first = False
        else:
            self._state, _ = self.machine.step(self._state, self.detector(obs))
        one_hot = np.zeros(self.slots, dtype=np.float32)
        one_hot[self._state] = 1.0
        flat = np.concatenate([np.asarray(obs, dtype=np.float32).reshape(-1), one_hot])
        action, _ = self.model.predict(flat, deterministic=True)
        return np.asarray(action)


@dataclass(frozen=True, slots=True)
class Discovery:
    """The outcome of CDI.

    :ivar operator: ``o_discovery`` (ground: its objects are domain constants), or ``None``
        when the budget ran out first.
    :ivar initiation: ``I`` (the facts of ``s_f``).
    :ivar termination: ``β``.
    :ivar policy: ``π``.
    :ivar steps: env steps taken (``T_adapt`` when it succeeded).
    :ivar success_rate: the last evaluation's success rate.
    :ivar plan: the last imaginary plan.
    :ivar imaginary: the imaginary domain at the end.
    :ivar rows: the evaluation rows (``ADAPT_FIELDS``).
    :ivar mean_length: mean steps of the policy's successful evaluation runs.
    :ivar imagined: whether some imaginary plan was found on the way.
    :ivar failed: the failed grounding ``o_f``.
    :ivar log: what the loop decided on the way (failed imagined steps, dearer hypotheses,
        repair tests, planner trouble), one line each.
    :ivar repair: the confirmed repair of ``o_f`` (its grounding with the literals it needs,
        run by ``o_f``'s executor) when ``o_discovery`` only brings the world to its
        preconditions (``[cdi] delegate_repairs``); ``None`` otherwise.
    """

    operator: Operator | None
    initiation: Condition
    termination: Condition
    policy: LearnedPolicy
    steps: int
    success_rate: float
    plan: ImaginedPlan
    imaginary: ImaginaryDomain = field(repr=False)
    rows: tuple[dict[str, Any], ...] = field(repr=False)
    mean_length: float = 0.0
    imagined: bool = False
    failed: Atom | None = None
    log: tuple[str, ...] = ()
    repair: Operator | None = None

    @property
    def found(self) -> bool:
        """Return whether an operator was discovered."""
        return self.operator is not None


def _exact(value: float) -> Fraction:
    """Return the decimal a config float was written as (``1.05`` is ``21/20``)."""
    return Fraction(str(value))


def _goal_state(ipt: StretchIPT) -> State:
    return State((ipt.start.facts - ipt.goal.negative) | ipt.goal.positive)


class RepairTests:
    """Test imagined repairs by running ``o_f``'s executor where they hold.

    :param imaginary: ``sigma_im`` (its hypotheses are tested, its failures recorded).
    :param failed: ``o_f``.
    :param executor: ``o_f``'s executor (its budget bounds a test).
    :param make_world: builds a copy of the world (unwrapped) to test in.
    :param detector: observation -> symbolic state.
    :param snapshot: returns the training world's snapshot now.
    """

    def __init__(
        self,
        imaginary: ImaginaryDomain,
        failed: Atom,
        executor: Executor,
        make_world: Callable[[], gym.Env[Any, Any]],
        detector: Any,
        snapshot: Callable[[], Any],
    ) -> None:
        self.imaginary, self.failed, self.executor = imaginary, failed, executor
        self.make_world, self.detector, self.snapshot = make_world, detector, snapshot
        self.pending: dict[str, Any] = {}
        self.tested: set[str] = set()
        self.steps = 0
        """Env steps the tests took (not yet handed to the step count)."""
        self.total = 0
        """Env steps all tests took."""
        self.log: list[str] = []
        self._world: gym.Env[Any, Any] | None = None
        self._ops: tuple[int, list[Operator]] = (-1, [])

    def _untested(self) -> list[Operator]:
        version = self.imaginary.version
        if self._ops[0] != version:
            ops = [op for h, op in self.imaginary.hypothesis_operators() if not h.confirmed]
            self._ops = (version, ops)
        return [op for op in self._ops[1] if op.name not in self.tested]

    def watch(self, facts: frozenset[Atom]) -> None:
        """Snapshot the world where an untested repair's preconditions first hold."""
        state = State(facts)
        for op in self._untested():
            if op.name not in self.pending and op.applicable(state, ()):
                self.pending[op.name] = self.snapshot()

    def run(self, budget: int) -> list[Transition]:
        """Run the pending tests that fit in ``budget`` env steps; return what they experienced.

        A test needs the executor's whole budget to be conclusive; one that does not fit waits.
        """
        out: list[Transition] = []
        for name, snap in list(self.pending.items()):
            if budget < self.executor.budget:
                break
            del self.pending[name]
            self.tested.add(name)
            if self._world is None:
                self._world = self.make_world()
            obs, _ = self._world.reset(options={"snapshot": snap})
            result = execute(self._world, self.executor, obs, self.detector)
            self.steps += result.steps
            self.total += result.steps
            budget -= result.steps
            start, end = State(result.start.facts), State(result.end.facts)
            if result.status == "success":
                out.append(Transition(start, end, cost=max(result.steps, 1), episode="test"))
                self.log.append(f"{name}: {self.failed} worked there: confirmed")
            elif result.status in ("timeout", "episode_end"):
                self.imaginary.fail(self.failed, start)
                out.append(Transition(start, end, self.failed, success=False, episode="test"))
                self.log.append(f"{name}: {self.failed} failed there too: refuted")
        return out

    def take_steps(self) -> int:
        """Return the test steps since the last call."""
        steps, self.steps = self.steps, 0
        return steps


class _Loop:
    """The state of one CDI run (Algorithm 2's loop body, called at episode ends)."""

    def __init__(
        self,
        ipt: StretchIPT,
        known: Domain,
        config: TrainConfig,
        object_types: Mapping[str, str],
        prior: Iterable[Transition],
        experience: Experience,
        planner: Callable[[Domain, Problem], Any],
        constrain_failed: bool = True,
    ) -> None:
        c = config.cdi
        self.tests: RepairTests | None = None
        self.repair: Operator | None = None
        """The confirmed repair of ``o_f`` once learning was delegated to it (``[cdi]
        delegate_repairs``): ``β`` is then its preconditions."""
        self.ipt, self.config, self.experience = ipt, config, experience
        self.object_types = dict(object_types)
        self.imaginary = ImaginaryDomain(
            known, ImaginaryConfig(hypotheses=c.hypotheses), object_types=self.object_types
        )
        self.imaginary.observe_all(prior)  # empty unless given: base-world segments mislead
        if constrain_failed:
            self.imaginary.fail(ipt.failed, State(ipt.start.facts))
        self.costs = CostRule(
            CostRuleConfig(theta=_exact(c.theta), window=c.window, windows="disjoint")
        )
        self.cost_from = config.sac.learning_starts  # random actions say nothing of a plan
        """Loop steps after which episodes count for the cost rule and the attempts."""
        self.schedule = ReplanSchedule(base=_exact(c.replan_base), scale=_exact(c.replan_scale))
        self.planner = planner
        self.waypoints = Waypoints()
        self.episodes = 0
        self.successes: list[bool] = []
        self._planned_version = -1
        self._planned_step = 0
        self.steps = 0
        self.plan = self._machine(())
        self.log: list[str] = []
        self.recorded: list[Transition] = []
        self.attempts: dict[Atom, int] = {}
        self.ever_planned = False
        self.poke_steps = 0
        """Env steps of the landmark pokes (scripted, like the repair tests)."""

    # -- plans and machines -------------------------------------------------------------

    def problem(self, domain: Domain) -> Problem:
        """Return the imaginary problem: ``s_f`` to ``β`` over the objects seen."""
        constants = dict(domain.constants)
        seen = set(self.ipt.start.objects()) | {
            o for a in self.ipt.goal.positive | self.ipt.goal.negative for o in a.args
        }
        objects = [(o, self.object_types.get(o, "object")) for o in sorted(seen)]
        return Problem.build(
            "imagined",
            domain.name,
            [(o, t) for o, t in objects if o not in constants],
            State(self.ipt.start.facts),
            Goal(self.ipt.goal.positive, self.ipt.goal.negative),
        )

    def replan(self) -> bool:
        """Plan in ``sigma_im``; install the new machine if the plan changed."""
        domain = self.imaginary.domain()
        self._planned_version = self.imaginary.version
        self._planned_step = self.steps
        if self.config.rewards.machine == "goal":  # an ablation: the sparse β machine only
            return False
        result = self.planner(domain, self.problem(domain))
        if not result.found and result.status.value != "unsolvable":
            # a timeout or an engine error proves nothing: keep the current plan
            self.log.append(f"episode {self.episodes}: planner {result.status.value}: "
                            f"{result.message[:200]}")  # fmt: skip
            return False
        steps = tuple(result.steps) if result.found else ()
        self.ever_planned |= bool(steps)
        if result.found and len(steps) + 2 > self.config.cdi.slots:
            self.log.append(f"plan of {len(steps)} steps does not fit the machine: ignored")
            steps = ()
        trace = (State(self.ipt.start.facts), *(State(s.facts) for s in result.states))
        new = self._machine(steps, trace if steps else None)
        changed = new.steps != self.plan.steps or not steps
        self.plan = new
        return changed

    def _machine(
        self, steps: tuple[Atom, ...], trace: Sequence[State] | None = None
    ) -> ImaginedPlan:
        r = self.config.rewards
        pay = RewardConfig(checkpoint=r.checkpoint, goal=r.goal, step=r.step)
        if trace is None or not steps:
            trace = (State(self.ipt.start.facts), _goal_state(self.ipt))
        # keep what β needs and the whole plan keeps (holding the can), not every static atom
        # (a static ``locked(door)`` would make the trick a dead end)
        keep = frozenset.intersection(*(s.facts for s in trace)) & self.ipt.goal.positive
        machine = RewardMachine.from_plan(list(trace), config=pay, numeric="none", invariant=keep)
        pairs = [(b.facts - a.facts, a.facts - b.facts) for a, b in pairwise(trace)]
        pairs = [p for p in pairs if p[0] or p[1]] or [(frozenset(), frozenset())]
        points, legs, cols = self.waypoints.for_steps(
            self.experience.entries, pairs, self.ipt.origin
        )
        dense = DenseWaypoints(points, legs, cols[0], cols)
        return ImaginedPlan(steps, tuple(trace), machine, dense)

    # -- episode ends -------------------------------------------------------------------

    def take_test_steps(self) -> int:
        """Return the env steps the repair tests took since the last call."""
        return 0 if self.tests is None else self.tests.take_steps()

    def end_episodes(self, returns: Sequence[float]) -> bool:
        """Digest the finished episodes; return whether the machine changed."""
        finished = self.experience.pop()
        changed = False
        for i, episode in enumerate(finished):
            ret = returns[i] if i < len(returns) else 0.0
            changed |= self._end_episode(episode, ret)
        if self._run_tests() and self._delegate():
            changed |= self.replan()
        return changed

    def _run_tests(self) -> bool:
        """Run the pending repair tests that fit in the budget; return whether any ran."""
        if self.tests is None or not self.tests.pending:
            return False
        left = self.config.steps - self.steps - self.tests.total
        scripted = self.config.steps // 2 - self.poke_steps - self.tests.total
        tested = self.tests.run(min(left, scripted))  # scripted steps: half the budget at most
        self.imaginary.observe_all(t for t in tested if t.success)
        self.recorded.extend(tested)
        self.log.extend(f"episode {self.episodes}: {line}" for line in self.tests.log)
        self.tests.log.clear()
        return bool(tested)

    def _end_episode(self, episode: Episode, ret: float) -> bool:
        transitions = list(episode.transitions)
        success = bool(episode.states) and self.ipt.goal(State(episode.states[-1]))
        self.successes.append(success)
        composed = self._composed(episode) if success and self.repair is None else None
        if composed is not None:
            transitions.append(composed)
        self.imaginary.observe_all(transitions)
        self.recorded.extend(transitions)
        delegated = self._delegate()
        plan_ops = [a.name for a in self.plan.steps]
        if self.steps >= self.cost_from:
            update = self.costs.end_episode(ret, plan_ops)
            if update is not None and plan_ops:
                self.imaginary.scale(update.operators, update.factor)
        self.episodes += 1
        self.steps += episode.steps
        rejected = self._attempts(episode)
        gap = self.config.cdi.replan_on_change
        due = self.schedule.due(self.episodes) or rejected or delegated
        stale = (
            gap > 0
            and self.imaginary.version != self._planned_version
            and self.steps - self._planned_step >= gap
        )
        if due or stale:
            return self.replan()
        return False

    def _delegate(self) -> bool:
        """Once a repair of ``o_f`` is confirmed, learn only to reach its preconditions.

        The repair (``o_f``'s grounding plus the literals that held where it then worked) is
        executed by ``o_f``'s own executor, so the policy only has to bring the world there:
        ``β`` becomes the repair's preconditions. Returns whether that happened now.
        """
        if self.repair is not None or not self.config.cdi.delegate_repairs:
            return False
        confirmed = [
            (h, op)
            for h, op in self.imaginary.hypothesis_operators()
            if h.confirmed and h.action == self.ipt.failed
        ]
        if not confirmed:
            return False
        known = self.imaginary.known.operator(self.ipt.failed.name)
        first = confirmed[0][1]
        pre = frozenset().union(*(op.precondition for _, op in confirmed))
        neg = frozenset().union(*(op.negative_precondition for _, op in confirmed))
        name = f"{known.name}-if-" + "-and-".join(literal_name(h.literal) for h, _ in confirmed)
        self.repair = replace(first, name=name, precondition=pre, negative_precondition=neg,
                              cost=known.cost)  # fmt: skip
        self.ipt = replace(self.ipt, goal=Condition(pre, neg))
        self.log.append(
            f"episode {self.episodes}: {name} confirmed: learning to reach its preconditions, "
            f"{self.ipt.failed.name}'s executor does the rest"
        )
        return True

    def _attempts(self, episode: Episode) -> bool:
        """Count the steps spent on each imagined step; act on one tried too long.

        The machine is replayed on the episode's states: the step after the last checkpoint
        reached was being attempted from then on. A learned operator attempted for
        ``[cdi] patience`` steps in all without ever being achieved is recorded as failed in
        ``sigma_im`` (that grounding is excluded until some transition achieves its effects),
        as an executor failure would be; a hypothesis gets twice as dear (the policy may just
        not have learned it yet); a known operator is left to the θ rule.
        """
        steps = self.plan.steps
        patience = self.config.cdi.patience
        if not steps or patience <= 0 or self.steps < self.cost_from:
            return False  # random actions attempt nothing
        machine = self.plan.machine
        dist = machine.automaton.distances()
        d0 = dist[machine.initial] or 0
        u, reached, since = machine.initial, 0, 0
        for facts, t in zip(episode.states[1:], episode.times[1:], strict=True):
            u, _ = machine.step(u, State(facts))
            d = dist[u]
            if d is None:
                break
            if d0 - d > reached:
                reached, since = d0 - d, t
        for done in steps[:reached]:
            self.attempts.pop(done, None)
        if reached >= len(steps):
            return False
        action = steps[reached]
        self.attempts[action] = self.attempts.get(action, 0) + episode.steps - since
        if action.name in self.imaginary.known_names or self.attempts[action] < patience:
            return False
        del self.attempts[action]
        what = f"episode {self.episodes}: {action} attempted {patience}+ steps"
        hypothesis = self.imaginary.origin(action.name) != action.name
        if hypothesis or self.imaginary.experienced(action):
            # the policy may just not have learned it yet: make it dearer
            self.imaginary.scale([action.name], 2)
            self.log.append(f"{what}: x2")
            return True
        self.imaginary.fail(action)  # imagined only, never experienced: a generalisation
        if self._solvable():
            self.log.append(f"{what}: failed")
        else:  # excluding it leaves no plan at all: keep it, dearer
            self.imaginary.forgive(action)
            self.imaginary.scale([action.name], 2)
            self.log.append(f"{what}: x2 (without it there is no plan)")
        return True

    def _solvable(self) -> bool:
        """Return whether ``sigma_im`` has a plan now (a timeout or an error counts as yes)."""
        domain = self.imaginary.domain()
        result = self.planner(domain, self.problem(domain))
        return bool(result.found or result.status.value != "unsolvable")

    def _composed(self, episode: Episode) -> Transition | None:
        """Return the run of ``o_f`` that reached ``β``, as one transition.

        It starts in the last state where ``o_f``'s known preconditions held (after the trick).
        """
        op = self.imaginary.known.operator(self.ipt.failed.name)
        args = self.ipt.failed.args
        end = len(episode.states) - 1
        for i in range(end - 1, -1, -1):
            if op.applicable(State(episode.states[i]), args):
                cost = episode.times[end] - episode.times[i]
                return Transition(
                    State(episode.states[i]),
                    State(episode.states[end]),
                    cost=max(cost, 1),
                    episode=f"composed{self.episodes}",
                )
        return None


class _Callback(BaseCallback):
    """SB3 callback: episode ends, machine swaps, evaluation, early stop, progress."""

    def __init__(
        self,
        loop: _Loop,
        envs: Sequence[RewardMachineWrapper],
        eval_env: gym.Env[Any, Any],
        total: int,
        progress: IO[str] | None,
        t0: float,
    ) -> None:
        super().__init__()
        self.loop, self.envs, self.eval_env = loop, envs, eval_env
        self.total, self.progress, self.t0 = total, progress, t0
        self.rows: list[dict[str, Any]] = []
        self.offset = 0
        self.csv_path: Path | None = None
        self.returns: list[float] = []
        self._ret = 0.0
        self._last_draw = 0.0
        self.stopped = False

    def install(self, plan: ImaginedPlan) -> None:
        for env in self.envs:
            env.set_machine(plan.machine)
            _set_goal(env, self.loop.ipt.goal)
        buf = getattr(self.model, "replay_buffer", None)
        assert isinstance(buf, MachineReplayBuffer)
        spec = buf.rewards_spec
        buf.set_rewards(SampleRewards(plan.machine, spec.config, spec.gamma, plan.waypoints))

    def _on_step(self) -> bool:
        self._ret += float(self.locals["rewards"][0])
        if self.locals["dones"][0]:
            self.returns.append(self._ret)
            self._ret = 0.0
            if self.loop.end_episodes(self.returns):
                self.install(self.loop.plan)
            self.returns = []
            self.offset += self.loop.take_test_steps()
            if self.num_timesteps + self.offset >= self.total:
                return False  # the repair tests used the rest of the budget
        if self.num_timesteps % self.loop.config.eval.every == 0:
            row = self.evaluate()
            if row["success_rate"] >= self.loop.config.cdi.eta:
                self.stopped = True
                self.draw(force=True)
                return False
        self.draw()
        return True

    def evaluate(self) -> dict[str, Any]:
        loop = self.loop
        res = evaluate(self.model, self.eval_env, loop.plan.machine, loop.config.eval.episodes)
        recent = loop.successes[-100:]
        row = {
            "step": self.num_timesteps + self.offset,
            "success_rate": res.success_rate,
            "mean_return": round(res.mean_return, 4),
            "mean_length": res.mean_length,
            "checkpoints_reached": res.checkpoints_reached,
            "episodes_done": loop.episodes,
            "train_success": round(float(np.mean(recent)), 4) if recent else 0.0,
            "learned_operators": len(loop.imaginary.domain().operators)
            - len(loop.imaginary.known.operators),
            "plan": loop.plan.text(),
            "wall_s": round(time.perf_counter() - self.t0, 2),
        }
        self.rows.append(row)
        if self.csv_path is not None:
            write_rows(self.csv_path, self.rows)  # the live curve
        return row

    def draw(self, force: bool = False) -> None:
        if self.progress is None:
            return
        now = time.perf_counter()
        if not force and now - self._last_draw < 0.5:
            return
        self._last_draw = now
        last = self.rows[-1]["success_rate"] if self.rows else 0.0
        rate = (self.num_timesteps + self.offset) / max(now - self.t0, 1e-9)
        ops = len(self.loop.imaginary.domain().operators)
        steps = self.num_timesteps + self.offset
        text = (
            f"\r{steps}/{self.total} steps {rate:.0f}/s | success {last:.2f} | "
            f"ops {ops} | plan {self.loop.plan.text()}"
        )
        self.progress.write(text[:160].ljust(160))
        self.progress.flush()


def _set_goal(env: gym.Env[Any, Any], goal: Condition) -> None:
    """Point the :class:`TaskSuccess` wrapper inside ``env`` at ``goal``."""
    inner: Any = env
    while inner is not None and not isinstance(inner, TaskSuccess):
        inner = getattr(inner, "env", None)
    if inner is not None:
        inner.goal = goal


def make_ipt_env(
    ipt: StretchIPT,
    make_world: Callable[[], gym.Env[Any, Any]],
    machine: RewardMachine,
    detector: Any,
    *,
    horizon: int,
    slots: int,
    terminate_on_dead: bool = True,
) -> tuple[RewardMachineWrapper, Experience]:
    """Return the env of the modified MDP: world → ``β`` → horizon → ``s_f`` → ``T_k`` → machine."""
    env: gym.Env[Any, Any] = EnvTermination(TaskSuccess(make_world(), ipt.goal, detector))
    env = ResetInto(TimeLimit(env, max_episode_steps=horizon), ipt.snapshot)
    experience = Experience(env, detector)
    wrapped = RewardMachineWrapper(
        experience,
        machine,
        lambda obs, info: detector(obs),
        terminate_on_dead=terminate_on_dead,
        slots=slots,
    )
    return wrapped, experience


def discover(
    ipt: StretchIPT,
    known: Domain,
    config: TrainConfig,
    *,
    make_world: Callable[[], gym.Env[Any, Any]],
    detector: Any,
    object_types: Mapping[str, str],
    prior: Iterable[Transition] = (),
    prior_entries: Sequence[Any] = (),
    planner: Callable[[Domain, Problem], Any],
    progress: IO[str] | None = None,
    record: IO[str] | None = None,
    constrain_failed: bool = True,
    controllers: Any = None,
    csv_path: Path | None = None,
    executor: Executor | None = None,
) -> Discovery:
    """Run Curiosity-Driven Imagination on ``ipt`` (see the module docstring).

    :param known: the agent's known domain ``sigma``.
    :param config: SAC, ICM, rewards (the method's preset), evaluation, ``[cdi]``; ``steps``
        is the budget.
    :param make_world: builds a fresh copy of the novelty's world (unwrapped, no time limit).
    :param detector: observation -> symbolic state (facts are used).
    :param object_types: the type of every object the detector may report.
    :param prior: prior symbolic experience (``T_k`` before the novelty).
    :param prior_entries: prior :class:`~cdi_rl.experience.Entry` values (waypoints).
    :param planner: ``planner(domain, problem) -> PlanResult`` (e.g. a cached ENHSP planner).
    :param progress: a stream for the live display.
    :param record: a stream the symbolic transitions experienced are written to (JSON lines).
    :param constrain_failed: constrain ``o_f`` in ``sigma_im`` (not for an executor whose
        initiation test was false: its operator did not fail, the state was not as planned).
    :param controllers: the world's scripted controllers (``toward``, ``carry_to``), for the
        landmark pokes of ``[cdi] explore``.
    :param csv_path: where to keep the evaluation rows up to date while learning.
    :param executor: ``o_f``'s executor, to test the imagined repairs with (``[cdi]
        test_repairs``; none: no tests).
    """
    c = config
    torch.set_num_threads(c.sac.torch_threads)
    set_random_seed(c.seed)
    t0 = time.perf_counter()
    slots = c.cdi.slots
    placeholder = RewardMachine.from_plan(
        [State(ipt.start.facts), _goal_state(ipt)], numeric="none", invariant="none"
    )
    dead = c.rewards.terminate_on_dead
    env, experience = make_ipt_env(
        ipt, make_world, placeholder, detector, horizon=c.task.horizon, slots=slots,
        terminate_on_dead=dead,
    )  # fmt: skip
    experience.entries.extend(prior_entries)
    eval_env, _ = make_ipt_env(
        ipt, make_world, placeholder, detector, horizon=c.task.horizon, slots=slots,
        terminate_on_dead=dead,
    )  # fmt: skip
    loop = _Loop(ipt, known, c, object_types, prior, experience, planner, constrain_failed)
    world = experience.unwrapped
    if executor is not None and c.cdi.test_repairs and constrain_failed:
        snapshot = world.snapshot  # type: ignore[attr-defined]
        loop.tests = RepairTests(
            loop.imaginary, ipt.failed, executor, make_world, detector, snapshot
        )
        experience.watch = loop.tests.watch
    loop.replan()
    env.set_machine(loop.plan.machine)
    eval_env.set_machine(loop.plan.machine)
    features = int(env.observation_space.shape[0]) - slots  # type: ignore[index]
    rewards = SampleRewards(loop.plan.machine, c.rewards, c.sac.gamma, loop.plan.waypoints)
    curiosity = None
    if c.rewards.curiosity:
        n_actions = int(env.action_space.shape[0])  # type: ignore[index]
        curiosity = Curiosity(features, n_actions, c.icm, device=c.sac.device)
    model = SAC(
        "MlpPolicy",
        env,
        replay_buffer_class=MachineReplayBuffer,
        replay_buffer_kwargs={
            "rewards": rewards,
            "curiosity": curiosity,
            "feature_dim": features,
            "slots": slots,
        },
        **sac_kwargs(c),
    )
    callback = _Callback(loop, [env, eval_env], eval_env, c.steps, progress, t0)
    callback.csv_path = csv_path
    if c.cdi.explore == "landmarks":
        callback.offset = _poke(env, model, loop, controllers, c.task.horizon, c.steps)
        callback.offset += loop.take_test_steps()
        callback.init_callback(model)
        callback.install(loop.plan)
    written = 0
    try:
        if c.steps > callback.offset:
            model.learn(
                total_timesteps=c.steps - callback.offset, callback=callback, progress_bar=False
            )
    finally:
        if progress is not None:
            progress.write("\n")
        if record is not None:
            for t in loop.recorded[written:]:
                record.write(transition_to_json(t) + "\n")
    if not callback.stopped:
        callback.evaluate()  # the last step's (or, after a stop, the same as the last row)
    last = callback.rows[-1]
    policy = LearnedPolicy(model, loop.plan.machine, slots, detector)
    ok = last["success_rate"] >= c.cdi.eta
    operator = _abstract(loop.ipt, float(last["mean_length"]), loop.repair) if ok else None
    return Discovery(
        operator,
        Condition(ipt.start.facts),
        loop.ipt.goal,
        policy,
        int(model.num_timesteps) + callback.offset,
        float(last["success_rate"]),
        loop.plan,
        loop.imaginary,
        tuple(callback.rows),
        float(last["mean_length"]),
        loop.ever_planned,
        ipt.failed,
        tuple(loop.log),
        loop.repair if ok else None,
    )


def _poke(
    env: RewardMachineWrapper,
    model: Any,
    loop: _Loop,
    controllers: Any,
    horizon: int,
    budget: int,
    wait: int = 5,
) -> int:
    """Run the landmark pokes of :mod:`cdi_rl.exploration` into ``T_k`` and the replay buffer.

    :returns: the env steps taken.
    """
    from cdi_rl.envs.controllers import Controllers
    from cdi_rl.exploration import pokes

    ctl = controllers if controllers is not None else Controllers()
    obs, _ = env.reset()
    steps = 0
    grip = 1.0 if obs[field_slice("gripper_closed")][0] > 0.5 else -1.0
    buf = model.replay_buffer
    for poke in pokes(np.asarray(obs[: len(obs) - env.slots])):
        obs, _ = env.reset()
        policy = poke.policy(ctl, grip)
        ret = 0.0
        for _ in range(horizon):
            if steps + (loop.tests.total if loop.tests is not None else 0) >= budget // 2:
                break  # the pokes and the repair tests take half at most
            action = policy(obs[: len(obs) - env.slots])
            nxt, reward, terminated, truncated, info = env.step(action)
            steps += 1
            loop.poke_steps = steps
            ret += float(reward)
            info = {**info, "TimeLimit.truncated": truncated and not terminated}
            done = np.array([terminated or truncated])
            buf.add(obs[None], nxt[None], action[None], np.array([reward]), done, [info])
            obs = nxt
            if terminated or truncated or policy.waited >= wait:
                break
        env.reset()  # closes the episode in T_k
        if loop.end_episodes([ret]):
            env.set_machine(loop.plan.machine)
            _set_goal(env, loop.ipt.goal)
    loop.replan()
    loop.cost_from = loop.steps + model.learning_starts
    return steps


def _abstract(ipt: StretchIPT, length: float, repair: Operator | None = None) -> Operator:
    """Return ``o_discovery``: preconditions the facts of ``s_f``, effects ``β`` against it.

    With a ``repair`` the operator prepares it: it is named after the repair's literals
    (``not-locked-door-discovered``).
    """
    facts = ipt.start.facts
    add = frozenset(ipt.goal.positive - facts)
    delete = frozenset(ipt.goal.negative & facts)
    name = f"{ipt.failed.name}-discovered"
    if repair is not None:
        name = repair.name.replace(f"{ipt.failed.name}-if-", "") + "-discovered"
    return Operator(
        name=name,
        precondition=frozenset(facts),
        add=add,
        delete=delete,
        cost=max(1, round(length)),
    )


def write_rows(path: Path, rows: Iterable[Mapping[str, Any]]) -> None:
    """Write evaluation rows as CSV (``ADAPT_FIELDS``)."""
    with path.open("w", encoding="utf-8", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(ADAPT_FIELDS))
        w.writeheader()
        for row in rows:
            w.writerow({k: row.get(k, "") for k in ADAPT_FIELDS})
