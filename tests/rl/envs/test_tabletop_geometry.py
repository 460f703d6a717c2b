"""Collision geometry against brute-force sampling, and the falling rule."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from cdi_rl.envs.pickplace.geometry import (
    Box,
    Cylinder,
    DoorPanel,
    Scene,
    body_collides,
    panel_hits,
    support_height,
)

coord = st.floats(-0.3, 0.3, allow_nan=False)
size = st.floats(0.01, 0.2, allow_nan=False)
radius = st.floats(0.005, 0.08, allow_nan=False)


def _disc_points(x: float, y: float, r: float, n: int = 4000) -> np.ndarray:
    rng = np.random.default_rng(0)
    angle = rng.uniform(0, 2 * np.pi, n)
    rad = r * np.sqrt(rng.uniform(0, 1, n))
    rad[: n // 2] = r * (1 - 1e-9)  # half the samples on the rim, where contact starts
    return np.stack([x + rad * np.cos(angle), y + rad * np.sin(angle)], axis=1)


@settings(max_examples=150, deadline=None)
@given(coord, coord, radius, coord, coord, size, size)
def test_cylinder_box_overlap_matches_sampling(x, y, r, bx, by, w, h) -> None:  # type: ignore[no-untyped-def]
    box = Box(bx, bx + w, by, by + h, 0.0, 1.0)
    dx = max(box.x0 - x, 0.0, x - box.x1)
    dy = max(box.y0 - y, 0.0, y - box.y1)
    assume(abs(math.hypot(dx, dy) - r) > 1e-3)  # away from tangency, where sampling is unsure
    pts = _disc_points(x, y, r)
    inside = (
        (pts[:, 0] >= box.x0)
        & (pts[:, 0] <= box.x1)
        & (pts[:, 1] >= box.y0)
        & (pts[:, 1] <= box.y1)
    )
    body = ((0.0, 0.0, r, -0.01, 0.01),)
    assert body_collides(body, x, y, 0.5, Scene(boxes=(box,))) == bool(inside.any())


@given(coord, coord, radius, coord, coord, radius)
def test_cylinder_cylinder_overlap_is_the_distance_test(x, y, r, cx, cy, cr) -> None:  # type: ignore[no-untyped-def]
    scene = Scene(cylinders=(Cylinder(cx, cy, cr, 0.0, 1.0),))
    body = ((0.0, 0.0, r, -0.01, 0.01),)
    assert body_collides(body, x, y, 0.5, scene) == (math.hypot(x - cx, y - cy) < r + cr)


def test_vertical_separation_means_no_contact() -> None:
    box = Box(-1, 1, -1, 1, 0.0, 0.1)
    body = ((0.0, 0.0, 0.02, -0.02, 0.02),)
    assert body_collides(body, 0, 0, 0.11, Scene(boxes=(box,)))
    assert not body_collides(body, 0, 0, 0.125, Scene(boxes=(box,)))


@settings(max_examples=100, deadline=None)
@given(st.floats(0, math.pi / 2), coord, coord, radius)
def test_panel_overlap_matches_sampling_along_the_leaf(angle, x, y, r) -> None:  # type: ignore[no-untyped-def]
    door = DoorPanel(0.0, -0.1, 0.2, 0.01, 0.0, 1.0, math.pi / 2)
    tx, ty = door.tip(angle)
    t = np.linspace(0, 1, 4001)
    d = np.hypot(
        x - (door.hinge_x + t * (tx - door.hinge_x)), y - (door.hinge_y + t * (ty - door.hinge_y))
    )
    gap = float(d.min()) - (r + door.half_thickness)
    assume(abs(gap) > 1e-4)
    body = ((0.0, 0.0, r, -0.01, 0.01),)
    assert panel_hits(body, x, y, 0.5, door, angle) == (gap < 0)


def test_support_height_is_the_highest_surface_below() -> None:
    scene = Scene(
        boxes=(Box(-0.1, 0.1, -0.1, 0.1, 0.0, 0.05), Box(-0.01, 0.01, -0.01, 0.01, 0.3, 0.31)),
        cylinders=(Cylinder(0.5, 0.5, 0.02, 0.0, 0.2),),
    )
    assert support_height(0.0, 0.0, 0.03, 0.2, scene) == 0.05  # the box above is not below
    assert support_height(0.0, 0.0, 0.03, 0.4, scene) == 0.31
    assert support_height(0.13, 0.0, 0.03, 0.4, scene) == 0.0  # misses the box by 1 mm
    assert support_height(0.5, 0.52, 0.03, 0.4, scene) == 0.2
