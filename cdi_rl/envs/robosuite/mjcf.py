"""MJCF for the robosuite world's novelties, and per-episode access to the MuJoCo state.

Imported only by :mod:`cdi_rl.envs.robosuite.env`. :func:`add_novelties` appends bodies, geoms, a
hinge joint, an equality constraint (the lock) and sites to robosuite's task model before it is
compiled. Geoms whose size depends on the episode (plate pieces, wall pieces, the door leaf) are
declared at their largest size, so MuJoCo's bounding volumes stay conservative, and
:meth:`Scene.apply` shrinks and places them at every reset. World coordinates here; the layout
is in the task frame (:func:`~cdi_rl.envs.robosuite.layout.to_world`).
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from typing import Any

import mujoco
import numpy as np

from cdi_plan.exceptions import CdiError
from cdi_rl.envs.robosuite.layout import (
    ELEVATION,
    PLATE_THICKNESS,
    POLE_HEIGHT,
    ROBOSUITE_WORLD,
    WALL_HEIGHT,
    RobosuiteLayout,
    to_task,
    to_world,
)

__all__ = ["Scene", "add_novelties", "bin2_position", "make_renderer", "render_frame"]

_W = ROBOSUITE_WORLD
BIN2 = (0.1, 0.28, 0.8)
"""robosuite's default ``bin2_pos``."""
DOOR_BOTTOM = 0.085
"""The door leaf starts just above the bins' rims (task z 0.08), which it swings over."""
DOOR_GAP = 0.004
DOOR_WIDTH = 0.22
"""Width of the doorway (the leaf is 2 * DOOR_GAP narrower)."""
"""Clearance between the leaf and the wall's pieces."""
_GREY, _DOOR, _POLE = "0.55 0.55 0.6 1", "0.55 0.35 0.2 1", "0.2 0.2 0.25 1"


def bin2_position(novelties: Sequence[str]) -> tuple[float, float, float]:
    """Return robosuite's ``bin2_pos`` for the novelties (``elevated`` raises it)."""
    lift = ELEVATION if "elevated" in novelties else 0.0
    return (BIN2[0], BIN2[1], BIN2[2] + lift)


def _sub(parent: ET.Element, tag: str, **attrs: str) -> ET.Element:
    return ET.SubElement(parent, tag, {k: v for k, v in attrs.items()})


def _box(parent: ET.Element, name: str, size: str, rgba: str, **attrs: str) -> None:
    _sub(parent, "geom", name=name, type="box", size=size, rgba=rgba, group="1", **attrs)


def _box_body(world: ET.Element, name: str, size: str, rgba: str) -> None:
    """Add a static body holding one box geom ``name`` at its origin, declared at ``size``.

    Episode-sized boxes move their *body* (``body_pos``) and shrink their geom: MuJoCo's
    per-body bounding volume hierarchy is built at compile time, so moving a geom inside its
    body would take it out of that hierarchy and out of collision checking.
    """
    _box(_sub(world, "body", name=f"{name}_body"), name, size, rgba)


def add_novelties(task: Any, novelties: Sequence[str], bin2_pos: Sequence[float]) -> None:
    """Append the MJCF of ``novelties`` to robosuite's ``ManipulationTask`` ``task``."""
    world: ET.Element = task.worldbody
    if "hole" in novelties:
        for i in range(4):
            _box_body(world, f"cdi_plate{i}", f"0.13 0.13 {PLATE_THICKNESS / 2}", _GREY)
    if "elevated" in novelties:
        top = bin2_pos[2] - 0.02
        _box(world, "cdi_pedestal", f"0.21 0.26 {(top - 0.5) / 2}", _GREY,
             pos=f"{bin2_pos[0]} {bin2_pos[1]} {(top + 0.5) / 2}")  # fmt: skip
    if "obstacle" in novelties:
        pole = _sub(world, "body", name="cdi_pole")
        _sub(pole, "geom", name="cdi_pole_geom", type="cylinder", group="1", rgba=_POLE,
             size=f"0.05 {POLE_HEIGHT / 2}", pos=f"0 0 {POLE_HEIGHT / 2}")  # fmt: skip
    if "locked" in novelties:
        _add_door(task, world)
        _zone_site(world, "cdi_lock_zone", "1 0.45 0 0.35")
    if "lightoff" in novelties:
        _zone_site(world, "cdi_switch_zone", "1 0.95 0.1 0.35")


def _add_door(task: Any, world: ET.Element) -> None:
    for i in range(2):
        _box_body(world, f"cdi_wall{i}", "0.5 0.01 0.2", _GREY)
    door = _sub(world, "body", name="cdi_door")
    _sub(door, "joint", name="cdi_door_hinge", type="hinge", axis="0 0 -1", limited="true",
         range="0 1.5708", damping="0.5", armature="0.005")  # fmt: skip
    half_z = 0.5 * (WALL_HEIGHT - DOOR_BOTTOM)
    half_w = 0.5 * DOOR_WIDTH - DOOR_GAP
    leaf = f"{-0.5 * DOOR_WIDTH} 0 {DOOR_BOTTOM + half_z}"  # from the hinge along task +y
    _sub(door, "inertial", pos=leaf, mass="0.3", diaginertia="0.0015 0.0015 0.0005")
    _box(door, "cdi_door_leaf", f"{half_w} 0.004 {half_z}", _DOOR, pos=leaf)
    _sub(task.equality, "joint", name="cdi_door_lock", joint1="cdi_door_hinge",
         polycoef="0 0 0 0 0", solref="0.005 1")  # fmt: skip
    for i in range(2):
        _sub(task.contact, "exclude", body1=f"cdi_wall{i}_body", body2="cdi_door")


