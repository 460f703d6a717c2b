"""Collision geometry of the tabletop world: boxes, vertical cylinders and a hinged door panel.

Everything is axis-aligned except the door panel, a thick vertical segment rotating about a vertical
hinge. Shapes are plain tuples of floats (not numpy): the world steps in pure Python because a
handful of scalar tests per step is far cheaper than array dispatch.

A moving body is a tuple of :data:`BodyPart` (vertical cylinders given relative to the gripper).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

__all__ = [
    "Box",
    "Cylinder",
    "DoorPanel",
    "Scene",
    "body_collides",
    "panel_hits",
    "support_height",
]


@dataclass(frozen=True, slots=True)
class Box:
    """An axis-aligned box ``[x0, x1] x [y0, y1] x [z0, z1]`` in metres."""

    x0: float
    x1: float
    y0: float
    y1: float
    z0: float
    z1: float


@dataclass(frozen=True, slots=True)
class Cylinder:
    """A vertical cylinder: axis at ``(x, y)``, radius ``r``, from height ``z0`` to ``z1``."""

    x: float
    y: float
    r: float
    z0: float
    z1: float


@dataclass(frozen=True, slots=True)
class DoorPanel:
    """A door leaf hinged on a vertical axis.

    At angle 0 the leaf runs from the hinge along ``+y``; a positive angle swings its free end
    towards ``+x``. The leaf is a segment of length ``length`` thickened by ``half_thickness``.
    """

    hinge_x: float
    hinge_y: float
    length: float
    half_thickness: float
    z0: float
    z1: float
    max_angle: float

    def tip(self, angle: float) -> tuple[float, float]:
        """Return the ``(x, y)`` of the free end of the leaf at ``angle`` radians."""
        return (
            self.hinge_x + self.length * math.sin(angle),
            self.hinge_y + self.length * math.cos(angle),
        )


BodyPart = tuple[float, float, float, float, float]
"""A vertical cylinder of a moving body: ``(dx, dy, r, dz0, dz1)`` relative to the gripper."""


@dataclass(frozen=True, slots=True)
class Scene:
    """The static obstacles of one episode (the door is handled separately: it moves)."""

    boxes: tuple[Box, ...] = ()
    cylinders: tuple[Cylinder, ...] = ()


def _cyl_hits_box(x: float, y: float, r: float, z0: float, z1: float, b: Box) -> bool:
    if z1 <= b.z0 or z0 >= b.z1:
        return False
    dx = b.x0 - x if x < b.x0 else (x - b.x1 if x > b.x1 else 0.0)
    dy = b.y0 - y if y < b.y0 else (y - b.y1 if y > b.y1 else 0.0)
    return dx * dx + dy * dy < r * r


def _cyl_hits_cyl(x: float, y: float, r: float, z0: float, z1: float, c: Cylinder) -> bool:
    if z1 <= c.z0 or z0 >= c.z1:
        return False
    dx = x - c.x
    dy = y - c.y
    rr = r + c.r
    return dx * dx + dy * dy < rr * rr


def _segment_distance_sq(px: float, py: float, ax: float, ay: float, bx: float, by: float) -> float:
    vx = bx - ax
    vy = by - ay
    t = ((px - ax) * vx + (py - ay) * vy) / (vx * vx + vy * vy)
    t = 0.0 if t < 0.0 else (1.0 if t > 1.0 else t)
    dx = px - ax - t * vx
    dy = py - ay - t * vy
    return dx * dx + dy * dy


def panel_hits(
    body: Sequence[BodyPart], gx: float, gy: float, gz: float, door: DoorPanel, angle: float
) -> bool:
    """Return whether the body with its gripper at ``(gx, gy, gz)`` overlaps the door leaf."""
    tx, ty = door.tip(angle)
    for dx, dy, r, dz0, dz1 in body:
        if gz + dz1 <= door.z0 or gz + dz0 >= door.z1:
            continue
        reach = r + door.half_thickness
        d2 = _segment_distance_sq(gx + dx, gy + dy, door.hinge_x, door.hinge_y, tx, ty)
        if d2 < reach * reach:
            return True
    return False


def body_collides(body: Sequence[BodyPart], gx: float, gy: float, gz: float, scene: Scene) -> bool:
    """Return whether the body with its gripper at ``(gx, gy, gz)`` overlaps a static obstacle."""
    for dx, dy, r, dz0, dz1 in body:
        x = gx + dx
        y = gy + dy
        z0 = gz + dz0
        z1 = gz + dz1
        for b in scene.boxes:
            if _cyl_hits_box(x, y, r, z0, z1, b):
                return True
        for c in scene.cylinders:
            if _cyl_hits_cyl(x, y, r, z0, z1, c):
                return True
    return False


def support_height(x: float, y: float, r: float, bottom: float, scene: Scene) -> float:
    """Return the height a cylinder of radius ``r`` at ``(x, y)`` falls to from ``bottom``.

    It lands on the highest top surface below ``bottom`` whose footprint overlaps its own, or on
    the table (height 0).
    """
    best = 0.0
    eps = 1e-9
    for b in scene.boxes:
        if b.z1 <= bottom + eps and b.z1 > best and _cyl_hits_box(x, y, r, b.z1 - eps, b.z1, b):
            best = b.z1
    for c in scene.cylinders:
        if c.z1 <= bottom + eps and c.z1 > best and _cyl_hits_cyl(x, y, r, c.z1 - eps, c.z1, c):
            best = c.z1
    return best
