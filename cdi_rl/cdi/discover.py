"""Curiosity-Driven Imagination (the paper's Algorithm 2): learn the operator a novelty broke.

Given a Stretch-IPT (:class:`StretchIPT`: the failed grounding ``o_f``, the failure state
``s_f`` with the world's snapshot there, and ``β``, the condition ``o_f`` should have
established), :func:`discover`

1. initialises a SAC policy (``[sac]``, through :func:`~cdi_rl.learning.agent.make_agent`), an
   ICM (``[icm]``) and the imaginary domain
   ``sigma_im`` (:class:`~cdi_plan.imagine.domain.ImaginaryDomain`) from the known domain, with the
   prior experience ``T_k`` (the base plan run in the base world) and ``o_f`` constrained: its
   grounding is ruled out and, with ``[cdi] hypotheses``, offered back under each imagined
   repair (``o_f`` plus one literal false in ``s_f``, see :mod:`cdi_plan.imagine.hypotheses`);
2. runs episodes that all start in ``s_f`` (``I``; the world's snapshot) and end on ``β``, the
   horizon, or a dead machine state. On the re-planning schedule ``f_p`` (and when ``sigma_im``
   changed while no plan was found) it plans from ``s_f`` to ``β`` in ``sigma_im`` with ENHSP,
   turns the plan's symbolic trace into a reward machine and installs it; without a plan the
   machine has the one checkpoint ``β``. SAC learns from the machine's reward when a
   transition reaches the next checkpoint and from the ICM's curiosity otherwise (``[rewards]
   combine = "paper"``), relabelled counterfactually, with a dense potential towards each
   checkpoint's waypoint learned from experience (:mod:`cdi_rl.cdi.experience`);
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

The pieces: :mod:`.values` (the Stretch-IPT, imagined plans, the outcome), :mod:`.environment`
(the modified MDP), :mod:`.loop` (the loop body at episode ends), :mod:`.repairs`,
:mod:`.exploration` (pokes), :mod:`.callback` (SB3) and :mod:`.observe` (what a run reports).
Everything about the world comes through :class:`~cdi_rl.envs.world.World`.

Needs torch and stable-baselines3 (the ``rl`` extra) and Java for ENHSP (the ``planner`` extra).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Literal

import torch
from stable_baselines3.common.utils import set_random_seed

from cdi_plan.domain import Domain, Operator
from cdi_plan.model import State, Transition
from cdi_plan.planning.protocol import PlanFunction
from cdi_plan.problem import Goal
from cdi_rl.cdi.callback import CDICallback
from cdi_rl.cdi.environment import IPTEnv, make_ipt_env
from cdi_rl.cdi.experience import Entry
from cdi_rl.cdi.exploration import run_pokes
from cdi_rl.cdi.loop import Loop
from cdi_rl.cdi.observe import Observer
from cdi_rl.cdi.repairs import RepairTests
from cdi_rl.cdi.values import Discovery, LearnedPolicy, StretchIPT
from cdi_rl.configs import TrainConfig
from cdi_rl.envs.executors import Executor, SnapshotEnv
from cdi_rl.envs.world import World
from cdi_rl.learning.agent import make_agent
from cdi_rl.learning.failures import FailurePool
from cdi_rl.rm.machine import RewardMachine

__all__ = ["Prior", "abstract", "discover"]


@dataclass(frozen=True, slots=True)
class Prior:
    """What the agent knew before the novelty.

    :ivar transitions: symbolic experience given to ``sigma_im`` (``T_k`` before the novelty).
    :ivar entries: where known effects were first reached (the dense potential's waypoints).
    """

    transitions: tuple[Transition, ...] = ()
    entries: tuple[Entry, ...] = ()


def discover(
    ipt: StretchIPT,
    world: World,
    known: Domain,
    config: TrainConfig,
    *,
    planner: PlanFunction,
    prior: Prior | None = None,
    executor: Executor | None = None,
    constrain_failed: bool = True,
    observer: Observer | None = None,
    pool: FailurePool | None = None,
) -> Discovery:
    """Run Curiosity-Driven Imagination on ``ipt`` (see the module docstring).

    :param world: the world under the novelty (environments, detector, object types, frames,
        pokes).
    :param known: the agent's known domain ``sigma``.
    :param config: SAC, ICM, rewards (the method's preset), evaluation, ``[cdi]``; ``steps``
        is the budget.
    :param planner: plans in ``sigma_im`` (e.g. a cached ENHSP planner).
    :param prior: what the agent knew before the novelty.
    :param executor: ``o_f``'s executor, to test the imagined repairs with (``[cdi]
        test_repairs``; none: no tests).
    :param constrain_failed: constrain ``o_f`` in ``sigma_im`` (not for an executor whose
        initiation test was false: its operator did not fail, the state was not as planned).
    :param observer: receives the evaluations, the progress and ``T_k``.
    :param pool: failure states to train from (Sample_state) and the held-out ones every
        evaluation runs once from; ``None``: train and evaluate in ``s_f``.
    """
    c = config
    before = prior if prior is not None else Prior()
    torch.set_num_threads(c.sac.torch_threads)
    set_random_seed(c.seed)
    t0 = time.perf_counter()
    slots = c.cdi.slots
    detector = world.detector()
    placeholder = RewardMachine.from_plan(
        [State(ipt.start.facts), ipt.goal_state()], numeric="none", invariant="none"
    )
    train_starts = [s.snapshot for s in pool.train] if pool is not None else None
    eval_starts = [s.snapshot for s in pool.held_out] if pool is not None else None

    def make(starts: list[object] | None, order: Literal["random", "cycle"]) -> IPTEnv:
        return make_ipt_env(
            ipt, world.make_env, placeholder, detector, horizon=c.task.horizon, slots=slots,
            terminate_on_dead=c.rewards.terminate_on_dead, starts=starts, order=order,
            seed=c.seed,
        )  # fmt: skip

    train, evaluation = make(train_starts, "random"), make(eval_starts, "cycle")
    envs = [train, evaluation]
    train.experience.entries.extend(before.entries)
    loop = Loop(
        ipt,
        known,
        c,
        object_types=world.object_types,
        frames=world.frames,
        experience=train.experience,
        planner=planner,
        prior=before.transitions,
        constrain_failed=constrain_failed,
    )
    inner = train.experience.unwrapped
    if executor is not None and c.cdi.test_repairs and constrain_failed:
        if not isinstance(inner, SnapshotEnv):
            raise TypeError(f"repair tests need a world with snapshots, not {type(inner)}")
        loop.tests = RepairTests(
            loop.imaginary, ipt.failed, executor, world.make_env, detector, inner.snapshot
        )
        train.experience.watch = loop.tests.watch
    loop.replan()
    for env in envs:
        env.env.set_machine(loop.plan.machine)
    agent = make_agent(c, train.env, loop.plan.machine, loop.plan.waypoints, slots=slots)
    model = agent.model
    episodes = len(eval_starts) if eval_starts else c.eval.episodes
    callback = CDICallback(
        loop, envs, evaluation, c.steps, observer=observer, t0=t0, eval_episodes=episodes
    )
    if c.cdi.explore == "landmarks":
        callback.offset = run_pokes(
            train, model, loop, world.pokes, horizon=c.task.horizon, budget=c.steps
        )
        callback.offset += loop.take_test_steps()
        callback.init_callback(model)
        callback.install(loop.plan)
    try:
        if c.steps > callback.offset:
            model.learn(
                total_timesteps=c.steps - callback.offset, callback=callback, progress_bar=False
            )
    finally:
        if observer is not None:
            observer.close()
            observer.recorded(loop.recorded)
    if not callback.stopped:
        callback.evaluate()  # the last step's (or, after a stop, the same as the last row)
    last = callback.rows[-1]
    ok = float(last["success_rate"]) >= c.cdi.eta
    length = float(last["mean_length"])
    return Discovery(
        operator=abstract(loop.ipt, length, loop.repair) if ok else None,
        initiation=Goal(ipt.start.facts),
        termination=loop.ipt.goal,
        policy=LearnedPolicy(model, loop.plan.machine, slots, detector),
        steps=int(model.num_timesteps) + callback.offset,
        success_rate=float(last["success_rate"]),
        plan=loop.plan,
        imaginary=loop.imaginary,
        rows=tuple(callback.rows),
        mean_length=length,
        imagined=loop.ever_planned,
        failed=ipt.failed,
        log=tuple(loop.log),
        repair=loop.repair if ok else None,
    )


def abstract(ipt: StretchIPT, length: float, repair: Operator | None = None) -> Operator:
    """Return ``o_discovery``: preconditions the facts of ``s_f``, effects ``β`` against it.

    With a ``repair`` the operator prepares it: it is named after the repair's literals
    (``not-locked-door-discovered``).

    :param length: the policy's mean run length (the operator's cost).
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
