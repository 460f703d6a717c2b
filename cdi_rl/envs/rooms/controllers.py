"""Scripted, stateless controllers of the rooms world: observation -> action.

Every policy reads only the observation (never the simulator), so a learned policy could take
its place. Motions are straight lines at full speed, so the last step of a motion lands
exactly on its target; ``move`` goes through a doorway by two waypoints, one before the wall
and one after it, on the doorway's centre line.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from cdi_rl.envs.executors import Policy
from cdi_rl.envs.rooms.config import DOORS, ROOMS, RoomsConfig
from cdi_rl.envs.rooms.observation import field_slice

__all__ = ["CLOSE", "OPEN", "RoomsControllers", "keep_hand", "position"]

OPEN, CLOSE = -1.0, 1.0
"""The hand entry of an action that opens or closes the hand."""

_ROBOT = field_slice("robot")
_HAND = field_slice("hand_closed").start


def position(o: np.ndarray, name: str) -> tuple[float, float]:
    """Return the two entries of the block ``name`` of ``o`` (a position)."""
    s = field_slice(name)
    return float(o[s.start]), float(o[s.start + 1])


def keep_hand(o: np.ndarray) -> float:
    """Return the hand entry that leaves the hand as it is."""
    return CLOSE if o[_HAND] > 0.5 else OPEN


@dataclass(frozen=True, slots=True)
class RoomsControllers:
    """Factory of the scripted policies of the rooms world.

    :ivar config: the world's constants.
    :ivar align: distance (m) from a doorway's centre line below which the robot counts as
        lined up with it.
    """

    config: RoomsConfig = field(default_factory=RoomsConfig)
    align: float = 0.002

    def toward(self, o: np.ndarray, target: tuple[float, float], hand: float) -> np.ndarray:
        """Return the action moving straight to ``target`` at full speed with ``hand``."""
        x, y = float(o[_ROBOT.start]), float(o[_ROBOT.start + 1])
        vx, vy = target[0] - x, target[1] - y
        norm = math.hypot(vx, vy)
        step = self.config.max_step
        scale = 1.0 / step if norm <= step else 1.0 / norm
        return np.array([vx * scale, vy * scale, hand], dtype=np.float32)

    def reach(self, item: str) -> Policy:
        """Return the policy driving (hand open) onto the seen ``item``; still while unseen."""
        seen = field_slice(f"{item}_seen").start

        def policy(o: np.ndarray) -> np.ndarray:
            if o[seen] < 0.5:
                return np.array([0.0, 0.0, OPEN], dtype=np.float32)
            return self.toward(o, position(o, f"{item}_pos"), OPEN)

        return policy

    def pick(self, item: str) -> Policy:
        """Return the policy closing the hand on ``item`` (re-opening an empty closed hand)."""
        held = field_slice(f"{item}_held").start

        def policy(o: np.ndarray) -> np.ndarray:
            empty_closed = o[_HAND] > 0.5 and o[held] < 0.5
            return np.array([0.0, 0.0, OPEN if empty_closed else CLOSE], dtype=np.float32)

        return policy

    def drop(self, o: np.ndarray) -> np.ndarray:
        """Open the hand where the robot is."""
        return np.array([0.0, 0.0, OPEN], dtype=np.float32)

    def move(self, door: str, to: str) -> Policy:
        """Return the policy going through ``door`` into the room ``to``, hand as it is.

        Before the wall and off the doorway's centre line it heads for the waypoint in front of
        the opening; lined up, or past the wall's centre line, for the waypoint behind it.
        """
        side = 1.0 if ROOMS.index(to) > ROOMS.index(DOORS[door][0]) else -1.0
        cfg = self.config
        offset = cfg.wall_half + cfg.robot_radius + cfg.approach

        def policy(o: np.ndarray) -> np.ndarray:
            wx, wy = position(o, f"{door}_pos")
            x, y = float(o[_ROBOT.start]), float(o[_ROBOT.start + 1])
            lined_up = side * (x - wx) >= 0.0 or abs(y - wy) <= self.align
            target = (wx + side * offset if lined_up else wx - side * offset, wy)
            return self.toward(o, target, keep_hand(o))

        return policy

    def goto(self, point: tuple[float, float]) -> Policy:
        """Return the policy driving straight to ``point``, hand as it is."""

        def policy(o: np.ndarray) -> np.ndarray:
            return self.toward(o, point, keep_hand(o))

        return policy

    def visit(self, pad: str) -> Policy:
        """Return the policy driving onto ``pad``, hand as it is (a held item stays held)."""

        def policy(o: np.ndarray) -> np.ndarray:
            return self.toward(o, position(o, f"{pad}_pos"), keep_hand(o))

        return policy
