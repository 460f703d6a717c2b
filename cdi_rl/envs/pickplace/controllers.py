"""Scripted, stateless controllers: observation -> action, the default executor policies.

Every controller reads only the observation (never the simulator), so a learned policy could take
its place. Motions are straight lines at the world's full speed, so the last step of a motion
lands exactly on its target.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from cdi_rl.envs.pickplace.layout import WorldConfig
from cdi_rl.envs.pickplace.observation import field_slice

__all__ = [
    "ControllerConfig",
    "Controllers",
    "Policy",
]

Policy = Callable[[np.ndarray], np.ndarray]
"""A policy: observation -> 4-D action in ``[-1, 1]``."""

OPEN, CLOSE = -1.0, 1.0


@dataclass(frozen=True, slots=True)
class ControllerConfig:
    """Parameters of the scripted controllers (metres)."""

    carry_height: float = 0.15
    """Gripper height for carrying the can over the table in the base world."""
    rim_clearance: float = 0.08
    """Gap the oracle keeps between the held can's bottom and a raised drop bin's rim."""
    approach_height: float = 0.1
    """Height above the grasp point from which the gripper descends vertically onto the can."""
    align_tolerance: float = 0.002
    """Horizontal error below which the gripper counts as aligned."""
    detour_clearance: float = 0.05
    """Free gap kept between the held can and a pole when going around it."""


def _vec(o: np.ndarray, name: str) -> tuple[float, ...]:
    return tuple(float(v) for v in o[field_slice(name)])


@dataclass(frozen=True, slots=True)
class Controllers:
    """Factory of the scripted policies for a world."""

    world: WorldConfig = field(default_factory=WorldConfig)
    config: ControllerConfig = field(default_factory=ControllerConfig)

    def toward(self, o: np.ndarray, target: tuple[float, float, float], grip: float) -> np.ndarray:
        """Return the action moving straight to ``target`` at full speed with ``grip``."""
        gx, gy, gz = _vec(o, "gripper_pos")
        v = [target[0] - gx, target[1] - gy, target[2] - gz]
        norm = math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
        step = self.world.max_step
        scale = 1.0 / step if norm <= step else 1.0 / norm
        return np.array([v[0] * scale, v[1] * scale, v[2] * scale, grip], dtype=np.float32)

    def carry_to(
        self, o: np.ndarray, xy: tuple[float, float], height: float, grip: float
    ) -> np.ndarray:
        """Rise vertically to ``height`` if below it, then go straight to ``xy`` at that height."""
        gx, gy, gz = _vec(o, "gripper_pos")
        if gz < height - 1e-3 and math.hypot(xy[0] - gx, xy[1] - gy) > self.config.align_tolerance:
            return self.toward(o, (gx, gy, height), grip)
        return self.toward(o, (xy[0], xy[1], height), grip)

    def align_then(
        self, o: np.ndarray, xy: tuple[float, float], then_grip: float, hold_grip: float
    ) -> np.ndarray:
        """Move the held can's axis over ``xy`` at the current height, then apply ``then_grip``.

        Without a held can, stay still with ``then_grip``.
        """
        if o[field_slice("can_grasped").start] < 0.5:
            return np.array([0.0, 0.0, 0.0, then_grip], dtype=np.float32)
        gx, gy, gz = _vec(o, "gripper_pos")
        rx, ry, _ = _vec(o, "can_rel")
        tx, ty = xy[0] - rx, xy[1] - ry
        if math.hypot(tx - gx, ty - gy) > self.config.align_tolerance:
            return self.toward(o, (tx, ty, gz), hold_grip)
        return np.array([0.0, 0.0, 0.0, then_grip], dtype=np.float32)

    # --------------------------------------------------------------------------- base policies
    def reach_pick(self, o: np.ndarray) -> np.ndarray:
        """Go over the can at approach height, then down onto its grasp point (gripper open)."""
        w = self.world
        cx, cy, cz = _vec(o, "can_pos")
        grasp_z = cz - 0.5 * w.can_height + w.grasp_height
        gx, gy, gz = _vec(o, "gripper_pos")
        if math.hypot(cx - gx, cy - gy) > self.config.align_tolerance:
            high = max(grasp_z + self.config.approach_height, gz)
            return self.carry_to(o, (cx, cy), high, OPEN)
        return self.toward(o, (cx, cy, grasp_z), OPEN)

    def pick(self, o: np.ndarray) -> np.ndarray:
        """Close on the can, then lift it straight up to the carrying height."""
        gx, gy, _ = _vec(o, "gripper_pos")
        if o[field_slice("can_grasped").start] < 0.5:
            closed = o[field_slice("gripper_closed").start] > 0.5
            return np.array([0.0, 0.0, 0.0, OPEN if closed else CLOSE], dtype=np.float32)
        return self.toward(o, (gx, gy, self.config.carry_height), CLOSE)

    def reach_drop(self, o: np.ndarray) -> np.ndarray:
        """Carry the can straight to above the drop bin at the carrying height."""
        bx, by, _ = _vec(o, "drop_bin")
        return self.carry_to(o, (bx, by), self.config.carry_height, CLOSE)

    def drop(self, o: np.ndarray) -> np.ndarray:
        """Centre the can over the drop bin, then open the gripper."""
        bx, by, _ = _vec(o, "drop_bin")
        return self.align_then(o, (bx, by), OPEN, CLOSE)

    # --------------------------------------------------------------------------- oracle policies
    def reach_drop_high(self, o: np.ndarray) -> np.ndarray:
        """Carry the can to above the drop bin, its bottom ``rim_clearance`` above the bin's rim."""
        bx, by, _ = _vec(o, "drop_bin")
        rim = float(o[field_slice("drop_rim").start])
        below = -float(o[field_slice("can_rel").start + 2]) + 0.5 * self.world.can_height
        height = min(rim + below + self.config.rim_clearance, self.world.z_max)
        return self.carry_to(o, (bx, by), max(height, self.config.carry_height), CLOSE)

    def reach_drop_around(self, o: np.ndarray) -> np.ndarray:
        """Carry the can past the pole through a waypoint beside it, then to the drop bin."""
        px, py, pr = _vec(o, "pole")
        gx, _, _ = _vec(o, "gripper_pos")
        if o[field_slice("pole_present").start] < 0.5 or gx >= px:
            return self.reach_drop(o)
        side = -1.0 if py > 0.0 else 1.0
        gap = pr + self.world.can_radius + self.config.detour_clearance
        return self.carry_to(o, (px, py + side * gap), self.config.carry_height, CLOSE)

    def drop_through_hole(self, o: np.ndarray) -> np.ndarray:
        """Centre the can over the plate's hole, then open the gripper."""
        hx, hy, _ = _vec(o, "hole")
        return self.align_then(o, (hx, hy), OPEN, CLOSE)

    def visit(self, zone: str) -> Policy:
        """Return a policy moving the gripper (open, or closed on a held can) into ``zone``."""
        block = f"{zone}_zone"

        def policy(o: np.ndarray) -> np.ndarray:
            grip = CLOSE if o[field_slice("can_grasped").start] > 0.5 else OPEN
            x, y, z = _vec(o, block)
            return self.toward(o, (x, y, z), grip)

        return policy
