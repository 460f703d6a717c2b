"""Executors on the base world and under each novelty; oracles; agreement with the PDDL domain."""

from __future__ import annotations

import numpy as np
import pddl
import pytest

from cdi_plan.model import Atom, State, parse_atom
from cdi_rl.envs import (
    BASE_OPERATORS,
    BASE_PLAN,
    Detector,
    Executor,
    TabletopEnv,
    base_executors,
    base_plan,
    execute,
    get_novelty,
    make_tabletop,
    oracle_plan,
    run_plan,
)
from cdi_rl.envs.executors import condition
from cdi_rl.envs.pickplace.operators import TASK_GOAL

from .conftest import DOMAIN, NOVELTIES, PROBLEM

BASE_EPISODES = 200  # the number; an episode costs about a millisecond
NOVELTY_EPISODES = 100

# which executor each novelty breaks, and how (docs/worlds.md has the same table)
EXPECTED_FAILURE = {
    "hole": ("drop", "timeout"),
    "elevated": ("reach_drop", "timeout"),
    "obstacle": ("reach_drop", "timeout"),
    "locked": ("reach_drop", "timeout"),
    "lightoff": ("reach_pick", "not_applicable"),
}


def test_base_plan_succeeds_in_at_least_98_percent_of_seeded_episodes(detector: Detector) -> None:
    env = make_tabletop()
    results = [
        run_plan(env, base_plan(), detector, goal=TASK_GOAL, seed=s) for s in range(BASE_EPISODES)
    ]
    rate = sum(r.success for r in results) / BASE_EPISODES
    assert rate >= 0.98
    assert max(r.steps for r in results) <= env.unwrapped.config.max_episode_steps  # type: ignore[attr-defined]


@pytest.mark.parametrize("novelty", NOVELTIES)
def test_novelty_breaks_its_operator_and_only_that_one(novelty: str, detector: Detector) -> None:
    broken, status = EXPECTED_FAILURE[novelty]
    assert get_novelty(novelty).breaks == broken
    env = make_tabletop(novelty)
    for seed in range(NOVELTY_EPISODES):
        result = run_plan(env, base_plan(), detector, goal=TASK_GOAL, seed=seed)
        failed = result.failed
        assert failed is not None and not result.goal_reached
        assert (failed.name, failed.status) == (broken, status)
        before = [r.name for r in result.results[:-1]]
        assert before == list(BASE_PLAN[: BASE_PLAN.index(broken)])


@pytest.mark.parametrize("novelty", [*NOVELTIES, "locked+lightoff", "hole+elevated"])
def test_oracle_solves_every_novelty_within_the_horizon(novelty: str, detector: Detector) -> None:
    env = make_tabletop(novelty)
    horizon = env.unwrapped.config.max_episode_steps  # type: ignore[attr-defined]
    for seed in range(NOVELTY_EPISODES):
        result = run_plan(env, oracle_plan(novelty), detector, goal=TASK_GOAL, seed=seed)
        assert result.success, (seed, result.failed)
        assert result.steps <= horizon


def test_oracle_keeps_the_broken_operators_tests() -> None:
    plan = {e.name: e for e in oracle_plan("obstacle")}
    base = base_executors()["reach_drop"]
    assert plan["reach_drop_around"].initiation == base.initiation
    assert plan["reach_drop_around"].termination == base.termination
    assert plan["reach_drop_around"].action == base.action


def _facts_only(state: State) -> frozenset[Atom]:
    return state.facts


def test_base_world_follows_the_known_domain_exactly(detector: Detector) -> None:
    """Each executor's end state is its operator applied to its start state (no side effects)."""
    env = make_tabletop()
    for seed in range(30):
        for r in run_plan(env, base_plan(), detector, goal=TASK_GOAL, seed=seed).results:
            op = BASE_OPERATORS[r.name]
            assert op.applicable(r.start)
            assert _facts_only(r.end) == _facts_only(op.apply(r.start)), (seed, r.name)


