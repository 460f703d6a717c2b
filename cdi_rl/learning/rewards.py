"""Reward arithmetic at sample time: CRM relabelling, shaping, and the paper's combination.

:class:`SampleRewards` turns a sampled batch (machine states, label masks, the env's own
termination, observations) into rewards and done flags; :mod:`cdi_rl.learning.buffer` calls it
from the replay buffer. Numpy only (the curiosity bonus arrives as an array), so it is tested
against hand calculations without torch.

Notation, per transition ``(s, u) → (s', u')`` of env state ``s`` and machine state ``u``:
``R_m`` is the machine's reward, ``progress`` is true when ``u'`` is one checkpoint closer to
acceptance than ``u`` (the transition satisfies the machine's next checkpoint), ``R_int`` the
curiosity bonus and ``w`` its weight. Combinations (``RewardsConfig.combine``):

- ``paper``: ``R_m`` if progress else ``w·R_int``;
- ``sum``: ``R_m + w·R_int``;  ``extrinsic``: ``R_m``;  ``intrinsic``: ``w·R_int``;

then the shaping term ``gamma_s·Φ(s', u') - Φ(s, u)`` is added (``Φ(s', u') = 0`` when ``u'``
accepts).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from cdi_rl.configs import RewardsConfig
from cdi_rl.rm.machine import RewardMachine

__all__ = ["DenseWaypoints", "SampleRewards"]


@dataclass(frozen=True, slots=True)
class DenseWaypoints:
    """Where the gripper must go for each checkpoint, for the dense potential.

    :ivar points: ``(n_checkpoints, k)``: waypoint ``j`` is where checkpoint ``j`` (0-based)
        was reached in a demonstration or an imagined trace; a row of NaN is a checkpoint never
        reached yet (its leg's ``δ`` is the constant 1: no dense signal).
    :ivar legs: ``(n_checkpoints,)``: the length of the leg that ends at waypoint ``j`` (the
        normaliser ``d_max`` of that leg), positive.
    :ivar index: the observation entries holding the gripper's position (``k`` of them).
    :ivar frames: per checkpoint, the ``k`` observation entries its waypoint is measured in
        (e.g. the gripper's position, or its offset to the can); ``None``: ``index`` for all.
    """

    points: np.ndarray
    legs: np.ndarray
    index: tuple[int, ...] = (0, 1, 2)
    frames: tuple[tuple[int, ...], ...] | None = None

    def __post_init__(self) -> None:
        if self.points.ndim != 2 or self.points.shape[1] != len(self.index):
            raise ValueError("points must have one row per checkpoint and one column per index")
        if self.legs.shape != (len(self.points),) or not np.all(self.legs > 0):
            raise ValueError("legs must hold one positive length per checkpoint")
        if self.frames is not None and (
            len(self.frames) != len(self.points)
            or any(len(f) != len(self.index) for f in self.frames)
        ):
            raise ValueError("frames must hold one index tuple of len(index) per checkpoint")

    def fraction(self, obs: np.ndarray, checkpoint: np.ndarray) -> np.ndarray:
        """Return ``δ = ‖p(s) - w_j‖ / leg_j`` per row, clipped to ``[0, 2]``."""
        j = np.clip(checkpoint, 0, len(self.points) - 1)
        if self.frames is None:
            pos = obs[:, list(self.index)]
        else:
            cols = np.asarray(self.frames, dtype=np.int64)[j]
            pos = obs[np.arange(len(obs))[:, None], cols]
        dist = np.linalg.norm(pos - self.points[j], axis=1)
        frac = np.clip(dist / self.legs[j], 0.0, 2.0)
        return np.asarray(np.where(np.isnan(frac), 1.0, frac), dtype=np.float64)


@dataclass(slots=True)
class SampleRewards:
    """Rewards and dones of a sampled batch under a reward machine.

    :param rm: the reward machine (a chain machine from a plan, or any machine).
    :param config: how rewards are relabelled, shaped and combined.
    :param gamma: the agent's discount (the shaping's, unless ``config.shaping_gamma`` is set).
    :param waypoints: needed by ``shaping = "dense"``.
    """

    rm: RewardMachine
    config: RewardsConfig
    gamma: float
    waypoints: DenseWaypoints | None = None
    distance: np.ndarray = field(init=False, repr=False)
    live: np.ndarray = field(init=False, repr=False)
    accepting: np.ndarray = field(init=False, repr=False)
    dead: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        n = self.rm.n_states
        dist = self.rm.automaton.distances()
        far = max((d for d in dist if d is not None), default=0) + 1
        self.distance = np.array([far if d is None else d for d in dist], dtype=np.int64)
        self.accepting = np.zeros(n, dtype=bool)
        self.accepting[list(self.rm.accepting)] = True
        self.dead = np.zeros(n, dtype=bool)
        self.dead[list(self.rm.dead)] = True
        self.live = np.flatnonzero(~self.accepting & ~self.dead)
        if self.config.shaping == "dense" and self.waypoints is None:
            raise ValueError("dense shaping needs waypoints")

    @property
    def shaping_gamma(self) -> float:
        """Return the discount of the shaping term."""
        return self.config.shaping_gamma or self.gamma

    def relabel(self, states: np.ndarray, rng: np.random.Generator | None = None) -> np.ndarray:
        """Return the machine states to replay from: a uniform live state per row under CRM."""
        if not self.config.crm or len(self.live) == 0:
            return states
        draw = rng.integers if rng is not None else np.random.randint
        return np.asarray(self.live[draw(0, len(self.live), size=len(states))], dtype=np.int64)

    def step(self, states: np.ndarray, masks: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Return ``u'`` and ``R_m`` for machine states ``u`` and the next states' label masks."""
        nxt, rew = self.rm.counterfactual(masks)
        cols = np.arange(len(states))
        return nxt[states, cols], rew[states, cols].astype(np.float64)

    def dones(self, next_states: np.ndarray, env_terminated: np.ndarray) -> np.ndarray:
        """Return whether each transition ends the episode (env end or a terminal machine)."""
        end = self.accepting[next_states].copy()
        if self.config.terminate_on_dead:
            end |= self.dead[next_states]
        return np.asarray(end | env_terminated.astype(bool), dtype=bool)

    def potential(self, obs: np.ndarray, states: np.ndarray) -> np.ndarray:
        """Return ``Φ(s, u)`` per row (see :class:`~cdi_rl.configs.RewardsConfig`)."""
        c = self.config
        if c.shaping == "none":
            return np.zeros(len(states))
        d = self.distance[states].astype(np.float64)
        if c.shaping == "dense":
            assert self.waypoints is not None  # checked in __post_init__
            d0 = int(self.distance[self.rm.initial])
            frac = self.waypoints.fraction(obs, d0 - self.distance[states])
            d = d - 1.0 + frac
        phi = c.shaping_sign * c.shaping_scale * d
        phi[self.accepting[states]] = 0.0
        worst = c.shaping_sign * c.shaping_scale * (float(self.distance[self.rm.initial]) + 2.0)
        phi[self.dead[states]] = worst
        return np.asarray(phi, dtype=np.float64)

    def shaping(
        self,
        obs: np.ndarray,
        states: np.ndarray,
        next_obs: np.ndarray,
        next_states: np.ndarray,
    ) -> np.ndarray:
        """Return ``gamma_s·Φ(s', u') - Φ(s, u)``, with ``Φ(s', u') = 0`` after acceptance.

        A transition into a dead machine state keeps its potential, the lowest there is (the
        penalty for failing); one cut by the time limit is no terminal state and keeps its own.
        """
        if self.config.shaping == "none":
            return np.zeros(len(states))
        phi_next = self.potential(next_obs, next_states)
        return np.asarray(self.shaping_gamma * phi_next - self.potential(obs, states))

    def progress(self, states: np.ndarray, next_states: np.ndarray) -> np.ndarray:
        """Return whether each transition reaches the machine's next checkpoint."""
        live = ~self.dead[next_states]
        return np.asarray((self.distance[next_states] < self.distance[states]) & live)

    def combine(
        self,
        machine: np.ndarray,
        intrinsic: np.ndarray | None,
        progress: np.ndarray,
    ) -> np.ndarray:
        """Combine ``R_m`` and ``R_int`` as ``config.combine`` says (before shaping)."""
        c = self.config
        if c.combine == "extrinsic":
            return machine
        if intrinsic is None:
            raise ValueError(f"combine = {c.combine!r} needs the curiosity bonus")
        bonus = c.intrinsic_weight * intrinsic
        if c.combine == "paper":
            return np.asarray(np.where(progress, machine, bonus))
        if c.combine == "sum":
            return np.asarray(machine + bonus)
        return np.asarray(bonus)
