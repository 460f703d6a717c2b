"""The built-in pick-and-place world: a gripper, a can, two bins, and optional novelties.

Kinematic, not dynamic: an action moves the gripper by up to :attr:`WorldConfig.max_step` per axis
unit, stopping at (and sliding along) obstacles. Closing the gripper at the can's grasp point grasps
it; a held can moves with the gripper and collides with the world; opening the gripper drops the
can straight down onto whatever is below it. The open gripper passes through a resting can (the
fingers straddle it). One step costs a few microseconds of pure Python.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np

from cdi_plan.exceptions import InputError
from cdi_rl.envs.pickplace.geometry import (
    BodyPart,
    Scene,
    body_collides,
    panel_hits,
    support_height,
)
from cdi_rl.envs.pickplace.layout import Layout, WorldConfig, build_scene, sample_layout
from cdi_rl.envs.pickplace.novelties import Novelty, resolve_novelties
from cdi_rl.envs.pickplace.observation import OBS_DIM, observation_bounds

__all__ = ["TabletopEnv", "WorldSnapshot"]

_BISECTIONS = 8


@dataclass(frozen=True, slots=True)
class WorldSnapshot:
    """Everything that changes within an episode, to restore a world exactly."""

    gripper: tuple[float, float, float]
    closed: bool
    grasped: bool
    offset: tuple[float, float, float]
    can: tuple[float, float, float]
    door_angle: float
    locked: bool
    light_on: bool
    layout: Layout
    scene: Scene


class TabletopEnv(gym.Env[np.ndarray, np.ndarray]):
    """A Gymnasium pick-and-place world: reward 1 and termination once the can is in the drop bin.

    :param novelty: ``"base"``, a registered name, ``"a+b"``, a :class:`Novelty`, or a sequence.
    :param config: world constants.
    :param render_mode: ``None`` or ``"rgb_array"`` (matplotlib, a few frames per second).
    :raises InputError: an unknown novelty name (the message lists the valid ones).
    """

    metadata: dict[str, Any] = {"render_modes": ["rgb_array"], "render_fps": 10}  # noqa: RUF012

    def __init__(
        self,
        novelty: str | Novelty | Sequence[str | Novelty] = "base",
        config: WorldConfig | None = None,
        render_mode: str | None = None,
    ) -> None:
        if render_mode not in (None, "rgb_array"):
            raise InputError(f"render_mode must be None or 'rgb_array', not {render_mode!r}")
        self.render_mode = render_mode
        self.config = config if config is not None else WorldConfig()
        self.novelties = resolve_novelties(novelty)
        self.novelty_name = "+".join(n.name for n in self.novelties) or "base"
        self.action_space = gym.spaces.Box(-1.0, 1.0, (4,), np.float32)
        low, high = observation_bounds()
        self.observation_space = gym.spaces.Box(low, high, (OBS_DIM,), np.float32)
        cfg = self.config
        self._free_body: tuple[BodyPart, ...] = (
            (0.0, 0.0, cfg.gripper_radius, -cfg.gripper_half_height, cfg.gripper_half_height),
        )
        self._restore(self._fresh_snapshot(np.random.default_rng(0)))

    # ----------------------------------------------------------------------------- episode API
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Sample a new episode (start poses and the novelties' random parameters).

        :param options: ``{"snapshot": s}`` starts the episode in :class:`WorldSnapshot` ``s``
            instead (e.g. a failure state ``s_f``); the seed, if given, still seeds the generator.
        :raises InputError: an unknown option, or a snapshot that is not a :class:`WorldSnapshot`.
        """
        super().reset(seed=seed)
        options = options or {}
        unknown = set(options) - {"snapshot"}
        if unknown:
            raise InputError(f"unknown reset option(s) {sorted(unknown)}; known: ['snapshot']")
        snap = options.get("snapshot")
        if snap is not None and not isinstance(snap, WorldSnapshot):
            raise InputError(f"reset option 'snapshot' must be a WorldSnapshot, not {snap!r}")
        self._restore(snap if snap is not None else self._fresh_snapshot(self.np_random))
        return self._observe(), {"success": self._can_in_drop_bin()}

    def step(
        self, action: np.ndarray
    ) -> tuple[np.ndarray, SupportsFloat, bool, bool, dict[str, Any]]:
        """Move, trigger zones, open or close the gripper; reward 1 once the can is in the bin.

        :raises InputError: the action is not 4 numbers or holds a NaN.
        """
        values = action.tolist() if isinstance(action, np.ndarray) else list(action)
        if len(values) != 4:
            raise InputError(f"an action is 4 numbers (dx, dy, dz, grip), got {action!r}")
        ax, ay, az, ag = values
        if ax != ax or ay != ay or az != az or ag != ag:  # NaN is the one value unequal to itself
            raise InputError(f"an action may not hold NaN, got {action!r}")
        s = self.config.max_step
        self._move(_unit(ax) * s, _unit(ay) * s, _unit(az) * s)
        self._trigger_zones()
        self._actuate(ag > 0.0)
        success = self._can_in_drop_bin()
        return self._observe(), 1.0 if success else 0.0, success, False, {"success": success}

    def render(self) -> np.ndarray | None:
        """Return a top and side view as an RGB array (``render_mode="rgb_array"``), else None.

        :raises ImportError: matplotlib is not installed.
        """
        if self.render_mode != "rgb_array":
            return None
        from cdi_rl.envs.tabletop.render import render_array

        return render_array(self)

    # ----------------------------------------------------------------------------- snapshots
    def snapshot(self) -> WorldSnapshot:
        """Return the world's current state (restore it with :meth:`restore`)."""
        return WorldSnapshot(
            tuple(self._g),  # type: ignore[arg-type]
            self._closed,
            self._grasped,
            self._offset,
            tuple(self._can),  # type: ignore[arg-type]
            self._door_angle,
            self._locked,
            self._light,
            self.layout,
            self.scene,
        )

    def restore(self, snapshot: WorldSnapshot) -> np.ndarray:
        """Put the world back into ``snapshot`` and return its observation."""
        self._restore(snapshot)
        return self._observe()

    @property
    def can_position(self) -> tuple[float, float, float]:
        """Return the can's centre (ground truth, also in the dark)."""
        return (self._can[0], self._can[1], self._can[2])

    @property
    def gripper_position(self) -> tuple[float, float, float]:
        """Return the gripper's position."""
        return (self._g[0], self._g[1], self._g[2])

    @property
    def locked(self) -> bool:
        """Return whether the door is locked (``False`` without a door)."""
        return self._locked

    @property
    def light_on(self) -> bool:
        """Return whether the light is on."""
        return self._light

    @property
    def door_angle(self) -> float:
        """Return the door's opening angle in radians (0 without a door)."""
        return self._door_angle

    # ----------------------------------------------------------------------------- internals
    def _fresh_snapshot(self, rng: np.random.Generator) -> WorldSnapshot:
        cfg = self.config
        layout = sample_layout(cfg, rng)
        for novelty in self.novelties:
            novelty.apply(layout, cfg, rng)
        can = (layout.can[0], layout.can[1], 0.5 * cfg.can_height)
        return WorldSnapshot(
            layout.gripper, False, False, (0.0, 0.0, 0.0), can, 0.0,
            layout.door_locked, layout.light_on, layout, build_scene(cfg, layout),
        )  # fmt: skip

    def _restore(self, snap: WorldSnapshot) -> None:
        self._g = list(snap.gripper)
        self._closed = snap.closed
        self._grasped = snap.grasped
        self._offset = snap.offset
        self._can = list(snap.can)
        self._door_angle = snap.door_angle
        self._locked = snap.locked
        self._light = snap.light_on
        self.layout = snap.layout
        self.scene = snap.scene
        self._static_obs = self._static_features()
        self._set_body()

    def _set_body(self) -> None:
        cfg = self.config
        if not self._grasped:
            self._body = self._free_body
        else:
            ox, oy, oz = self._offset
            half = 0.5 * cfg.can_height
            self._body = (*self._free_body, (ox, oy, cfg.can_radius, oz - half, oz + half))
        self._floor = -min(part[3] for part in self._body)

    def _hits(self, x: float, y: float, z: float) -> bool:
        if body_collides(self._body, x, y, z, self.scene):
            return True
        door = self.layout.door
        return door is not None and panel_hits(self._body, x, y, z, door, self._door_angle)

    def _move(self, dx: float, dy: float, dz: float) -> None:
        cfg = self.config
        g = self._g
        tx = min(max(g[0] + dx, cfg.x_range[0]), cfg.x_range[1])
        ty = min(max(g[1] + dy, cfg.y_range[0]), cfg.y_range[1])
        tz = min(max(g[2] + dz, self._floor), cfg.z_max)
        if not self._hits(tx, ty, tz) or self._push_door(tx, ty, tz):
            self._place(tx, ty, tz)
            return
        lo, hi = 0.0, 1.0
        x0, y0, z0 = g
        for _ in range(_BISECTIONS):
            mid = 0.5 * (lo + hi)
            if self._hits(x0 + mid * (tx - x0), y0 + mid * (ty - y0), z0 + mid * (tz - z0)):
                hi = mid
            else:
                lo = mid
        p = [x0 + lo * (tx - x0), y0 + lo * (ty - y0), z0 + lo * (tz - z0)]
        for axis, target in enumerate((tx, ty, tz)):  # slide along the contact
            q = p.copy()
            q[axis] = target
            if not self._hits(q[0], q[1], q[2]):
                p = q
        self._place(p[0], p[1], p[2])

    def _push_door(self, x: float, y: float, z: float) -> bool:
        door = self.layout.door
        if door is None or self._locked or body_collides(self._body, x, y, z, self.scene):
            return False
        if panel_hits(self._body, x, y, z, door, door.max_angle):
            return False
        # Only a push turning the leaf its opening way (clockwise seen from above, from +y towards
        # +x) opens it: the motion's torque about the hinge must be negative.
        px, py = self._g[0] - door.hinge_x, self._g[1] - door.hinge_y
        if px * (y - self._g[1]) - py * (x - self._g[0]) >= 0.0:
            return False
        lo, hi = self._door_angle, door.max_angle
        for _ in range(2 * _BISECTIONS):
            mid = 0.5 * (lo + hi)
            if panel_hits(self._body, x, y, z, door, mid):
                lo = mid
            else:
                hi = mid
        self._door_angle = hi
        return True

    def _place(self, x: float, y: float, z: float) -> None:
        self._g = [x, y, z]
        if self._grasped:
            ox, oy, oz = self._offset
            self._can = [x + ox, y + oy, z + oz]

    def _trigger_zones(self) -> None:
        x, y, z = self._g
        zone = self.layout.lock_zone
        if self._locked and zone is not None and zone.contains(x, y, z):
            self._locked = False
        zone = self.layout.switch_zone
        if not self._light and zone is not None and zone.contains(x, y, z):
            self._light = True

    def _actuate(self, close: bool) -> None:
        if close and not self._closed:
            self._closed = True
            if self._at_grasp_point():
                g, c = self._g, self._can
                self._offset = (c[0] - g[0], c[1] - g[1], c[2] - g[2])
                self._grasped = True
                self._set_body()
        elif not close and self._closed:
            self._closed = False
            if self._grasped:
                self._grasped = False
                self._set_body()
                self._drop_can()

    def _at_grasp_point(self) -> bool:
        cfg = self.config
        g, c = self._g, self._can
        dz = g[2] - (c[2] - 0.5 * cfg.can_height + cfg.grasp_height)
        dxy = math.hypot(g[0] - c[0], g[1] - c[1])
        return dxy <= cfg.grasp_tolerance_xy and abs(dz) <= cfg.grasp_tolerance_z

    def _drop_can(self) -> None:
        cfg = self.config
        c = self._can
        half = 0.5 * cfg.can_height
        c[2] = support_height(c[0], c[1], cfg.can_radius, c[2] - half, self.scene) + half

    def _can_in_drop_bin(self) -> bool:
        if self._grasped:
            return False
        cfg = self.config
        c = self._can
        dx, dy = cfg.drop_center
        floor = self.layout.drop_floor
        bottom = c[2] - 0.5 * cfg.can_height
        return (
            abs(c[0] - dx) <= cfg.bin_half[0]
            and abs(c[1] - dy) <= cfg.bin_half[1]
            and floor - 1e-6 <= bottom < floor + cfg.wall_height
        )

    def _static_features(self) -> list[float]:
        cfg, lay = self.config, self.layout
        pick = [*cfg.pick_center, 0.0]
        drop = [*cfg.drop_center, lay.drop_floor, lay.drop_floor + cfg.wall_height]
        hole = [1.0, *lay.hole] if lay.hole is not None else [0.0] * 4
        pole = [1.0, *lay.pole] if lay.pole is not None else [0.0] * 4
        door = [1.0, lay.door.hinge_x, lay.door.hinge_y] if lay.door is not None else [0.0] * 3
        lock = [0.0] * 4 if lay.lock_zone is None else _zone(lay.lock_zone)
        switch = [0.0] * 4 if lay.switch_zone is None else _zone(lay.switch_zone)
        return pick + drop + hole + pole + door + lock + switch

    def _observe(self) -> np.ndarray:
        g, c = self._g, self._can
        if self._light:
            can = [c[0], c[1], c[2], float(self._grasped), c[0] - g[0], c[1] - g[1], c[2] - g[2]]
        else:
            can = [0.0, 0.0, 0.0, float(self._grasped), 0.0, 0.0, 0.0]
        dyn = [g[0], g[1], g[2], float(self._closed), *can]
        dyn += [self._door_angle, float(self._locked), float(self._light)]
        return np.array(dyn + self._static_obs, dtype=np.float32)


def _unit(v: float) -> float:
    return -1.0 if v < -1.0 else (1.0 if v > 1.0 else v)


def _zone(zone: Any) -> list[float]:
    return [1.0, zone.x, zone.y, zone.z]
