"""Sample_state: failure-state pools and held-out sets, deterministic, disjoint and kept apart."""

from __future__ import annotations

import numpy as np
import pytest

from cdi_plan.exceptions import InputError
from cdi_plan.model import parse_atom
from cdi_plan.problem import Goal
from cdi_rl.cdi.environment import make_ipt_env
from cdi_rl.cdi.values import StretchIPT
from cdi_rl.configs import config_from_dict
from cdi_rl.envs.pickplace.oracles import base_plan
from cdi_rl.envs.registry import load_world
from cdi_rl.learning.failures import FailurePool, sample_failures
from cdi_rl.rm.machine import RewardMachine

WORLD = load_world("tabletop", "locked")
PLAN = base_plan()  # reach_pick, pick, reach_drop (fails at the locked door), drop
REACH_DROP = 2


def sample(first: int, count: int) -> list:  # type: ignore[type-arg]
    kept, _ = sample_failures(WORLD.make_env(), PLAN, REACH_DROP, WORLD.detector(),
                              range(first, first + 10 * count), count)  # fmt: skip
    return kept


def test_sampling_is_deterministic_and_keeps_the_failed_step() -> None:
    a, b = sample(1000, 6), sample(1000, 6)
    assert [s.seed for s in a] == [s.seed for s in b] == list(range(1000, 1006))
    assert [s.start for s in a] == [s.start for s in b]
    assert all(parse_atom("locked(door)") in s.start.facts for s in a)
    assert len({tuple(np.round(s.obs[:3], 4)) for s in a}) > 1  # different episodes


def test_only_failures_like_the_agents_are_kept() -> None:
    env, det = WORLD.make_env(), WORLD.detector()
    seeds = range(1000, 1010)
    first = sample(1000, 1)[0]
    kept, skipped = sample_failures(env, PLAN, REACH_DROP, det, seeds, 5, status="timeout",
                                    facts=first.start.facts)  # fmt: skip
    assert len(kept) == 5 and skipped == 0
    kept, skipped = sample_failures(env, PLAN, 0, det, seeds, 5)  # reach_pick never fails here
    assert kept == [] and skipped == 10
    kept, skipped = sample_failures(env, PLAN, REACH_DROP, det, seeds, 5, status="not_applicable")
    assert kept == [] and skipped == 10


def test_the_pool_and_the_held_out_set_are_disjoint() -> None:
    train, held = sample(1000, 3), sample(100_000, 3)
    FailurePool(tuple(train), tuple(held))  # fine
    with pytest.raises(ValueError, match="also training"):
        FailurePool(tuple(train), tuple(train[:1]))
    with pytest.raises(InputError, match="overlap"):
        config_from_dict({"task": {"pool": 50, "held_out": 20, "held_out_seed": 1_200}})
    with pytest.raises(InputError, match="held-out seeds"):
        config_from_dict({"task": {"held_out": 20, "failure_seed": 100_005}})


def test_training_never_starts_in_a_held_out_state_and_evaluation_visits_each_once() -> None:
    train, held = sample(1000, 4), sample(100_000, 3)
    ref = train[0]
    goal = Goal(frozenset({parse_atom("at_gripper(gripper,drop_bin)")}))
    ipt = StretchIPT(parse_atom("reach_drop(gripper,can,pick_bin,drop_bin)"), "timeout",
                     ref.start, ref.snapshot, goal, (), np.asarray(ref.obs))  # fmt: skip
    rm = RewardMachine.from_plan([ref.start, ipt.goal_state()], numeric="none", invariant="none")

    def starts(states: list, order: str, resets: int) -> list[int]:  # type: ignore[type-arg]
        made = make_ipt_env(ipt, WORLD.make_env, rm, WORLD.detector(), horizon=5, slots=4,
                            starts=[s.snapshot for s in states], order=order, seed=3)  # type: ignore[arg-type]  # fmt: skip
        out = []
        for _ in range(resets):
            obs, _ = made.env.reset()
            out.append(next(i for i, s in enumerate(states) if np.array_equal(obs[:-4], s.obs)))
        return out

    drawn = starts(train, "random", 40)
    assert set(drawn) == set(range(len(train)))  # every training state, nothing else
    assert drawn == starts(train, "random", 40)  # seeded
    assert starts(held, "cycle", 6) == [0, 1, 2, 0, 1, 2]
    held_obs = [s.obs for s in held]
    assert not any(np.array_equal(t.obs, h) for t in train for h in held_obs)
