"""Novelties: named, real changes of the tabletop world, injected at construction.

A novelty edits the sampled :class:`~cdi_rl.envs.pickplace.layout.Layout` of every episode before
its geometry is built. Register your own with :func:`register_novelty`; combine several with ``+``
(``"locked+lightoff"``).
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Sequence
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from cdi_plan.exceptions import InputError
from cdi_rl.envs.pickplace.layout import Layout, WorldConfig, Zone, door_panel

__all__ = [
    "Elevated",
    "Hole",
    "LightOff",
    "Locked",
    "Novelty",
    "Obstacle",
    "get_novelty",
    "novelty_names",
    "register_novelty",
    "resolve_novelties",
]


class Novelty(ABC):
    """A change of the world.

    :cvar name: the registry name.
    :cvar breaks: the base operator whose executor this novelty makes fail, or ``None``.
    :cvar summary: one sentence saying what changes and why that operator fails.
    """

    name: ClassVar[str]
    breaks: ClassVar[str | None]
    summary: ClassVar[str]

    @abstractmethod
    def apply(self, layout: Layout, cfg: WorldConfig, rng: np.random.Generator) -> None:
        """Edit ``layout`` in place, drawing any randomness from ``rng``."""


@dataclass(frozen=True, slots=True)
class Hole(Novelty):
    """A plate over the drop bin with a small square hole away from its centre."""

    half_size: float = 0.04
    """Half side of the hole; the can passes when its axis is within ``half_size - radius``."""
    min_offset: float = 0.05
    """Smallest distance between the hole's centre and the bin's centre."""

    name: ClassVar[str] = "hole"
    breaks: ClassVar[str | None] = "drop"
    summary: ClassVar[str] = (
        "a plate covers the drop bin at rim height, with a hole off-centre: a can released over "
        "the bin's centre lands on the plate, not in the bin"
    )

    def apply(self, layout: Layout, cfg: WorldConfig, rng: np.random.Generator) -> None:
        """Place the plate's hole at a random spot away from the bin's centre.

        :raises InputError: no such spot exists for this bin size.
        """
        cx, cy = cfg.drop_center
        shrink = max(self.half_size, cfg.can_radius) + 0.005
        hx, hy = cfg.bin_half[0] - shrink, cfg.bin_half[1] - shrink
        if hx <= 0.0 or hy <= 0.0 or math.hypot(hx, hy) < self.min_offset:
            raise InputError(f"a hole of half size {self.half_size} at >= {self.min_offset} from "
                             "the centre does not fit in the drop bin")  # fmt: skip
        while True:  # rejection sampling; the check above makes acceptance likely
            dx, dy = float(rng.uniform(-hx, hx)), float(rng.uniform(-hy, hy))
            if math.hypot(dx, dy) >= self.min_offset:
                break
        layout.hole = (cx + dx, cy + dy, self.half_size)


@dataclass(frozen=True, slots=True)
class Elevated(Novelty):
    """The drop bin stands on a pedestal."""

    height: float = 0.2
    """Height of the drop bin's floor above the table."""

    name: ClassVar[str] = "elevated"
    breaks: ClassVar[str | None] = "reach_drop"
    summary: ClassVar[str] = (
        "the drop bin stands on a pedestal: carried at the usual height, the can hits the "
        "pedestal and never gets over the bin"
    )

    def apply(self, layout: Layout, cfg: WorldConfig, rng: np.random.Generator) -> None:
        """Raise the drop bin's floor."""
        layout.drop_floor = self.height


@dataclass(frozen=True, slots=True)
class Obstacle(Novelty):
    """A pole from the table to above the workspace, on the straight path from can to drop bin."""

    radius: float = 0.04
    """Radius of the pole."""

    name: ClassVar[str] = "obstacle"
    breaks: ClassVar[str | None] = "reach_drop"
    summary: ClassVar[str] = (
        "a pole half-way between the bins stands on the straight line from the can to the drop "
        "bin and is too tall to pass over: the straight carry is blocked"
    )

    def apply(self, layout: Layout, cfg: WorldConfig, rng: np.random.Generator) -> None:
        """Put the pole where the line from the can to the drop bin's centre crosses mid-way."""
        ax, ay = layout.can
        bx, by = cfg.drop_center
        x = 0.5 * (cfg.pick_center[0] + bx)
        t = (x - ax) / (bx - ax)
        layout.pole = (x, ay + t * (by - ay), self.radius)


