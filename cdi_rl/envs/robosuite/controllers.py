"""Scripted policies for the robosuite world: the tabletop controllers, adapted to a real arm.

The tabletop's controllers assume motions land exactly on their targets. On the Panda under
``OSC_POSITION`` an action sets the controller's goal, the arm lags it by a few steps and sags
by millimetres under the can's weight, and the fingers need several steps to close. The
differences, all still stateless and reading only the observation:

- tolerances of a few millimetres instead of exact arrival (:class:`RobosuiteControllerConfig`);
- ``pick`` keeps the gripper closing (it never re-opens to retry) and lifts once both finger
  pads touch the can;
- the drops lower the can to 0.035 above the rim (or plate) before opening, so it falls a few
  centimetres and stays upright, then back off upwards;
- ``reach_drop_around`` passes the pole on the robot's side (the far side is at the arm's reach).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from cdi_rl.envs.pickplace.controllers import CLOSE, OPEN, ControllerConfig, Controllers
from cdi_rl.envs.pickplace.layout import WorldConfig
from cdi_rl.envs.pickplace.observation import field_slice
from cdi_rl.envs.robosuite.layout import ROBOSUITE_WORLD

__all__ = ["RobosuiteControllerConfig", "RobosuiteControllers"]


def _default_config() -> ControllerConfig:
    return ControllerConfig(
        carry_height=0.17,
        rim_clearance=0.08,
        approach_height=0.08,
        align_tolerance=0.006,
        detour_clearance=0.08,
    )


@dataclass(frozen=True, slots=True)
class RobosuiteControllerConfig:
    """Tolerances of the robosuite controllers (metres)."""

    height_tolerance: float = 0.025
    """Height error below which a rise counts as done before moving horizontally."""
    release_clearance: float = 0.035
    """Gap between the can's bottom and the rim (or plate) when the drops open the gripper."""
    lower_tolerance: float = 0.01
    """Height error below which the drops count the can as lowered."""
    align_clearance: float = 0.05
    """The drops move the can sideways with its bottom at least this far above the surface."""
    hole_clearance: float = 0.01
    """``drop_through_hole`` opens with the can's bottom this far above the plate."""
    hole_align_tolerance: float = 0.006
    """``drop_through_hole`` centres the can over the hole to within this distance."""
    back_off: float = 0.02
    """How far above itself a drop sets the goal once the can is released."""
    hand_reach: float = 0.14
    """How far in front of the grasp site (along ``x``) the Panda's hand reaches, plus a margin."""
    corner_cut: float = 0.04
    """``reach_drop_around`` heads for the bin once this close (along x) to the pole's line."""


def _vec(o: np.ndarray, name: str) -> tuple[float, ...]:
    return tuple(float(v) for v in o[field_slice(name)])


def _held(o: np.ndarray) -> bool:
    return bool(o[field_slice("can_grasped").start] > 0.5)


@dataclass(frozen=True, slots=True)
class RobosuiteControllers(Controllers):
    """The scripted policies for :class:`~cdi_rl.envs.robosuite.env.RobosuitePickPlaceEnv`."""

    world: WorldConfig = field(default_factory=lambda: ROBOSUITE_WORLD)
    config: ControllerConfig = field(default_factory=_default_config)
    arm: RobosuiteControllerConfig = field(default_factory=RobosuiteControllerConfig)

    def carry_to(
        self, o: np.ndarray, xy: tuple[float, float], height: float, grip: float
    ) -> np.ndarray:
        """Rise to ``height`` if clearly below it, then go straight to ``xy`` at that height."""
        gx, gy, gz = _vec(o, "gripper_pos")
        far = math.hypot(xy[0] - gx, xy[1] - gy) > self.config.align_tolerance
        if gz < height - self.arm.height_tolerance and far:
            return self.toward(o, (gx, gy, height), grip)
        return self.toward(o, (xy[0], xy[1], height), grip)

    def pick(self, o: np.ndarray) -> np.ndarray:
        """Close on the can without moving; once both pads touch it, lift to carrying height."""
        gx, gy, _ = _vec(o, "gripper_pos")
        if not _held(o):
            return np.array([0.0, 0.0, 0.0, CLOSE], dtype=np.float32)
        return self.toward(o, (gx, gy, self.config.carry_height), CLOSE)

    def _lower_then_open(
        self,
        o: np.ndarray,
        xy: tuple[float, float],
        surface: float,
        clearance: float,
        tolerance: float,
    ) -> np.ndarray:
        """Centre the held can over ``xy``, lower it to ``clearance`` above ``surface``, open."""
        gx, gy, gz = _vec(o, "gripper_pos")
        if not _held(o):  # released: back off upwards, so the gripper is not near the can
            return self.toward(o, (gx, gy, gz + self.arm.back_off), OPEN)
        rx, ry, rz = _vec(o, "can_rel")
        tx, ty = xy[0] - rx, xy[1] - ry
        below = -rz + 0.5 * self.world.can_height  # gripper height above the can's bottom
        tz = surface + clearance + below
        if math.hypot(tx - gx, ty - gy) > tolerance:  # align high enough to clear the surface
            high = surface + self.arm.align_clearance + below
            return self.toward(o, (tx, ty, max(gz, high)), CLOSE)
        if gz > tz + self.arm.lower_tolerance:
            return self.toward(o, (tx, ty, tz), CLOSE)
        return np.array([0.0, 0.0, 0.0, OPEN], dtype=np.float32)

    def _rim(self, o: np.ndarray) -> float:
        return float(o[field_slice("drop_rim").start])

    def drop(self, o: np.ndarray) -> np.ndarray:
        """Centre the can over the drop bin, lower it to just above the rim, open."""
        bx, by, _ = _vec(o, "drop_bin")
        arm = self.arm
        return self._lower_then_open(
            o, (bx, by), self._rim(o), arm.release_clearance, self.config.align_tolerance
        )

    def drop_through_hole(self, o: np.ndarray) -> np.ndarray:
        """Centre the can over the hole (to 0.006), lower it to 0.01 above the plate, open."""
        hx, hy, _ = _vec(o, "hole")
        arm = self.arm
        plate = self._rim(o) + 0.01
        return self._lower_then_open(
            o, (hx, hy), plate, arm.hole_clearance, arm.hole_align_tolerance
        )

    def reach_drop_around(self, o: np.ndarray) -> np.ndarray:
        """Carry the can past the pole on the robot's side (``+y``), then to the drop bin.

        The Panda's hand is about 0.2 wide along ``x``, so the can first moves sideways to the
        pole's side while the hand stays ``hand_reach`` short of the pole, then past it.
        """
        px, py, pr = _vec(o, "pole")
        gx, gy, _ = _vec(o, "gripper_pos")
        if o[field_slice("pole_present").start] < 0.5 or gx >= px - self.arm.corner_cut:
            return self.reach_drop(o)
        side = py + pr + self.world.can_radius + self.config.detour_clearance
        height = self.config.carry_height
        if gy < side - 0.02:
            x = min(gx + 0.05, px - self.arm.hand_reach)
            return self.carry_to(o, (x, side), height, CLOSE)
        return self.carry_to(o, (px + 0.05, side), height, CLOSE)
