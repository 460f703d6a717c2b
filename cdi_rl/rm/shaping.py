"""Potential-based shaping over reward-machine states.

``F(u, u') = gamma * Phi(u') - Phi(u)`` (Ng, Harada & Russell, 1999), with ``Phi`` from value
iteration over the machine or from its distances to acceptance; ``Phi = 0`` in states that end an
episode, which keeps optimal policies unchanged. See docs/reward_machines.md for the sign.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Literal

import numpy as np

if TYPE_CHECKING:
    from cdi_rl.rm.machine import RewardMachine

__all__ = ["PotentialShaping", "machine_shaping", "machine_values"]


@dataclass(frozen=True, slots=True)
class PotentialShaping:
    """Potential-based shaping over machine states.

    :ivar potential: ``Φ(u)`` per machine state (0 for states that end an episode).
    :ivar gamma: the agent's discount.
    """

    potential: tuple[float, ...]
    gamma: float
    _phi: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "_phi", np.asarray(self.potential, dtype=np.float64))

    def reward(self, state: int, next_state: int) -> float:
        """Return ``gamma * Φ(next_state) - Φ(state)``."""
        return self.gamma * self.potential[next_state] - self.potential[state]

    def rewards(self, states: np.ndarray, next_states: np.ndarray) -> np.ndarray:
        """Return the shaping term elementwise for arrays of machine states (``float32``)."""
        shaped = self.gamma * self._phi[next_states] - self._phi[states]
        return np.asarray(shaped, dtype=np.float32)


def machine_values(
    rm: RewardMachine, gamma: float, *, tol: float = 1e-9, max_iter: int = 100_000
) -> np.ndarray:
    """Return optimal machine-state values by value iteration.

    The machine is read as a deterministic MDP whose actions are its edges (an agent that can
    produce any label): ``V(u) = max_e r_e + gamma * V(target_e)``, with ``V = 0`` in the
    machine's terminal (accepting or dead) states, where the episode ends.

    :param gamma: the discount, ``0 ≤ gamma ≤ 1`` (``1`` only when no cycle pays a positive
        reward, else value iteration does not converge).
    :raises ValueError: ``gamma`` out of range, or no convergence within ``max_iter`` sweeps.
    """
    if not 0 <= gamma <= 1:
        raise ValueError(f"gamma must lie in [0, 1], not {gamma}")
    terminal = rm.terminal
    out: list[list[tuple[int, float]]] = [[] for _ in range(rm.n_states)]
    for e in rm.edges:
        out[e.source].append((e.target, e.reward))
    v = np.zeros(rm.n_states)
    for _ in range(max_iter):
        new = np.array(
            [
                0.0 if u in terminal or not out[u] else max(r + gamma * v[t] for t, r in out[u])
                for u in range(rm.n_states)
            ]
        )
        if np.max(np.abs(new - v), initial=0.0) <= tol:
            return new
        v = new
    raise ValueError("value iteration did not converge: a positive-reward cycle with gamma=1?")


def machine_shaping(
    rm: RewardMachine,
    *,
    gamma: float,
    sign: float,
    potential: Literal["value", "distance"] = "value",
    gamma_vi: float | None = None,
    scale: float = 1.0,
) -> PotentialShaping:
    """Return potential-based shaping ``F(u, u') = gamma * Φ(u') - Φ(u)`` for a machine.

    ``Φ(u) = sign · scale · V(u)`` (``potential="value"``, :func:`machine_values` with
    ``gamma_vi``, default ``gamma``) or ``Φ(u) = sign · scale · d(u)`` (``"distance"``: edges to
    acceptance, dead states one more than the farthest live one). ``Φ`` is 0 in terminal
    states. On an optimal edge of reward ``r``,
    ``r + F = r + sign · ((gamma - gamma_vi) · V(u') - r)``: ``sign=-1`` doubles the progress
    signal, ``sign=+1`` cancels it (equal discounts). For distances, ``sign=-1`` makes ``Φ``
    grow towards acceptance. ``sign`` and ``gamma`` are never implicit.

    :raises ValueError: ``sign`` is not ±1 or ``potential`` is unknown.
    """
    if sign not in (1, -1):
        raise ValueError(f"sign must be +1 or -1, not {sign}")
    if potential == "value":
        base = machine_values(rm, gamma if gamma_vi is None else gamma_vi)
    elif potential == "distance":
        dist = rm.automaton.distances()
        far = max((d for d in dist if d is not None), default=0) + 1
        base = np.array([far if d is None else d for d in dist], dtype=float)
    else:
        raise ValueError(f"potential must be 'value' or 'distance', not {potential!r}")
    phi = sign * scale * base
    phi[list(rm.terminal)] = 0.0
    return PotentialShaping(tuple(float(p) for p in phi), gamma)
