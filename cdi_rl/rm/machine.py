"""Reward machines: automata whose edges pay rewards, for RL with imaginary plans.

A :class:`RewardMachine` reads, after each environment step, the symbolic state the agent is in and
moves along the edge whose guard holds, paying that edge's reward. Rewards come from a
:class:`RewardConfig` and the automaton's distances to acceptance (the plan's checkpoints);
:class:`~cdi_rl.rm.shaping.PotentialShaping` adds ``gamma * Φ(u') - Φ(u)`` with ``Φ`` from value
iteration over the machine; :meth:`RewardMachine.counterfactual` gives, for a batch of labels, the
next machine state and reward from *every* machine state (CRM, Toro Icarte et al., 2022).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from cdi_plan.model import Atom, State
from cdi_rl.automata import Automaton, plan_automaton, progression_automaton
from cdi_rl.ltl import Atomic, Formula, parse
from cdi_rl.ltl.plan import plan_formula
from cdi_rl.rm.compile import CompiledGuard, Cubes, CubeTable, compile_cubes, guard_cubes
from cdi_rl.rm.labelling import LabelingFunction

__all__ = ["RMEdge", "RewardConfig", "RewardMachine"]


@dataclass(frozen=True, slots=True)
class RewardConfig:
    """How a machine built from an automaton pays.

    Let ``d(u)`` be the fewest edges (letters) from ``u`` to acceptance and ``d_0`` the initial
    state's. A *progress* edge ``u → v`` has ``d(v) = d(u) - 1`` and reaches checkpoint
    ``j = d_0 - d(u)`` (0-based; for a plan's chain machine, exactly plan checkpoint ``j + 1``).
    """

    checkpoint: float = 1.0
    """``R_m``: paid for the ``j``-th checkpoint (0-based) as ``checkpoint · growth**j``."""
    goal: float = 1.0
    """Paid in addition on an edge into an accepting state from a non-accepting one."""
    growth: float = 1.0
    """Factor by which each checkpoint pays more than the one before (``> 0``)."""
    step: float = 0.0
    """Paid on every other edge out of a live, non-accepting state (e.g. ``-0.01``)."""
    violation: float = 0.0
    """Paid on an edge from a live state into a dead one (the plan can no longer succeed)."""

    def __post_init__(self) -> None:
        if not self.growth > 0:
            raise ValueError(f"growth must be positive, not {self.growth}")


@dataclass(frozen=True, slots=True)
class RMEdge:
    """A transition ``source → target`` on letters that satisfy ``guard``, paying ``reward``."""

    source: int
    target: int
    guard: Formula
    reward: float


@dataclass(frozen=True, slots=True)
class RewardMachine:
    """A reward machine over symbolic states.

    :ivar atoms: the atomic formulas the guards read; bit ``i`` of a label mask is ``atoms[i]``.
    :ivar states: per machine state, the formula the rest of the episode must satisfy.
    :ivar initial: the initial machine state.
    :ivar accepting: the accepting machine states (the plan is complete).
    :ivar edges: the transitions with their rewards; the guards out of a state are exclusive and
        complete.
    :ivar labels: the machine's labelling function (masks of ``atoms``, cached per state).
    """

    atoms: tuple[Atomic, ...]
    states: tuple[Formula, ...]
    initial: int
    accepting: frozenset[int]
    edges: tuple[RMEdge, ...]
    labels: LabelingFunction = field(init=False, repr=False, compare=False)
    _out: tuple[tuple[tuple[CompiledGuard, int, float], ...], ...] = field(
        init=False, repr=False, compare=False
    )
    _cubes: tuple[tuple[tuple[Cubes, int, float], ...], ...] = field(
        init=False, repr=False, compare=False
    )
    _steps: dict[tuple[int, int], tuple[int, float]] = field(init=False, repr=False, compare=False)
    _columns: dict[int, tuple[np.ndarray, np.ndarray]] = field(
        init=False, repr=False, compare=False
    )
    _dead: frozenset[int] = field(init=False, repr=False, compare=False)
    _table: list[CubeTable] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        n = len(self.states)
        if not 0 <= self.initial < n or any(not 0 <= u < n for u in self.accepting):
            raise ValueError("initial and accepting states must be state indices")
        index = {a: i for i, a in enumerate(self.atoms)}
        out: list[list[tuple[CompiledGuard, int, float]]] = [[] for _ in self.states]
        cubes: list[list[tuple[Cubes, int, float]]] = [[] for _ in self.states]
        for e in self.edges:
            if not (0 <= e.source < n and 0 <= e.target < n):
                raise ValueError(f"edge {e.source} -> {e.target} leaves the machine")
            dnf = guard_cubes(e.guard, index)
            out[e.source].append((compile_cubes(dnf), e.target, e.reward))
            cubes[e.source].append((dnf, e.target, e.reward))
        object.__setattr__(self, "_cubes", tuple(tuple(c) for c in cubes))
        object.__setattr__(self, "_dead", _dead_states(n, self.accepting, self.edges))
        object.__setattr__(self, "labels", LabelingFunction(self.atoms))
        object.__setattr__(self, "_out", tuple(tuple(o) for o in out))
        object.__setattr__(self, "_steps", {})
        object.__setattr__(self, "_columns", {})
        object.__setattr__(self, "_table", [])

    # -- construction ---------------------------------------------------------------------

    @classmethod
    def from_automaton(
        cls, automaton: Automaton, config: RewardConfig | None = None
    ) -> RewardMachine:
        """Attach rewards to an automaton's edges following ``config``."""
        config = config or RewardConfig()
        dist = automaton.distances()
        d0 = dist[automaton.initial]
        edges = tuple(
            RMEdge(
                e.source,
                e.target,
                e.guard,
                _edge_reward(e.source, e.target, dist, d0, automaton.accepting, config),
            )
            for e in automaton.edges
        )
        return cls(automaton.atoms, automaton.states, automaton.initial, automaton.accepting, edges)

    @classmethod
    def from_plan(
        cls,
        states: Sequence[State],
        actions: Sequence[Atom | None] | None = None,
        config: RewardConfig | None = None,
        **options: Any,
    ) -> RewardMachine:
        """Build the machine of a plan's symbolic trace ``s_0 … s_n``.

        ``options`` go to :func:`~cdi_rl.ltl.plan.plan_formula`. A plan with no step (or no step
        that changes anything) gives a one-state machine that accepts at once.
        """
        plan = plan_formula(states, actions, **options)
        return cls.from_automaton(plan_automaton(plan), config)

    @classmethod
    def from_formula(
        cls, formula: Formula | str, config: RewardConfig | None = None, **options: Any
    ) -> RewardMachine:
        """Build the machine of any LTLf formula by progression (``options`` go there)."""
        if isinstance(formula, str):
            formula = parse(formula)
        return cls.from_automaton(progression_automaton(formula, **options), config)

    # -- structure ------------------------------------------------------------------------

    @property
    def automaton(self) -> Automaton:
        """Return the machine without its rewards."""
        from cdi_rl.automata import Edge

        edges = tuple(Edge(e.source, e.target, e.guard) for e in self.edges)
        return Automaton(self.atoms, self.states, self.initial, self.accepting, edges)

    @property
    def n_states(self) -> int:
        """Return the number of machine states."""
        return len(self.states)

    @property
    def dead(self) -> frozenset[int]:
        """Return the states from which acceptance is unreachable."""
        return self._dead

    @property
    def terminal(self) -> frozenset[int]:
        """Return the states that end an episode: accepting and dead ones."""
        return self.accepting | self.dead

    def one_hot(self, state: int) -> np.ndarray:
        """Return the one-hot ``float32`` encoding of a machine state."""
        vec = np.zeros(self.n_states, dtype=np.float32)
        vec[state] = 1.0
        return vec

    # -- stepping -------------------------------------------------------------------------

    def step(self, state: int, symbolic: State) -> tuple[int, float]:
        """Return the next machine state and the reward after reaching ``symbolic``."""
        return self.step_mask(state, self.labels.mask(symbolic))

    def step_mask(self, state: int, mask: int) -> tuple[int, float]:
        """Return the next machine state and the reward for a label mask."""
        key = (state, mask)
        hit = self._steps.get(key)
        if hit is None:
            hit = self._transition(state, mask)
            if len(self._steps) >= 1 << 18:
                self._steps.clear()
            self._steps[key] = hit
        return hit

    def _transition(self, state: int, mask: int) -> tuple[int, float]:
        for guard, target, reward in self._out[state]:
            if guard(mask):
                return target, reward
        raise ValueError(f"no edge out of machine state {state} accepts label mask {mask:#x}")

    def run(self, trace: Sequence[State]) -> tuple[list[int], list[float]]:
        """Return the machine states visited (initial first) and the rewards paid on ``trace``."""
        visited, rewards = [self.initial], []
        for symbolic in trace:
            nxt, reward = self.step(visited[-1], symbolic)
            visited.append(nxt)
            rewards.append(reward)
        return visited, rewards

    # -- counterfactual experience ----------------------------------------------------------

    def masks(self, labels: np.ndarray | Sequence[int]) -> np.ndarray:
        """Return label masks from a ``(batch, len(atoms))`` boolean array or from masks."""
        arr = np.asarray(labels)
        if arr.ndim == 1:
            return arr
        if arr.ndim != 2 or arr.shape[1] != len(self.atoms):
            raise ValueError(f"labels must have shape (batch, {len(self.atoms)}), not {arr.shape}")
        if len(self.atoms) <= 62:
            weights = np.left_shift(np.int64(1), np.arange(len(self.atoms), dtype=np.int64))
            return np.asarray(arr.astype(np.int64) @ weights, dtype=np.int64)
        packed = np.packbits(arr.astype(bool), axis=1, bitorder="little")
        return np.array([int.from_bytes(row.tobytes(), "little") for row in packed], dtype=object)

    def counterfactual(self, labels: np.ndarray | Sequence[int]) -> tuple[np.ndarray, np.ndarray]:
        """Return the next state and reward from every machine state, for a batch of labels.

        :param labels: the labels of the batch's next symbolic states: ``(batch, len(atoms))``
            booleans (as :meth:`LabelingFunction.bits` gives) or ``(batch,)`` masks.
        :returns: ``next_states`` (``int64``) and ``rewards`` (``float32``), each of shape
            ``(n_states, batch)``: entry ``[u, b]`` is the step from machine state ``u``.
        """
        masks = self.masks(labels)
        unique, inverse = np.unique(masks, return_inverse=True)
        inverse = inverse.reshape(-1)
        fresh = [int(m) for m in unique if int(m) not in self._columns]
        if len(fresh) > _VECTORISE_AFTER and masks.dtype == np.int64:
            nxt, rew = self._vectorised(unique)
            self._remember(unique, nxt, rew)
            return nxt[:, inverse], rew[:, inverse]
        cols = [self._column(int(m)) for m in unique]
        if not cols:
            empty = (self.n_states, 0)
            return np.zeros(empty, dtype=np.int64), np.zeros(empty, dtype=np.float32)
        nxt = np.stack([c[0] for c in cols], axis=1)
        rew = np.stack([c[1] for c in cols], axis=1)
        return nxt[:, inverse], rew[:, inverse]

    def _remember(self, masks: np.ndarray, nxt: np.ndarray, rew: np.ndarray) -> None:
        """Cache the per-state steps of labels computed together (columns are views)."""
        if len(self._columns) + len(masks) > 1 << 16:
            self._columns.clear()
        for j, mask in enumerate(masks.tolist()):
            self._columns[mask] = (nxt[:, j], rew[:, j])

    def _vectorised(self, masks: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        if not self._table:
            self._table.append(CubeTable.build(self._cubes))
        return self._table[0].evaluate(masks)

    def _column(self, mask: int) -> tuple[np.ndarray, np.ndarray]:
        hit = self._columns.get(mask)
        if hit is None:
            steps = [self.step_mask(u, mask) for u in range(self.n_states)]
            hit = (
                np.array([s[0] for s in steps], dtype=np.int64),
                np.array([s[1] for s in steps], dtype=np.float32),
            )
            if len(self._columns) >= 1 << 16:
                self._columns.clear()
            self._columns[mask] = hit
        return hit


_VECTORISE_AFTER = 16
"""Labels not seen before above which counterfactual steps are computed with numpy."""


def _dead_states(n: int, accepting: frozenset[int], edges: Sequence[RMEdge]) -> frozenset[int]:
    into: dict[int, list[int]] = {}
    for e in edges:
        into.setdefault(e.target, []).append(e.source)
    alive, stack = set(accepting), list(accepting)
    while stack:
        for u in into.get(stack.pop(), ()):
            if u not in alive:
                alive.add(u)
                stack.append(u)
    return frozenset(range(n)) - alive


def _edge_reward(
    u: int,
    v: int,
    dist: tuple[int | None, ...],
    d0: int | None,
    accepting: frozenset[int],
    config: RewardConfig,
) -> float:
    du, dv = dist[u], dist[v]
    if du is None:
        return 0.0
    if dv is None:
        return float(config.violation)
    if dv < du and d0 is not None:  # then dv == du - 1: one letter lowers d by at most one
        reward = config.checkpoint * config.growth ** max(d0 - du, 0)
        return float(reward + (config.goal if v in accepting and u not in accepting else 0.0))
    return 0.0 if u in accepting else float(config.step)
