"""World constants and the per-episode layout of the tabletop world.

:class:`WorldConfig` holds what never changes (sizes, speeds, tolerances). A :class:`Layout` is what
one reset samples (start poses) plus what novelties change (a raised bin, a pole, a door...): it
holds *semantic* parameters, and :func:`build_scene` turns them into collision geometry, so
novelties compose in any order.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from cdi_plan.exceptions import InputError
from cdi_rl.envs.pickplace.geometry import Box, Cylinder, DoorPanel, Scene

__all__ = ["Layout", "WorldConfig", "Zone", "build_scene", "door_panel", "sample_layout"]


@dataclass(frozen=True, slots=True)
class WorldConfig:
    """Constants of the tabletop world (metres, radians, steps)."""

    x_range: tuple[float, float] = (-0.45, 0.45)
    """Reachable x interval of the gripper."""
    y_range: tuple[float, float] = (-0.3, 0.3)
    """Reachable y interval of the gripper."""
    z_max: float = 0.5
    """Highest reachable gripper height (the table is at height 0)."""
    max_step: float = 0.03
    """Gripper displacement for an action component of 1."""
    gripper_radius: float = 0.015
    """Radius of the gripper's collision cylinder."""
    gripper_half_height: float = 0.02
    """Half height of the gripper's collision cylinder."""
    can_radius: float = 0.03
    """Radius of the can."""
    can_height: float = 0.08
    """Height of the can."""
    grasp_height: float = 0.06
    """Height of the can's grasp point above its bottom."""
    grasp_tolerance_xy: float = 0.02
    """Horizontal distance from the grasp point within which closing the gripper grasps."""
    grasp_tolerance_z: float = 0.02
    """Vertical distance from the grasp point within which closing the gripper grasps."""
    pick_center: tuple[float, float] = (-0.3, 0.0)
    """Centre of the pick bin."""
    drop_center: tuple[float, float] = (0.3, 0.0)
    """Centre of the drop bin."""
    bin_half: tuple[float, float] = (0.08, 0.12)
    """Half sizes of a bin's interior."""
    wall_thickness: float = 0.01
    """Thickness of a bin's walls."""
    wall_height: float = 0.06
    """Height of a bin's walls above its floor."""
    start_region: tuple[float, float, float, float, float, float] = (
        -0.22,
        -0.1,
        -0.15,
        0.15,
        0.15,
        0.25,
    )
    """Box ``(x0, x1, y0, y1, z0, z1)`` the gripper starts in."""
    max_episode_steps: int = 200
    """Horizon used by :func:`cdi_rl.envs.make_tabletop` (a truncation, not a termination)."""

    def __post_init__(self) -> None:
        """Reject sizes that would break the kinematics.

        :raises InputError: a non-positive size, or a step long enough to jump through a wall
            (collisions are tested at the end of each move, so a step must stay below the thinnest
            wall plus the gripper's diameter).
        """
        sizes = (self.max_step, self.gripper_radius, self.gripper_half_height, self.can_radius,
                 self.can_height, self.wall_thickness, self.wall_height)  # fmt: skip
        if min(sizes) <= 0.0:
            raise InputError("every size and the step of a WorldConfig must be positive")
        limit = self.wall_thickness + 2 * self.gripper_radius
        if self.max_step >= limit:
            raise InputError(
                f"max_step {self.max_step} lets the gripper jump through a wall: keep it below "
                f"wall_thickness + 2 * gripper_radius = {limit:g}"
            )
        if self.max_episode_steps < 1:
            raise InputError(f"max_episode_steps must be at least 1, got {self.max_episode_steps}")


@dataclass(frozen=True, slots=True)
class Zone:
    """An axis-aligned cubic trigger zone: the gripper inside it triggers something."""

    x: float
    y: float
    z: float
    half: float

    def contains(self, x: float, y: float, z: float) -> bool:
        """Return whether the point is inside the zone."""
        h = self.half
        return abs(x - self.x) <= h and abs(y - self.y) <= h and abs(z - self.z) <= h