def _zone_site(world: ET.Element, name: str, rgba: str) -> None:
    _sub(world, "site", name=name, type="box", size="0.03 0.03 0.03", rgba=rgba, group="1")


def _world_box(
    x: tuple[float, float], y: tuple[float, float], z: tuple[float, float]
) -> tuple[np.ndarray, np.ndarray]:
    """Return the world centre and half sizes of a task-frame box."""
    centre = to_world((0.5 * (x[0] + x[1]), 0.5 * (y[0] + y[1]), 0.5 * (z[0] + z[1])))
    half = np.array([0.5 * (y[1] - y[0]), 0.5 * (x[1] - x[0]), 0.5 * (z[1] - z[0])])
    return centre, half


class Scene:
    """Ids and accessors of the robosuite world's MuJoCo model and data."""

    def __init__(self, sim: Any, robot: Any, can: Any) -> None:
        self.sim = sim
        self.model: mujoco.MjModel = sim.model._model
        self.data: mujoco.MjData = sim.data._data
        m = self.model
        self.gripper = robot.gripper["right"]
        self._grip_site = m.site(self.gripper.important_sites["grip_site"]).id
        pads = self.gripper.important_geoms
        self._left = {m.geom(g).id for g in pads["left_fingerpad"]}
        self._right = {m.geom(g).id for g in pads["right_fingerpad"]}
        self._can_geoms = {m.geom(g).id for g in can.contact_geoms}
        self._can_geom = min(self._can_geoms)
        self._can_joint = can.joints[0]
        self._lights = np.ones(m.nlight, dtype=m.light_active.dtype)
        self._headlight = int(m.vis.headlight.active)
        self._ids = {name: _find(m, name) for name in _NAMED}

    # --------------------------------------------------------------------------- layout
    def apply(self, layout: RobosuiteLayout) -> None:
        """Place the can and lay out the novelty geometry of ``layout``."""
        x, y = layout.can
        pos = to_world((x, y, 0.5 * _W.can_height + 0.0005))
        self.sim.data.set_joint_qpos(self._can_joint, np.concatenate([pos, [1.0, 0, 0, 0]]))
        if layout.hole is not None:
            self._plate(layout)
        if layout.pole is not None and self._ids["cdi_pole"] is not None:
            px, py, radius = layout.pole
            self.model.body_pos[self._ids["cdi_pole"]] = to_world((px, py, 0.0))
            self.model.geom_size[self._ids["cdi_pole_geom"]][0] = radius
        if layout.door is not None:
            self._door(layout)
        for name, zone in (("cdi_lock_zone", layout.lock_zone), ("cdi_switch_zone",
                                                                  layout.switch_zone)):  # fmt: skip
            if zone is not None and self._ids[name] is not None:
                self.model.site_pos[self._ids[name]] = to_world((zone.x, zone.y, zone.z))
        mujoco.mj_forward(self.model, self.data)

    def _set_box(self, name: str, x: tuple[float, float], y: tuple[float, float],
                 z: tuple[float, float]) -> None:  # fmt: skip
        gid = self._ids[name]
        centre, half = _world_box(x, y, z)
        self.model.body_pos[self.model.geom_bodyid[gid]] = centre
        self.model.geom_size[gid] = half

    def _plate(self, layout: RobosuiteLayout) -> None:
        assert layout.hole is not None
        hx, hy, h = layout.hole
        cx, cy = _W.drop_center
        bx, by = _W.bin_half
        t = 0.5 * _W.wall_thickness
        x0, x1, y0, y1 = cx - bx - t, cx + bx + t, cy - by - t, cy + by + t
        rim = layout.drop_floor + _W.wall_height
        z = (rim, rim + PLATE_THICKNESS)
        self._set_box("cdi_plate0", (x0, hx - h), (y0, y1), z)
        self._set_box("cdi_plate1", (hx + h, x1), (y0, y1), z)
        self._set_box("cdi_plate2", (hx - h, hx + h), (y0, hy - h), z)
        self._set_box("cdi_plate3", (hx - h, hx + h), (hy + h, y1), z)

    def _door(self, layout: RobosuiteLayout) -> None:
        door = layout.door
        assert door is not None
        t, top = 0.01, WALL_HEIGHT
        lo, hi = door.hinge_y, door.hinge_y + DOOR_WIDTH
        self._set_box("cdi_wall0", (door.x - t, door.x + t), (door.wall_y[0], lo - DOOR_GAP),
                      (0.0, top))  # fmt: skip
        self._set_box("cdi_wall1", (door.x - t, door.x + t), (hi + DOOR_GAP, door.wall_y[1]),
                      (0.0, top))  # fmt: skip
        self.model.body_pos[self._ids["cdi_door"]] = to_world((door.x, lo, 0.0))

    # --------------------------------------------------------------------------- switches
    def set_locked(self, locked: bool) -> None:
        """Activate or release the door's lock (an equality constraint on its hinge)."""
        eq = self._ids["cdi_door_lock"]
        if eq is not None:
            self.data.eq_active[eq] = int(locked)

    def set_light(self, on: bool) -> None:
        """Switch the scene's lights (and the viewer's headlight) on or off."""
        self.model.light_active[:] = self._lights if on else 0
        self.model.vis.headlight.active = self._headlight if on else 0

    # --------------------------------------------------------------------------- readings
    def gripper_world(self) -> np.ndarray:
        """Return the world position of the gripper's grasp site."""
        return np.array(self.data.site_xpos[self._grip_site])

    def can_world(self) -> np.ndarray:
        """Return the world position of the centre of the can's collision mesh."""
        return np.array(self.data.geom_xpos[self._can_geom])

    def grasped(self) -> bool:
        """Return whether both finger pads touch the can (robosuite's grasp test)."""
        n = self.data.ncon
        if n == 0:
            return False
        pairs = self.data.contact.geom[:n]
        left = right = False
        for a, b in pairs.tolist():
            if a in self._can_geoms or b in self._can_geoms:
                other = b if a in self._can_geoms else a
                left = left or other in self._left
                right = right or other in self._right
        return left and right

    def door_angle(self) -> float:
        """Return the door's opening angle (rad), 0 without a door."""
        jid = self._ids["cdi_door_hinge"]
        if jid is None:
            return 0.0
        return float(self.data.qpos[self.model.jnt_qposadr[jid]])

    def can_in_drop_bin(self, layout: RobosuiteLayout) -> bool:
        """Return whether the can rests in the drop bin, not held (the detector's test)."""
        cx, cy, cz = to_task(self.can_world())
        bx, by = _W.drop_center
        hx, hy = _W.bin_half
        bottom = cz - 0.5 * _W.can_height
        inside = abs(cx - bx) <= hx and abs(cy - by) <= hy
        floor = layout.drop_floor
        return inside and floor - 1e-4 <= bottom < floor + _W.wall_height and not self.grasped()

    def physics_state(self) -> np.ndarray:
        """Return MuJoCo's full physics state."""
        spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
        state = np.empty(mujoco.mj_stateSize(self.model, spec))
        mujoco.mj_getState(self.model, self.data, state, spec)
        return state

    def set_physics_state(self, state: np.ndarray) -> None:
        """Set MuJoCo's full physics state and recompute the derived quantities."""
        mujoco.mj_setState(self.model, self.data, state, mujoco.mjtState.mjSTATE_FULLPHYSICS)
        mujoco.mj_forward(self.model, self.data)


