"""Novelties of the rooms world: named, real changes of its episodes, and their registry.

A novelty returns an edited copy of each episode's :class:`~.layout.RoomsLayout`, drawing its
random parameters from the episode's generator. Where a novelty puts a pad, it keeps the pad
off every path the base executors drive (the base plan must not trigger a trick by chance).
Register your own with :data:`NOVELTIES` (``NOVELTIES.register(MyNovelty())``); combine
several with ``+`` (``"locked+dark"``).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, replace
from typing import ClassVar

import numpy as np

from cdi_plan.exceptions import InputError
from cdi_rl.envs.rooms.config import RoomsConfig
from cdi_rl.envs.rooms.layout import Item, Pad, RoomsLayout

__all__ = ["NOVELTIES", "Dark", "Keyed", "Locked", "NoveltyRegistry", "RoomsNovelty", "resolve"]


class RoomsNovelty(ABC):
    """A change of the rooms world.

    :cvar name: the registry name.
    :cvar breaks: the base plan's step this novelty makes fail (a grounded action).
    :cvar status: how that step fails (``timeout`` or ``not_applicable``).
    :cvar trick: the literals the repair makes true, in order, each one the detector reports
        (``(not (locked d2))``): the checkpoints an agent must learn to reach; the last is the
        one the failed step needs.
    :cvar summary: one sentence saying what changes and why that step fails.
    """

    name: ClassVar[str]
    breaks: ClassVar[str]
    status: ClassVar[str]
    trick: ClassVar[tuple[str, ...]]
    summary: ClassVar[str]

    @abstractmethod
    def apply(self, layout: RoomsLayout, cfg: RoomsConfig, rng: np.random.Generator) -> RoomsLayout:
        """Return ``layout`` changed by this novelty, drawing any randomness from ``rng``."""


def _band(
    rng: np.random.Generator, band: tuple[float, float], size: float, other: Pad | None
) -> float:
    """Draw ``y`` in a band along the south or the north wall of a room, by a coin flip.

    With ``other`` (a pad already in the room) the band is along the other wall: a visit to
    one pad, and the base paths from it, then never cross the other.
    """
    north = rng.random() >= 0.5
    if other is not None:
        north = other.y < 0.5 * size
    y = float(rng.uniform(*band))
    return size - y if north else y


@dataclass(frozen=True, slots=True)
class Locked(RoomsNovelty):
    """Door ``d2`` is locked; a button on the floor of ``mid``, by a side wall, unlocks it."""

    button_x: tuple[float, float] = (1.35, 1.7)
    """Interval the button's ``x`` is drawn from."""
    button_band: tuple[float, float] = (0.08, 0.16)
    """Its distance from the south or the north wall (by a coin flip; the other wall than a
    switch's): off the base executors' paths, which keep at least 0.25 from both."""

    name: ClassVar[str] = "locked"
    breaks: ClassVar[str] = "(move robot mid east d2)"
    status: ClassVar[str] = "timeout"
    trick: ClassVar[tuple[str, ...]] = ("(not (locked d2))",)
    summary: ClassVar[str] = (
        "door d2 is locked (its lock light shows it): pushed, it does not yield, so the carry "
        "into east stops at it; rolling onto a button by a side wall of mid unlocks it"
    )

    def apply(self, layout: RoomsLayout, cfg: RoomsConfig, rng: np.random.Generator) -> RoomsLayout:
        """Lock ``d2`` and add the button."""
        x = float(rng.uniform(*self.button_x))
        y = _band(rng, self.button_band, cfg.room_size, layout.pad("switch"))
        door = replace(layout.door("d2"), locked=True)
        return layout.with_door(door).adding(Pad("button", x, y, unlocks="d2"))


@dataclass(frozen=True, slots=True)
class Keyed(RoomsNovelty):
    """Door ``d1`` is locked and opens only to a push by the robot holding the key."""

    key_region: tuple[float, float, float, float] = (0.55, 0.8, 0.15, 0.85)
    """Box ``(x0, x1, y0, y1)`` in ``west`` the key is drawn in: the east half of the room,
    within 0.7 of the doorway (the empty-handed base ``move`` drives over it harmlessly)."""

    name: ClassVar[str] = "keyed"
    breaks: ClassVar[str] = "(move robot west mid d1)"
    status: ClassVar[str] = "timeout"
    trick: ClassVar[tuple[str, ...]] = ("(holding robot key)", "(not (locked d1))")
    summary: ClassVar[str] = (
        "door d1 is locked and a key lies in west: the door yields only to a push by the robot "
        "holding the key, so the empty-handed move into mid stops at it"
    )

    def apply(self, layout: RoomsLayout, cfg: RoomsConfig, rng: np.random.Generator) -> RoomsLayout:
        """Lock ``d1`` with the key and put the key in ``west``."""
        x0, x1, y0, y1 = self.key_region
        key = Item("key", float(rng.uniform(x0, x1)), float(rng.uniform(y0, y1)))
        door = replace(layout.door("d1"), locked=True, key="key")
        return layout.with_door(door).adding(key)


