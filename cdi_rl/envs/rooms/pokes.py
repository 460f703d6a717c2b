"""Landmark pokes of the rooms world: short scripted visits from a failure state.

From ``s_f`` the robot visits each landmark it perceives (a pad, an item lying on the floor,
the far side of each doorway of its room) and there either keeps its hand as it was or
toggles it, then waits a step. The pokes know nothing of which landmark matters; they give
the symbolic learner experience to imagine with (a button pressed, a key picked up, a door
pushed). Each :class:`RoomsPoke` satisfies :class:`cdi_rl.envs.world.Poke`.
"""

from __future__ import annotations

import math

import numpy as np

from cdi_rl.envs.executors import Policy
from cdi_rl.envs.rooms.config import DOORS, ITEMS, PADS, RoomsConfig
from cdi_rl.envs.rooms.controllers import CLOSE, OPEN, RoomsControllers, keep_hand, position
from cdi_rl.envs.rooms.detector import RoomsDetector
from cdi_rl.envs.rooms.observation import field_slice

__all__ = ["RoomsPoke", "landmarks", "pokes"]

Point = tuple[float, float]


class RoomsPoke:
    """Drive to ``target`` with ``drive``; on arrival toggle the hand (or not) and wait.

    :param landmark: what is visited (``button``, ``key``, ``d2``...).
    :param target: where the visit ends.
    :param drive: the policy that gets there.
    :param toggle: whether to open a closed hand (close an open one) on arrival.
    :param budget: the most steps the poke takes (it gives up at an obstacle it cannot pass).
    :param wait: steps spent on arrival.
    """

    def __init__(
        self, landmark: str, target: Point, drive: Policy, toggle: bool, budget: int, wait: int = 2
    ) -> None:
        self.landmark, self.target, self.drive, self.toggle = landmark, target, drive, toggle
        self.budget, self.wait = budget, wait
        self.steps = 0
        self._hand: float | None = None

    @property
    def done(self) -> bool:
        """Return whether the poke has waited on arrival or spent its budget."""
        return self.steps >= self.budget or self.wait <= 0

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        """Return the next action."""
        self.steps += 1
        s = field_slice("robot")
        x, y = float(obs[s.start]), float(obs[s.start + 1])
        if self._hand is None and math.hypot(x - self.target[0], y - self.target[1]) < 1e-3:
            kept = keep_hand(obs)
            self._hand = (OPEN if kept == CLOSE else CLOSE) if self.toggle else kept
        if self._hand is None:
            return self.drive(obs)
        self.wait -= 1
        return np.array([0.0, 0.0, self._hand], dtype=np.float32)

    def __repr__(self) -> str:
        return f"RoomsPoke({self.landmark!r}, toggle={self.toggle})"


def landmarks(
    obs: np.ndarray, cfg: RoomsConfig, c: RoomsControllers
) -> dict[str, tuple[Point, Policy]]:
    """Return the perceived landmarks of ``obs``: name -> (where a visit ends, how to get there).

    Pads and items lying on the floor (seen) are visited straight; a doorway of the robot's
    room is visited on its far side, through the opening (pushing its door).
    """
    out: dict[str, tuple[Point, Policy]] = {}
    for pad in PADS:
        if obs[field_slice(f"{pad}_present").start] > 0.5:
            point = position(obs, f"{pad}_pos")
            out[pad] = (point, c.visit(pad))
    for item in ITEMS:
        seen = obs[field_slice(f"{item}_seen").start] > 0.5
        if seen and obs[field_slice(f"{item}_held").start] < 0.5:
            point = position(obs, f"{item}_pos")
            out[item] = (point, c.goto(point))
    room = RoomsDetector(cfg).room_of(float(obs[0]), cfg.robot_radius)
    offset = cfg.wall_half + cfg.robot_radius + cfg.approach
    for door, rooms in DOORS.items():
        if room in rooms:
            to = rooms[1 - rooms.index(room)]
            wx, wy = position(obs, f"{door}_pos")
            side = 1.0 if to == rooms[1] else -1.0
            out[door] = ((wx + side * offset, wy), c.move(door, to))
    return out


def pokes(obs: np.ndarray, cfg: RoomsConfig, c: RoomsControllers) -> list[RoomsPoke]:
    """Return the pokes from ``obs``: every landmark, keeping the hand and toggling it."""
    x, y = float(obs[0]), float(obs[1])
    out = []
    for name, (point, drive) in landmarks(obs, cfg, c).items():
        budget = int(2.0 * math.dist((x, y), point) / cfg.max_step) + 10
        out += [RoomsPoke(name, point, drive, toggle, budget) for toggle in (False, True)]
    return out