_NAMED = (
    *(f"cdi_plate{i}" for i in range(4)),
    "cdi_pole",
    "cdi_pole_geom",
    "cdi_wall0",
    "cdi_wall1",
    "cdi_door",
    "cdi_door_leaf",
    "cdi_door_hinge",
    "cdi_door_lock",
    "cdi_lock_zone",
    "cdi_switch_zone",
)


def _find(m: mujoco.MjModel, name: str) -> int | None:
    for kind in (mujoco.mjtObj.mjOBJ_GEOM, mujoco.mjtObj.mjOBJ_BODY, mujoco.mjtObj.mjOBJ_JOINT,
                 mujoco.mjtObj.mjOBJ_EQUALITY, mujoco.mjtObj.mjOBJ_SITE):  # fmt: skip
        i = mujoco.mj_name2id(m, kind, name)
        if i >= 0:
            return int(i)
    return None


def make_renderer(sim: Any, height: int, width: int) -> Any:
    """Return a MuJoCo offscreen renderer for ``sim``.

    :raises CdiError: no OpenGL context could be made; the message names ``MUJOCO_GL``.
    """
    try:
        return mujoco.Renderer(sim.model._model, height, width)
    except Exception as e:  # EGL/OSMesa/GLFW raise their own exception types
        backend = os.environ.get("MUJOCO_GL", "(unset)")
        raise CdiError(
            f"MuJoCo could not create an offscreen OpenGL context with MUJOCO_GL={backend}: {e!r}. "
            "Set MUJOCO_GL=osmesa (needs libOSMesa, e.g. apt-get install libosmesa6) or "
            "MUJOCO_GL=egl (needs a GPU driver with EGL) before starting Python."
        ) from e


def render_frame(renderer: Any, sim: Any, camera: str = "frontview") -> np.ndarray:
    """Render the scene from ``camera`` as a ``uint8`` RGB array."""
    renderer.update_scene(sim.data._data, camera=camera)
    return np.asarray(renderer.render(), dtype=np.uint8)