def _side_zone(cfg: WorldConfig, rng: np.random.Generator, other: Zone | None) -> Zone:
    """Sample a trigger zone beside the pick side, on the other side from ``other`` if any."""
    side = 1.0 if rng.random() < 0.5 else -1.0
    if other is not None:
        side = -1.0 if other.y > 0.0 else 1.0
    x = float(rng.uniform(-0.2, -0.1))
    y = side * float(rng.uniform(0.2, cfg.y_range[1] - 0.04))
    return Zone(x, y, float(rng.uniform(0.1, 0.2)), 0.03)


@dataclass(frozen=True, slots=True)
class Locked(Novelty):
    """A wall between the bins with a locked door; a sensor zone on the pick side unlocks it."""

    name: ClassVar[str] = "locked"
    breaks: ClassVar[str | None] = "reach_drop"
    summary: ClassVar[str] = (
        "a wall with a door separates the bins; the door is locked until the gripper visits a "
        "lock sensor zone, after which pushing swings it open: the carry hits the locked door"
    )

    def apply(self, layout: Layout, cfg: WorldConfig, rng: np.random.Generator) -> None:
        """Add the wall, the locked door and the lock sensor zone."""
        layout.door = door_panel(cfg)
        layout.door_locked = True
        layout.lock_zone = _side_zone(cfg, rng, layout.switch_zone)


@dataclass(frozen=True, slots=True)
class LightOff(Novelty):
    """The light is off until the gripper visits the light switch zone."""

    name: ClassVar[str] = "lightoff"
    breaks: ClassVar[str | None] = "reach_pick"
    summary: ClassVar[str] = (
        "the light is off: the can's pose and every distance to it vanish from the observation "
        "and the detector until the gripper visits the switch, so reach_pick cannot start "
        "(its precondition at(can,pick_bin) is not perceived)"
    )

    def apply(self, layout: Layout, cfg: WorldConfig, rng: np.random.Generator) -> None:
        """Switch the light off and add the switch zone."""
        layout.light_on = False
        layout.switch_zone = _side_zone(cfg, rng, layout.lock_zone)


_REGISTRY: dict[str, Novelty] = {}


def register_novelty(novelty: Novelty, *, replace: bool = False) -> None:
    """Register ``novelty`` under its ``name``.

    :raises InputError: the name is taken (pass ``replace=True``), is ``base``, or contains ``+``.
    """
    name = novelty.name
    if name == "base" or "+" in name or not name:
        raise InputError(f"cannot register a novelty named {name!r}")
    if name in _REGISTRY and not replace:
        raise InputError(f"a novelty named {name!r} is already registered")
    _REGISTRY[name] = novelty


def novelty_names() -> tuple[str, ...]:
    """Return ``"base"`` followed by the registered novelty names, sorted."""
    return ("base", *sorted(_REGISTRY))


def get_novelty(name: str) -> Novelty:
    """Return the registered novelty called ``name``.

    :raises InputError: no such novelty; the message lists the valid names.
    """
    try:
        return _REGISTRY[name]
    except KeyError:
        valid = ", ".join(novelty_names())
        raise InputError(f"unknown novelty {name!r}; valid names: {valid}") from None


def resolve_novelties(spec: str | Novelty | Sequence[str | Novelty]) -> tuple[Novelty, ...]:
    """Turn a novelty spec into novelties: ``"base"``, ``"hole"``, ``"locked+lightoff"``, objects.

    :raises InputError: a name is unknown or repeated.
    """
    items: Sequence[str | Novelty]
    items = (
        spec.split("+") if isinstance(spec, str) else [spec] if isinstance(spec, Novelty) else spec
    )
    out: list[Novelty] = []
    for item in items:
        novelty = item if isinstance(item, Novelty) else None
        if isinstance(item, str):
            name = item.strip()
            if name == "base":
                continue
            novelty = get_novelty(name)
        if novelty is None:
            raise InputError(f"a novelty must be a name or a Novelty, not {item!r}")
        if any(n.name == novelty.name for n in out):
            raise InputError(f"novelty {novelty.name!r} is given twice")
        out.append(novelty)
    return tuple(out)


for _novelty in (Hole(), Elevated(), Obstacle(), Locked(), LightOff()):
    register_novelty(_novelty)
