"""Algorithm 2's loop body: re-planning in ``sigma_im``, machines, and what each episode teaches.

:class:`Loop` holds the state of one CDI run between episodes: the imaginary domain ``sigma_im``,
the θ cost rule and the re-planning schedule ``f_p``, the current imagined plan and its machine,
the repair tests and the delegation to a confirmed repair, and the attempts at each imagined
step (the patience rule). :mod:`cdi_rl.cdi.callback` calls :meth:`Loop.end_episodes` at every
episode end.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import replace
from fractions import Fraction
from itertools import pairwise

from cdi_plan.domain import Domain, Operator
from cdi_plan.imagine.costs import CostRule, CostRuleConfig, ReplanSchedule
from cdi_plan.imagine.domain import ImaginaryConfig, ImaginaryDomain
from cdi_plan.imagine.hypotheses import literal_name
from cdi_plan.model import Atom, State, Transition
from cdi_plan.planning.protocol import PlanFunction
from cdi_plan.planning.result import PlanStatus
from cdi_plan.problem import Goal, Problem
from cdi_plan.regress import before
from cdi_rl.cdi.experience import Episode, Experience, Waypoints
from cdi_rl.cdi.repairs import RepairTests
from cdi_rl.cdi.values import ImaginedPlan, StretchIPT
from cdi_rl.configs import TrainConfig
from cdi_rl.envs.world import Frame
from cdi_rl.learning.rewards import DenseWaypoints
from cdi_rl.rm.machine import RewardConfig, RewardMachine

__all__ = ["Loop"]


def _exact(value: float) -> Fraction:
    """Return the decimal a config float was written as (``1.05`` is ``21/20``)."""
    return Fraction(str(value))


class Loop:
    """The state of one CDI run (Algorithm 2's loop body, called at episode ends).

    :param ipt: the Stretch-IPT.
    :param known: the known domain ``sigma`` (``sigma_im`` starts from it).
    :param config: the run's configuration (``[cdi]``, ``[rewards]``, the budget).
    :param object_types: the type of every object the detector may report.
    :param frames: the world's waypoint frames.
    :param experience: ``T_k`` of the training env (episodes and entries).
    :param planner: plans in ``sigma_im``.
    :param prior: prior symbolic experience given to ``sigma_im``.
    :param constrain_failed: rule ``o_f``'s grounding out in ``s_f``.
    """

    def __init__(
        self,
        ipt: StretchIPT,
        known: Domain,
        config: TrainConfig,
        *,
        object_types: Mapping[str, str],
        frames: Sequence[Frame],
        experience: Experience,
        planner: PlanFunction,
        prior: Iterable[Transition] = (),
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
        self.waypoints = Waypoints.of(frames)
        self.episodes = 0
        self.successes: list[bool] = []
        self._planned_version = -1
        self._planned_step = 0
        self.steps = 0
        self.plan = self._machine(())
        self.log: list[str] = []
        self.recorded: list[Transition] = []
        self.worked: list[frozenset[Atom]] = []
        """The facts where a repair test saw ``o_f``'s executor work."""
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
            changed = self.plan.trace[-1] != self.ipt.goal_state()  # β moved (a delegation)
            if changed:
                self.plan = self._machine(())
            return changed
        result = self.planner(domain, self.problem(domain))
        if not result.found and result.status is not PlanStatus.UNSOLVABLE:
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
            trace = (State(self.ipt.start.facts), self.ipt.goal_state())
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
        self.worked.extend(t.state.facts for t in tested if t.success)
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
        # β before the repair: its preconditions and what the rest of the plan needs that the
        # repair does not make true (the can still held, the parcel still carried)
        goal = before(
            self.ipt.goal, pre, neg, frozenset(self.repair.add), frozenset(self.repair.delete)
        )
        if self.config.cdi.delegate_needs == "seen" and self.worked:
            goal = seen_needs(goal, pre, neg, self.worked)
        self.ipt = replace(self.ipt, goal=goal)
        self.log.append(
            f"episode {self.episodes}: {name} confirmed: learning to reach its preconditions "
            f"and what the rest of the plan needs, {self.ipt.failed.name}'s executor does the rest"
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
        return result.found or result.status is not PlanStatus.UNSOLVABLE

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


def seen_needs(
    goal: Goal, pre: frozenset[Atom], neg: frozenset[Atom], worked: Sequence[frozenset[Atom]]
) -> Goal:
    """Return ``goal`` (a delegated ``β``) less the needs never seen where the repair worked.

    The repair's own preconditions (``pre``, ``neg`` false) stay; any other literal stays only
    if it held in one of ``worked``, the states where the repaired grounding was seen to work.
    """
    positive = {a for a in goal.positive if a in pre or any(a in w for w in worked)}
    negative = {a for a in goal.negative if a in neg or any(a not in w for w in worked)}
    return Goal(frozenset(positive), frozenset(negative))