@dataclass(slots=True)
class Layout:
    """What one episode looks like; novelties edit it before :func:`build_scene` runs."""

    gripper: tuple[float, float, float]
    """Start position of the gripper."""
    can: tuple[float, float]
    """Start ``(x, y)`` of the can, standing on the pick bin's floor."""
    drop_floor: float = 0.0
    """Height of the drop bin's floor (a pedestal fills the space below)."""
    hole: tuple[float, float, float] | None = None
    """Centre ``(x, y)`` and half size of the square hole in a plate over the drop bin."""
    pole: tuple[float, float, float] | None = None
    """Centre ``(x, y)`` and radius of a pole from the table to above the workspace."""
    door: DoorPanel | None = None
    """A door leaf; the builder adds a full-height wall on either side of its doorway."""
    door_locked: bool = False
    """Whether the door starts locked."""
    lock_zone: Zone | None = None
    """Visiting it unlocks the door."""
    switch_zone: Zone | None = None
    """Visiting it turns the light on."""
    light_on: bool = True
    """Whether the light starts on."""
    extra_boxes: list[Box] = field(default_factory=list)
    """Further static boxes (for user novelties)."""
    extra_cylinders: list[Cylinder] = field(default_factory=list)
    """Further static vertical cylinders (for user novelties)."""


def sample_layout(cfg: WorldConfig, rng: np.random.Generator) -> Layout:
    """Sample the start poses of a base episode."""
    x0, x1, y0, y1, z0, z1 = cfg.start_region
    gripper = (float(rng.uniform(x0, x1)), float(rng.uniform(y0, y1)), float(rng.uniform(z0, z1)))
    margin = cfg.can_radius + 0.015
    hx, hy = cfg.bin_half
    px, py = cfg.pick_center
    can = (
        float(rng.uniform(px - hx + margin, px + hx - margin)),
        float(rng.uniform(py - hy + margin, py + hy - margin)),
    )
    return Layout(gripper=gripper, can=can)


def _bin_boxes(cfg: WorldConfig, cx: float, cy: float, floor: float) -> list[Box]:
    hx, hy = cfg.bin_half
    t = cfg.wall_thickness
    top = floor + cfg.wall_height
    boxes = [
        Box(cx - hx - t, cx - hx, cy - hy - t, cy + hy + t, floor, top),
        Box(cx + hx, cx + hx + t, cy - hy - t, cy + hy + t, floor, top),
        Box(cx - hx, cx + hx, cy - hy - t, cy - hy, floor, top),
        Box(cx - hx, cx + hx, cy + hy, cy + hy + t, floor, top),
    ]
    if floor > 0.0:
        boxes.append(Box(cx - hx - t, cx + hx + t, cy - hy - t, cy + hy + t, 0.0, floor))
    return boxes


def _plate_boxes(cfg: WorldConfig, rim: float, hole: tuple[float, float, float]) -> list[Box]:
    cx, cy = cfg.drop_center
    hx, hy = cfg.bin_half
    t = cfg.wall_thickness
    x0, x1, y0, y1 = cx - hx - t, cx + hx + t, cy - hy - t, cy + hy + t
    ox, oy, h = hole
    top = rim + 0.01
    return [
        Box(x0, ox - h, y0, y1, rim, top),
        Box(ox + h, x1, y0, y1, rim, top),
        Box(ox - h, ox + h, y0, oy - h, rim, top),
        Box(ox - h, ox + h, oy + h, y1, rim, top),
    ]


def _door_walls(cfg: WorldConfig, door: DoorPanel) -> list[Box]:
    x = door.hinge_x
    t = door.half_thickness
    lo = door.hinge_y
    hi = door.hinge_y + door.length
    far = 1.0
    top = cfg.z_max + 0.1
    return [
        Box(x - t, x + t, -far, lo - t, 0.0, top),
        Box(x - t, x + t, hi + t, far, 0.0, top),
    ]


def build_scene(cfg: WorldConfig, layout: Layout) -> Scene:
    """Return the static collision geometry of ``layout`` (bins, plate, pole, door frame)."""
    boxes = _bin_boxes(cfg, *cfg.pick_center, 0.0)
    boxes += _bin_boxes(cfg, *cfg.drop_center, layout.drop_floor)
    if layout.hole is not None:
        boxes += _plate_boxes(cfg, layout.drop_floor + cfg.wall_height, layout.hole)
    if layout.door is not None:
        boxes += _door_walls(cfg, layout.door)
    boxes += layout.extra_boxes
    cylinders = list(layout.extra_cylinders)
    if layout.pole is not None:
        px, py, r = layout.pole
        cylinders.append(Cylinder(px, py, r, 0.0, cfg.z_max + 0.1))
    return Scene(tuple(boxes), tuple(cylinders))


def door_panel(cfg: WorldConfig, width: float = 0.2) -> DoorPanel:
    """Return the door leaf of a doorway of ``width`` centred on ``y = 0`` half-way between bins."""
    x = 0.5 * (cfg.pick_center[0] + cfg.drop_center[0])
    return DoorPanel(x, -0.5 * width, width, 0.01, 0.0, cfg.z_max + 0.1, 0.5 * math.pi)