def _ground(atom: object, binding: dict[str, str]) -> Atom:
    return Atom(atom.name, tuple(binding.get(str(t), str(t)) for t in atom.terms))  # type: ignore[attr-defined]


def _literals(formula: object, binding: dict[str, str]) -> tuple[set[Atom], set[Atom]]:
    pos: set[Atom] = set()
    neg: set[Atom] = set()
    parts = getattr(formula, "operands", (formula,))
    for part in parts:
        if isinstance(part, pddl.logic.base.Not):
            neg.add(_ground(part.argument, binding))
        else:
            pos.add(_ground(part, binding))
    return pos, neg


def test_python_operators_match_domains_pickplace_pddl() -> None:
    domain = pddl.parse_domain(DOMAIN)
    actions = {a.name: a for a in domain.actions}
    assert set(actions) == set(BASE_OPERATORS)
    for name, op in BASE_OPERATORS.items():
        action = actions[name]
        binding = {str(p): arg for p, arg in zip(action.parameters, op.action.args, strict=True)}
        pre_pos, pre_neg = _literals(action.precondition, binding)
        add, delete = _literals(action.effect, binding)
        assert pre_pos == op.precondition.positive and pre_neg == op.precondition.negative
        assert add == op.add and delete == op.delete


def _problem_init() -> set[Atom]:
    problem = pddl.parse_problem(PROBLEM)
    preds = [a for a in problem.init if isinstance(a, pddl.logic.Predicate)]
    return {Atom(a.name, tuple(str(t) for t in a.terms)) for a in preds}


def test_base_plan_reaches_the_problem_goal_symbolically() -> None:
    state = State(frozenset(_problem_init()))
    for name in BASE_PLAN:
        assert BASE_OPERATORS[name].applicable(state)
        state = BASE_OPERATORS[name].apply(state)
    assert state.holds(parse_atom("at(can,drop_bin)"))


def test_initial_state_of_the_problem_is_what_the_detector_sees(detector: Detector) -> None:
    obs, _ = TabletopEnv().reset(seed=0)
    assert detector(obs).facts == _problem_init()


def test_execute_reports_not_applicable_timeout_and_episode_end(detector: Detector) -> None:
    env = make_tabletop(max_episode_steps=5)
    obs, _ = env.reset(seed=0)
    pick = base_executors()["pick"]
    assert execute(env, pick, obs, detector).status == "not_applicable"
    reach = base_executors()["reach_pick"]
    short = Executor("reach", reach.initiation, reach.policy, reach.termination, budget=2)
    result = execute(env, short, obs, detector)
    assert (result.status, result.steps) == ("timeout", 2)
    long = Executor("reach", short.initiation, short.policy, short.termination, budget=100)
    result = execute(env, long, result.obs, detector)
    assert (result.status, result.steps, result.truncated) == ("episode_end", 3, True)


def test_executor_already_satisfied_takes_no_step(detector: Detector) -> None:
    env = make_tabletop()
    obs, _ = env.reset(seed=0)
    done = Executor("noop", condition(), lambda o: np.zeros(4, np.float32), condition(["light_on"]))
    result = execute(env, done, obs, detector)
    assert result.success and result.steps == 0


@pytest.mark.parametrize("novelty", ["hole", "elevated", "obstacle"])
def test_reset_into_the_failure_state_and_recover_with_the_oracle_executor(
    novelty: str, detector: Detector
) -> None:
    """What CDI does: reset into s_f (the failed executor's start) and try another policy."""
    env = make_tabletop(novelty)
    failed = run_plan(env, base_plan(), detector, goal=TASK_GOAL, seed=5).failed
    assert failed is not None and failed.snapshot is not None
    obs, _ = env.reset(options={"snapshot": failed.snapshot})
    assert detector(obs) == failed.start
    oracle = oracle_plan(novelty)
    rest = oracle[[e.action for e in oracle].index(base_executors()[failed.name].action) :]
    assert run_plan(env, rest, detector, goal=TASK_GOAL, obs=obs).success
