"""The rooms world: a disc robot carries a parcel from the middle room to the east room.

Kinematic, position-controlled: an action ``(vx, vy, hand)`` moves the robot by up to
:attr:`RoomsConfig.max_step` per axis unit, stopping at (and sliding along) walls and closed
doors. A closed door slides open when pushed, unless it is locked; a door with a key unlocks
when pushed by the robot holding that key. Closing the hand picks up the nearest *seen* item
under the robot (items are flat: the robot drives over them); opening it puts the item down
where the robot is. Rolling onto a pad triggers it (a button unlocks a door, a switch turns a
room's light on). Items lying in a dark room are not seen: they vanish from the observation
and cannot be grasped. One step costs a few microseconds of pure Python.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any, TypeVar

import gymnasium as gym
import numpy as np

from cdi_plan.exceptions import InputError
from cdi_rl.envs.rooms.config import ITEMS, ROOMS, RoomsConfig
from cdi_rl.envs.rooms.layout import (
    RoomsSnapshot,
    disc_hits,
    sample_layout,
    wall_rects,
)
from cdi_rl.envs.rooms.novelties import RoomsNovelty, resolve
from cdi_rl.envs.rooms.observation import OBS_DIM, observation_bounds

__all__ = ["RoomsEnv", "snapshot_option"]

_BISECTIONS = 8
S = TypeVar("S")


def snapshot_option(options: dict[str, Any] | None, kind: type[S]) -> S | None:
    """Return the ``snapshot`` of a ``reset`` call's ``options`` (``None`` without one).

    The reset contract of :class:`~cdi_rl.envs.executors.SnapshotEnv`, for any snapshot type.

    :raises InputError: an option other than ``snapshot``, or a snapshot not of ``kind``.
    """
    unknown = set(options or {}) - {"snapshot"}
    if unknown:
        raise InputError(f"unknown reset option(s) {sorted(unknown)}; known: ['snapshot']")
    snap = (options or {}).get("snapshot")
    if snap is not None and not isinstance(snap, kind):
        raise InputError(f"reset option 'snapshot' must be a {kind.__name__}, not {snap!r}")
    return snap


class RoomsEnv(gym.Env[np.ndarray, np.ndarray]):
    """A Gymnasium rooms world: reward 1 and termination once the parcel lies in ``east``.

    :param novelty: ``"base"``, a registered name, ``"a+b"``, a :class:`RoomsNovelty`, or a
        sequence of them.
    :param config: world constants.
    :param render_mode: ``None`` or ``"rgb_array"``.
    :raises InputError: an unknown novelty (the message lists the valid ones) or render mode.
    """

    metadata: dict[str, Any] = {"render_modes": ["rgb_array"], "render_fps": 10}  # noqa: RUF012

    def __init__(
        self,
        novelty: str | RoomsNovelty | Sequence[str | RoomsNovelty] = "base",
        config: RoomsConfig | None = None,
        render_mode: str | None = None,
    ) -> None:
        if render_mode not in (None, "rgb_array"):
            raise InputError(f"render_mode must be None or 'rgb_array', not {render_mode!r}")
        self.render_mode = render_mode
        self.config = config if config is not None else RoomsConfig()
        self.novelties = resolve(novelty)
        self.novelty_name = "+".join(n.name for n in self.novelties) or "base"
        self.action_space = gym.spaces.Box(-1.0, 1.0, (3,), np.float32)
        low, high = observation_bounds(self.config)
        self.observation_space = gym.spaces.Box(low, high, (OBS_DIM,), np.float32)
        self._restore(self._fresh(np.random.default_rng(0)))

    # ----------------------------------------------------------------------------- episode API
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Sample a new episode (start positions, doorways and the novelties' parameters).

        :param options: ``{"snapshot": s}`` starts the episode in :class:`RoomsSnapshot` ``s``
            instead (e.g. a failure state ``s_f``); the seed, if given, still seeds the generator.
        :raises InputError: an unknown option, or a snapshot that is not a :class:`RoomsSnapshot`.
        """
        super().reset(seed=seed)
        snap = snapshot_option(options, RoomsSnapshot)
        self._restore(snap if snap is not None else self._fresh(self.np_random))
        return self._observe(), {"success": self._delivered()}

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """Move, trigger pads, open or close the hand; reward 1 once the parcel is in ``east``.

        :raises InputError: the action is not 3 numbers or holds a NaN.
        """
        values = action.tolist() if isinstance(action, np.ndarray) else list(action)
        if len(values) != 3:
            raise InputError(f"an action is 3 numbers (vx, vy, hand), got {action!r}")
        ax, ay, ah = values
        if ax != ax or ay != ay or ah != ah:  # NaN is the one value unequal to itself
            raise InputError(f"an action may not hold NaN, got {action!r}")
        s = self.config.max_step
        self._move(_unit(ax) * s, _unit(ay) * s)
        self._trigger_pads()
        self._actuate(ah > 0.0)
        done = self._delivered()
        return self._observe(), 1.0 if done else 0.0, done, False, {"success": done}

    def render(self) -> np.ndarray | None:
        """Return a top view as an RGB array (``render_mode="rgb_array"``), else ``None``."""
        if self.render_mode != "rgb_array":
            return None
        from cdi_rl.envs.rooms.render import render_top

        return render_top(self.snapshot(), self.config)

    # ----------------------------------------------------------------------------- snapshots
    def snapshot(self) -> RoomsSnapshot:
        """Return the world's current state (restore it with :meth:`restore`)."""
        return RoomsSnapshot(
            (self._x, self._y),
            self._closed,
            self._held,
            tuple((name, p[0], p[1]) for name, p in self._items.items()),
            tuple(self._opened),
            tuple(self._locked),
            tuple(self._lit[room] for room in ROOMS),
            self.layout,
        )

    def restore(self, snapshot: RoomsSnapshot) -> np.ndarray:
        """Put the world back into ``snapshot`` and return its observation."""
        self._restore(snapshot)
        return self._observe()

    @property
    def robot_position(self) -> tuple[float, float]:
        """Return the robot's centre."""
        return (self._x, self._y)

    def item_position(self, name: str) -> tuple[float, float] | None:
        """Return an item's centre (ground truth, also in the dark), if the episode has it."""
        p = self._items.get(name)
        return None if p is None else (p[0], p[1])

    @property
    def held(self) -> str | None:
        """Return the item the robot holds, if any."""
        return self._held

    # ----------------------------------------------------------------------------- internals
    def _fresh(self, rng: np.random.Generator) -> RoomsSnapshot:
        layout = sample_layout(self.config, rng)
        for novelty in self.novelties:
            layout = novelty.apply(layout, self.config, rng)
        return RoomsSnapshot(
            layout.robot, False, None, tuple((i.name, i.x, i.y) for i in layout.items),
            tuple(False for _ in layout.doors), tuple(d.locked for d in layout.doors),
            tuple(room not in layout.dark for room in ROOMS), layout,
        )  # fmt: skip

    def _restore(self, snap: RoomsSnapshot) -> None:
        self._x, self._y = snap.robot
        self._closed = snap.closed
        self._held = snap.held
        self._items = {name: [x, y] for name, x, y in snap.items}
        self._opened = list(snap.opened)
        self._locked = list(snap.locked)
        self._lit = dict(zip(ROOMS, snap.lit, strict=True))
        self.layout = snap.layout
        cfg = self.config
        self._walls = wall_rects(cfg, self.layout)
        self._panels = tuple(d.panel(cfg) for d in self.layout.doors)
        self._wall_reach = tuple((d.x, cfg.wall_half + cfg.robot_radius) for d in self.layout.doors)
        self._east = cfg.floor("east")
        self._static = self._static_features()

    def _hits(self, x: float, y: float) -> bool:
        for wx, reach in self._wall_reach:
            if abs(x - wx) < reach:
                break
        else:
            return False  # far from every wall: the common case, tested first
        r = self.config.robot_radius
        for rect in self._walls:
            if disc_hits(x, y, r, rect):
                return True
        for i, rect in enumerate(self._panels):
            if not self._opened[i] and disc_hits(x, y, r, rect):
                return True
        return False

    def _push_doors(self, x: float, y: float) -> None:
        """Open every closed door the robot at ``(x, y)`` would push that yields to it."""
        r = self.config.robot_radius
        for i, door in enumerate(self.layout.doors):
            if self._opened[i] or abs(x - door.x) >= self._wall_reach[i][1]:
                continue
            if not disc_hits(x, y, r, self._panels[i]):
                continue
            if self._locked[i] and door.key is not None and self._held == door.key:
                self._locked[i] = False
            if not self._locked[i]:
                self._opened[i] = True

    def _move(self, dx: float, dy: float) -> None:
        cfg = self.config
        r = cfg.robot_radius
        x0, y0 = self._x, self._y
        tx = min(max(x0 + dx, r), cfg.width - r)
        ty = min(max(y0 + dy, r), cfg.room_size - r)
        self._push_doors(tx, ty)
        if not self._hits(tx, ty):
            self._place(tx, ty)
            return
        lo, hi = 0.0, 1.0
        for _ in range(_BISECTIONS):
            mid = 0.5 * (lo + hi)
            if self._hits(x0 + mid * (tx - x0), y0 + mid * (ty - y0)):
                hi = mid
            else:
                lo = mid
        px, py = x0 + lo * (tx - x0), y0 + lo * (ty - y0)
        if not self._hits(tx, py):  # slide along the contact, x first
            px = tx
        if not self._hits(px, ty):
            py = ty
        self._place(px, py)

    def _place(self, x: float, y: float) -> None:
        self._x, self._y = x, y
        if self._held is not None:
            self._items[self._held] = [x, y]

    def _trigger_pads(self) -> None:
        r2 = self.config.pad_radius**2
        for pad in self.layout.pads:
            if (self._x - pad.x) ** 2 + (self._y - pad.y) ** 2 > r2:
                continue
            if pad.unlocks is not None:
                self._locked[self._door_index(pad.unlocks)] = False
            if pad.lights is not None:
                self._lit[pad.lights] = True

    def _door_index(self, name: str) -> int:
        return next(i for i, d in enumerate(self.layout.doors) if d.name == name)

    def _seen(self, name: str) -> bool:
        if self._held == name:
            return True
        p = self._items[name]
        return self._lit[self.config.room_at(p[0])]

    def _actuate(self, close: bool) -> None:
        if close and not self._closed:
            self._closed = True
            best, best_d = None, self.config.grasp_radius
            for name, p in self._items.items():
                d = math.hypot(p[0] - self._x, p[1] - self._y)
                if d <= best_d and self._seen(name):
                    best, best_d = name, d
            if best is not None:
                self._held = best
                self._items[best] = [self._x, self._y]
        elif not close and self._closed:
            self._closed = False
            self._held = None  # the item stays where it is: under the robot

    def _delivered(self) -> bool:
        p = self._items["parcel"]
        lo, hi = self._east
        return self._held != "parcel" and lo <= p[0] <= hi

    def _static_features(self) -> list[float]:
        lay = self.layout
        out = [1.0 if lay.item("key") is not None else 0.0]
        for door in lay.doors:
            out += [door.x, door.y]
        for name in ("button", "switch"):
            pad = lay.pad(name)
            out += [0.0, 0.0, 0.0] if pad is None else [1.0, pad.x, pad.y]
        return out

    def _item_features(self, name: str) -> list[float]:
        p = self._items.get(name)
        if p is None or not self._seen(name):
            return [0.0, 0.0, 0.0, float(self._held == name), 0.0, 0.0]
        return [1.0, p[0], p[1], float(self._held == name), p[0] - self._x, p[1] - self._y]

    def _observe(self) -> np.ndarray:
        dyn = [self._x, self._y, float(self._closed)]
        for name in ITEMS:
            dyn += self._item_features(name)
        for opened, locked in zip(self._opened, self._locked, strict=True):
            dyn += [float(opened), float(locked)]
        dyn += [float(self._lit[room]) for room in ROOMS]
        return np.array(dyn + self._static, dtype=np.float32)


def _unit(v: float) -> float:
    return -1.0 if v < -1.0 else (1.0 if v > 1.0 else v)
