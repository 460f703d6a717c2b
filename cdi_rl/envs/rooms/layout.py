"""One episode of the rooms world: what a reset samples and what novelties change.

A :class:`RoomsLayout` is an immutable value: :func:`sample_layout` draws the base episode
(the robot's start, the parcel's, the doorways' positions) and each novelty returns an edited
copy (a locked door, a key, a pad, a dark room). :func:`wall_rects` turns it into the static
collision geometry.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from cdi_plan.exceptions import InputError
from cdi_rl.envs.rooms.config import DOORS, RoomsConfig

__all__ = [
    "Door",
    "Item",
    "Pad",
    "Rect",
    "RoomsLayout",
    "RoomsSnapshot",
    "disc_hits",
    "sample_layout",
    "wall_rects",
]


@dataclass(frozen=True, slots=True)
class Rect:
    """An axis-aligned rectangle ``[x0, x1] x [y0, y1]``."""

    x0: float
    x1: float
    y0: float
    y1: float


def disc_hits(x: float, y: float, radius: float, rect: Rect) -> bool:
    """Return whether the disc of ``radius`` at ``(x, y)`` overlaps ``rect`` (touching is free)."""
    dx = max(rect.x0 - x, 0.0, x - rect.x1)
    dy = max(rect.y0 - y, 0.0, y - rect.y1)
    return dx * dx + dy * dy < radius * radius - 1e-12


@dataclass(frozen=True, slots=True)
class Door:
    """A doorway and its sliding door.

    :ivar name: ``d1`` or ``d2``.
    :ivar x: the centre line of its wall.
    :ivar y: the centre of its opening.
    :ivar locked: whether the door starts locked (a locked door does not yield to a push).
    :ivar key: the item that unlocks it when the robot holding it pushes the door, if any.
    """

    name: str
    x: float
    y: float
    locked: bool = False
    key: str | None = None

    def panel(self, cfg: RoomsConfig) -> Rect:
        """Return the closed door's rectangle (it fills the opening)."""
        w, h = cfg.wall_half, cfg.door_half
        return Rect(self.x - w, self.x + w, self.y - h, self.y + h)


@dataclass(frozen=True, slots=True)
class Item:
    """An item lying on the floor at the start: ``parcel`` or ``key``."""

    name: str
    x: float
    y: float


@dataclass(frozen=True, slots=True)
class Pad:
    """A floor pad that triggers once the robot's centre comes within the pad radius.

    :ivar unlocks: the door it unlocks, if any.
    :ivar lights: the room whose light it turns on, if any.
    """

    name: str
    x: float
    y: float
    unlocks: str | None = None
    lights: str | None = None


@dataclass(frozen=True, slots=True)
class RoomsLayout:
    """What one episode looks like before its first step.

    :ivar robot: the robot's start centre.
    :ivar items: the items on the floor.
    :ivar doors: the doorways, ``d1`` then ``d2``.
    :ivar pads: the floor pads.
    :ivar dark: the rooms whose light is off at the start.
    """

    robot: tuple[float, float]
    items: tuple[Item, ...]
    doors: tuple[Door, ...]
    pads: tuple[Pad, ...] = ()
    dark: frozenset[str] = frozenset()

    def door(self, name: str) -> Door:
        """Return the door called ``name``.

        :raises KeyError: there is none.
        """
        for door in self.doors:
            if door.name == name:
                return door
        raise KeyError(name)

    def with_door(self, door: Door) -> RoomsLayout:
        """Return a copy with ``door`` in place of the door of the same name."""
        return replace(self, doors=tuple(door if d.name == door.name else d for d in self.doors))

    def item(self, name: str) -> Item | None:
        """Return the item called ``name``, if the episode has it."""
        return next((i for i in self.items if i.name == name), None)

    def pad(self, name: str) -> Pad | None:
        """Return the pad called ``name``, if the episode has it."""
        return next((p for p in self.pads if p.name == name), None)

    def adding(self, thing: Item | Pad) -> RoomsLayout:
        """Return a copy with one more item or pad.

        :raises InputError: the episode already has one of that name (two novelties placing
            the same thing).
        """
        if self.item(thing.name) is not None or self.pad(thing.name) is not None:
            raise InputError(f"the layout already has a {thing.name!r}: the novelties conflict")
        if isinstance(thing, Item):
            return replace(self, items=(*self.items, thing))
        return replace(self, pads=(*self.pads, thing))


def _uniform(
    rng: np.random.Generator, box: tuple[float, float, float, float]
) -> tuple[float, float]:
    x0, x1, y0, y1 = box
    return float(rng.uniform(x0, x1)), float(rng.uniform(y0, y1))


def sample_layout(cfg: RoomsConfig, rng: np.random.Generator) -> RoomsLayout:
    """Draw a base episode: the robot in ``west``, the parcel in ``mid``, the two doorways."""
    robot = _uniform(rng, cfg.start_region)
    parcel = _uniform(rng, cfg.parcel_region)
    lo, hi = cfg.door_range
    doors = tuple(Door(name, cfg.wall_x(name), float(rng.uniform(lo, hi))) for name in DOORS)
    return RoomsLayout(robot, (Item("parcel", *parcel),), doors)


def wall_rects(cfg: RoomsConfig, layout: RoomsLayout) -> tuple[Rect, ...]:
    """Return the inner walls as rectangles, each split around its doorway's opening.

    The outer walls are the floor's boundary (the robot's centre is clamped inside it).
    """
    w, h, far = cfg.wall_half, cfg.door_half, cfg.room_size
    rects = []
    for door in layout.doors:
        rects.append(Rect(door.x - w, door.x + w, -far, door.y - h))
        rects.append(Rect(door.x - w, door.x + w, door.y + h, 2.0 * far))
    return tuple(rects)


@dataclass(frozen=True, slots=True)
class RoomsSnapshot:
    """Everything that changes within an episode, to restore a world exactly.

    :ivar items: ``(name, x, y)`` of every item (a held item is where the robot is).
    :ivar opened: whether each door of ``layout.doors`` is open, in order.
    :ivar locked: whether each door is locked, in order.
    :ivar lit: whether each room of :data:`~cdi_rl.envs.rooms.config.ROOMS` is lit, in order.
    """

    robot: tuple[float, float]
    closed: bool
    held: str | None
    items: tuple[tuple[str, float, float], ...]
    opened: tuple[bool, ...]
    locked: tuple[bool, ...]
    lit: tuple[bool, ...]
    layout: RoomsLayout
