"""Sample_state (Algorithm 2, line 7): failure states drawn from many episodes, and a held-out set.

One failure state decides nothing: the same policy may adapt from one and never from another.
:func:`sample_failures` runs the task's plan from many reset seeds of the novelty's world and
keeps the state where the same step failed the same way, with the world's snapshot there (the
layout, the can's position and everything else drawn from the seed differ). :class:`FailurePool`
holds the states CDI trains from and a disjoint, fixed *held-out* set that every evaluation
runs once from each of, the same for every method and every learning seed
(``[task] pool``, ``held_out``, ``pool_seed``, ``held_out_seed``).

A kept state has the same symbolic facts as the failure the agent met (``I`` of the
Stretch-IPT is "the state is ``s_f``"); the others are counted as skipped.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field

import gymnasium as gym
import numpy as np

from cdi_plan.model import Atom, State
from cdi_rl.configs import POOL_TRIES, TaskConfig
from cdi_rl.envs.executors import Executor, SymbolicDetector, execute

__all__ = ["FailurePool", "FailureState", "sample_failures", "sample_pool"]

TRIES = POOL_TRIES
"""Seeds tried per state wanted (a novelty may let some episodes through, or fail elsewhere)."""


@dataclass(frozen=True, slots=True)
class FailureState:
    """One failure of the plan's step, in one episode.

    :ivar seed: the reset seed of the episode.
    :ivar start: the detector's state where the step failed.
    :ivar snapshot: the world's snapshot there (episodes reset into it).
    :ivar obs: the observation there.
    """

    seed: int
    start: State
    snapshot: object = field(repr=False, compare=False)
    obs: np.ndarray = field(repr=False, compare=False)


@dataclass(frozen=True, slots=True)
class FailurePool:
    """The failure states CDI trains from and the disjoint held-out set it is evaluated on.

    :ivar train: training episodes reset into random draws from these.
    :ivar held_out: every evaluation runs the deterministic policy once from each.
    :ivar skipped: seeds whose episode did not fail at the step as the agent's did.
    """

    train: tuple[FailureState, ...]
    held_out: tuple[FailureState, ...]
    skipped: int = 0

    def __post_init__(self) -> None:
        overlap = {s.seed for s in self.train} & {s.seed for s in self.held_out}
        if overlap:
            raise ValueError(f"held-out failure states are also training states: {sorted(overlap)}")


def sample_failures(
    env: gym.Env[np.ndarray, np.ndarray],
    plan: Sequence[Executor],
    failed: int,
    detector: SymbolicDetector,
    seeds: Iterable[int],
    count: int,
    *,
    facts: frozenset[Atom] | None = None,
    status: str | None = None,
) -> tuple[list[FailureState], int]:
    """Run ``plan`` from each seed until ``count`` episodes failed at step ``failed``.

    :param env: the novelty's world (unwrapped; reset by seed, snapshots).
    :param plan: the executors of the plan the agent ran.
    :param failed: the index of the step that failed.
    :param detector: the world's detector.
    :param seeds: the reset seeds to try, in order (at most ``TRIES * count`` are tried).
    :param count: the failure states wanted.
    :param facts: keep only failures whose facts are these (``s_f``'s).
    :param status: keep only failures that ended so (``timeout``, ``not_applicable``, ...).
    :returns: the failure states (in seed order) and the seeds skipped.
    """
    kept: list[FailureState] = []
    skipped = 0
    for n, seed in enumerate(seeds):
        if len(kept) >= count or n >= TRIES * max(count, 1):
            break
        obs, _ = env.reset(seed=seed)
        found = _failure(env, plan, failed, detector, obs)
        if found is None or (status is not None and found[0] != status):
            skipped += 1
            continue
        _, start, snapshot, at = found
        if facts is not None and start.facts != facts:
            skipped += 1
            continue
        kept.append(FailureState(seed, start, snapshot, at))
    return kept, skipped


def sample_pool(
    env: gym.Env[np.ndarray, np.ndarray],
    plan: Sequence[Executor],
    failed: int,
    detector: SymbolicDetector,
    config: TaskConfig,
    *,
    facts: frozenset[Atom],
    status: str,
) -> FailurePool:
    """Return the pool and held-out failure states ``[task]`` asks for (Sample_state).

    Runs :func:`sample_failures` on the pool's seed range (``pool_seed``, ``pool``) and on the
    held-out one (``held_out_seed``, ``held_out``), keeping failures like the agent's
    (``facts``, ``status``).
    """
    found: list[list[FailureState]] = []
    skipped = 0
    for first, count in ((config.pool_seed, config.pool), (config.held_out_seed, config.held_out)):
        seeds = range(first, first + TRIES * count)
        kept, missed = sample_failures(
            env, plan, failed, detector, seeds, count, facts=facts, status=status
        )
        found.append(kept)
        skipped += missed
    return FailurePool(tuple(found[0]), tuple(found[1]), skipped)


def _failure(
    env: gym.Env[np.ndarray, np.ndarray],
    plan: Sequence[Executor],
    failed: int,
    detector: SymbolicDetector,
    obs: np.ndarray,
) -> tuple[str, State, object, np.ndarray] | None:
    """Return how, where and with what snapshot step ``failed`` failed (``None``: it did not)."""
    for i, executor in enumerate(plan[: failed + 1]):
        start_obs = obs
        result = execute(env, executor, obs, detector)
        if not result.success:
            if i != failed:
                return None
            return result.status, result.start, result.snapshot, np.asarray(start_obs)
        obs = result.obs
    return None
