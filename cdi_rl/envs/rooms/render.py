"""A top view of the rooms world as an RGB array, drawn with numpy alone (about a millisecond).

Floor light grey (a dark room dark grey), walls charcoal, closed doors brown (locked: red),
the button red, the switch yellow, the parcel blue, the key gold, the robot green (a black
centre while its hand is closed). North is up.
"""

from __future__ import annotations

import numpy as np

from cdi_rl.envs.rooms.config import ROOMS, RoomsConfig
from cdi_rl.envs.rooms.layout import Rect, RoomsSnapshot, wall_rects

__all__ = ["render_top"]

_COLOURS = {
    "floor": (225, 225, 220),
    "dark": (90, 90, 100),
    "wall": (50, 50, 55),
    "door": (150, 100, 50),
    "locked": (200, 40, 40),
    "button": (220, 60, 60),
    "switch": (245, 215, 60),
    "parcel": (50, 90, 200),
    "key": (160, 110, 20),
    "robot": (40, 160, 80),
    "hand": (0, 0, 0),
}


class _Canvas:
    """An RGB image of the floor with metres mapped to pixels (row 0 is the north edge)."""

    def __init__(self, cfg: RoomsConfig, scale: int) -> None:
        self.h, self.w = round(cfg.room_size * scale), round(cfg.width * scale)
        self.scale = scale
        self.img = np.empty((self.h, self.w, 3), dtype=np.uint8)
        self.img[:] = _COLOURS["floor"]

    def _cols(self, x0: float, x1: float) -> slice:
        return slice(max(round(x0 * self.scale), 0), min(round(x1 * self.scale), self.w))

    def _rows(self, y0: float, y1: float) -> slice:
        h = self.h
        return slice(max(round(h - y1 * self.scale), 0), min(round(h - y0 * self.scale), h))

    def rect(self, r: Rect, colour: str) -> None:
        """Fill ``r``."""
        self.img[self._rows(r.y0, r.y1), self._cols(r.x0, r.x1)] = _COLOURS[colour]

    def disc(self, x: float, y: float, radius: float, colour: str) -> None:
        """Fill the disc of ``radius`` around ``(x, y)``; an unknown colour name is blue."""
        rs, cs = self._rows(y - radius, y + radius), self._cols(x - radius, x + radius)
        py = (self.h - (np.arange(rs.start, rs.stop) + 0.5))[:, None] / self.scale
        px = (np.arange(cs.start, cs.stop) + 0.5)[None, :] / self.scale
        inside = (px - x) ** 2 + (py - y) ** 2 <= radius * radius
        self.img[rs, cs][inside] = _COLOURS.get(colour, _COLOURS["parcel"])


def render_top(snap: RoomsSnapshot, cfg: RoomsConfig, scale: int = 200) -> np.ndarray:
    """Return the top view of ``snap`` as a ``uint8`` array of shape ``(H, W, 3)``.

    The picture is ground truth, for people: it shows an item lying in a dark room too.

    :param scale: pixels per metre.
    """
    canvas = _Canvas(cfg, scale)
    for room, lit in zip(ROOMS, snap.lit, strict=True):
        if not lit:
            lo, hi = cfg.floor(room)
            canvas.rect(Rect(lo, hi, 0.0, cfg.room_size), "dark")
    for r in wall_rects(cfg, snap.layout):
        canvas.rect(r, "wall")
    for door, opened, locked in zip(snap.layout.doors, snap.opened, snap.locked, strict=True):
        if not opened:
            canvas.rect(door.panel(cfg), "locked" if locked else "door")
    for pad in snap.layout.pads:
        canvas.disc(pad.x, pad.y, cfg.pad_radius, pad.name)
    for name, x, y in snap.items:
        if name != snap.held:
            canvas.disc(x, y, cfg.item_radius, name)
    x, y = snap.robot
    canvas.disc(x, y, cfg.robot_radius, "robot")
    if snap.held is not None:
        canvas.disc(x, y, 0.6 * cfg.item_radius, snap.held)
    if snap.closed:
        canvas.disc(x, y, 0.25 * cfg.robot_radius, "hand")
    return canvas.img