@dataclass(frozen=True, slots=True)
class Dark(RoomsNovelty):
    """The light of ``mid`` is off; a switch on its floor near door ``d1`` turns it on."""

    switch_x: tuple[float, float] = (1.12, 1.28)
    """Interval the switch's ``x`` is drawn from (beside the wall of ``d1``)."""
    switch_band: tuple[float, float] = (0.08, 0.18)
    """Its distance from the south or the north wall (by a coin flip; the other wall than a
    button's)."""

    name: ClassVar[str] = "dark"
    breaks: ClassVar[str] = "(reach robot parcel mid)"
    status: ClassVar[str] = "not_applicable"
    trick: ClassVar[tuple[str, ...]] = ("(light_on mid)",)
    summary: ClassVar[str] = (
        "mid is dark: the parcel lying there is not seen (0 in the observation, no fact about "
        "it) and cannot be grasped, so reach's precondition (at parcel mid) is not perceived; "
        "rolling onto a switch near d1 turns the light on"
    )

    def apply(self, layout: RoomsLayout, cfg: RoomsConfig, rng: np.random.Generator) -> RoomsLayout:
        """Switch ``mid``'s light off and add the switch."""
        x = float(rng.uniform(*self.switch_x))
        y = _band(rng, self.switch_band, cfg.room_size, layout.pad("button"))
        dark = replace(layout, dark=layout.dark | {"mid"})
        return dark.adding(Pad("switch", x, y, lights="mid"))


class NoveltyRegistry:
    """Novelties by name; ``base`` is none and ``a+b`` composes."""

    def __init__(self, novelties: Sequence[RoomsNovelty] = ()) -> None:
        self._by_name: dict[str, RoomsNovelty] = {}
        for novelty in novelties:
            self.register(novelty)

    def register(self, novelty: RoomsNovelty, *, replace: bool = False) -> None:
        """Register ``novelty`` under its ``name``.

        :raises InputError: the name is taken (pass ``replace=True``), is ``base``, is empty or
            holds ``+``.
        """
        name = novelty.name
        if not name or name == "base" or "+" in name:
            raise InputError(f"cannot register a novelty named {name!r}")
        if name in self._by_name and not replace:
            raise InputError(f"a rooms novelty named {name!r} is already registered")
        self._by_name[name] = novelty

    def names(self) -> tuple[str, ...]:
        """Return ``"base"`` followed by the registered names, sorted."""
        return ("base", *sorted(self._by_name))

    def __iter__(self) -> Iterator[RoomsNovelty]:
        return iter(self._by_name[name] for name in sorted(self._by_name))

    def __getitem__(self, name: str) -> RoomsNovelty:
        """Return the novelty called ``name``.

        :raises InputError: no such novelty; the message lists the valid names.
        """
        novelty = self._by_name.get(name)
        if novelty is None:
            valid = ", ".join(self.names())
            raise InputError(f"unknown rooms novelty {name!r}; valid names: {valid}")
        return novelty


NOVELTIES = NoveltyRegistry([Locked(), Keyed(), Dark()])
"""The rooms world's novelties (``locked``, ``keyed``, ``dark``)."""

NoveltySpec = str | RoomsNovelty | Sequence[str | RoomsNovelty]
"""``"base"``, a name, ``"a+b"``, a novelty, or a sequence of names and novelties."""


def resolve(spec: NoveltySpec) -> tuple[RoomsNovelty, ...]:
    """Turn a novelty spec into novelties, in order.

    :raises InputError: a name is unknown or given twice, or an entry is neither a name nor a
        novelty.
    """
    if isinstance(spec, RoomsNovelty):
        spec = [spec]
    items = spec.split("+") if isinstance(spec, str) else spec
    out: list[RoomsNovelty] = []
    for item in items:
        if isinstance(item, str):
            if item.strip() == "base":
                continue
            item = NOVELTIES[item.strip()]
        if not isinstance(item, RoomsNovelty):
            raise InputError(f"a rooms novelty must be a name or a RoomsNovelty, not {item!r}")
        if any(n.name == item.name for n in out):
            raise InputError(f"novelty {item.name!r} is given twice")
        out.append(item)
    return tuple(out)
