"""Object-directed exploration of the pick-and-place worlds: a poke for every perceived landmark.

Curiosity (the ICM) rewards what the agent cannot predict, but a random-walk start finds a 6 cm
sensor zone in about 1% of 100-step episodes (measured, ``docs/adapt.md``). The perceived
world offers a better start: the observation lists objects (zones, a hole, the bins). A *poke*
is a short scripted episode from ``s_f`` that goes to one landmark and either keeps the gripper
as it was or toggles it there; two approach styles (straight, or over the top). The pokes are
the same for every novelty and know nothing of which object matters: they only give the
symbolic learner experience to imagine with. :mod:`cdi_rl.cdi.exploration` runs them; their
transitions go to ``T_k``, the replay buffer and the step count (they are env steps like any
other).
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from cdi_rl.envs.pickplace.observation import field_slice

__all__ = ["Poke", "PokePolicy", "landmarks", "poke_policies", "pokes"]

Point = tuple[float, float, float]


def _at(obs: np.ndarray, name: str) -> np.ndarray:
    return np.asarray(obs[field_slice(name)], dtype=np.float64)


def landmarks(obs: np.ndarray) -> dict[str, Point]:
    """Return the perceived landmarks of a pick-and-place observation, as points to visit.

    Zones at their centre, the hole 0.1 m above the plate, the bins 0.15 m above their floor
    (and above the rim).
    """
    out: dict[str, Point] = {}
    for zone in ("lock", "switch"):
        if _at(obs, f"{zone}_present")[0] > 0.5:
            x, y, z = _at(obs, f"{zone}_zone")
            out[zone] = (float(x), float(y), float(z))
    rim = float(_at(obs, "drop_rim")[0])
    if _at(obs, "hole_present")[0] > 0.5:
        x, y, _ = _at(obs, "hole")
        out["hole"] = (float(x), float(y), rim + 0.1)
    for name in ("pick_bin", "drop_bin"):
        x, y, floor = _at(obs, name)
        top = max(float(floor) + 0.15, rim + 0.1 if name == "drop_bin" else 0.0)
        out[name] = (float(x), float(y), top)
    return out


@dataclass(frozen=True, slots=True)
class Poke:
    """One scripted visit: where, how (``"straight"``/``"over"``), whether to toggle there."""

    landmark: str
    target: Point
    approach: str
    toggle: bool

    def policy(self, controllers: Any, grip: float, high: float = 0.4) -> PokePolicy:
        """Return the poke's policy (it toggles once on arrival, then waits)."""
        return PokePolicy(self, controllers, grip, high)


class PokePolicy:
    """``obs -> action`` of a :class:`Poke`; :attr:`waited` counts the steps since arrival.

    :ivar wait: the steps it waits after arrival before it is :attr:`done`.
    """

    def __init__(
        self, poke: Poke, controllers: Any, grip: float, high: float, wait: int = 5
    ) -> None:
        self.poke, self.controllers, self.grip, self.high = poke, controllers, grip, high
        self.wait = wait
        self.waited = -1
        self._pos = field_slice("gripper_pos")

    @property
    def done(self) -> bool:
        """Return whether it has waited :attr:`wait` steps since arrival."""
        return self.waited >= self.wait

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        """Return the next action."""
        pos = np.asarray(obs[self._pos], dtype=np.float64)
        target = np.asarray(self.poke.target)
        grip = self.grip
        if self.waited >= 0 or np.linalg.norm(pos - target) < 0.01:
            self.waited += 1
            return np.array([0.0, 0.0, 0.0, -grip if self.poke.toggle else grip], np.float32)
        if self.poke.approach == "over" and np.linalg.norm(pos[:2] - target[:2]) > 0.01:
            height = max(self.high, float(target[2]))
            return np.asarray(
                self.controllers.carry_to(obs, (float(target[0]), float(target[1])), height, grip)
            )
        return np.asarray(self.controllers.toward(obs, self.poke.target, grip))


def pokes(obs: np.ndarray, order: Mapping[str, Point] | None = None) -> Iterator[Poke]:
    """Yield the pokes of the landmarks perceived in ``obs`` (the start state ``s_f``)."""
    marks = landmarks(obs) if order is None else order
    for name, point in marks.items():
        for approach in ("straight", "over"):
            for toggle in (False, True):
                yield Poke(name, point, approach, toggle)


def poke_policies(obs: np.ndarray, controllers: Any) -> list[PokePolicy]:
    """Return a fresh policy for every poke of ``obs``, keeping the gripper as ``obs`` has it."""
    grip = 1.0 if obs[field_slice("gripper_closed")][0] > 0.5 else -1.0
    return [poke.policy(controllers, grip) for poke in pokes(obs)]
