"""The rooms detector ``d``: observation vector -> symbolic :class:`~cdi_plan.model.State`.

Predicates of ``domains/delivery.pddl``; objects ``robot``, the items ``parcel`` and ``key``,
the rooms ``west``, ``mid``, ``east``, the doorways ``d1``, ``d2`` and the pads ``button`` and
``switch``. Facts about an item exist only while it is seen. Optional numeric fluents: the
distance from the robot to every seen item, doorway and pad, on a grid. The table of
predicates and thresholds is in ``docs/worlds.md``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from fractions import Fraction

import numpy as np

from cdi_plan.model import Atom, FluentMap, Number, State
from cdi_rl.envs.perception import quantise
from cdi_rl.envs.rooms.config import DOORS, ITEMS, ROBOT, ROOMS, RoomsConfig
from cdi_rl.envs.rooms.observation import OBS_DIM, field_slice

__all__ = ["RoomsDetector"]

_HAND_OPEN = Atom("hand_open", (ROBOT,))
_IN = {room: Atom("in", (ROBOT, room)) for room in ROOMS}
_LIGHT = {room: Atom("light_on", (room,)) for room in ROOMS}
_CONNECTS = tuple(
    Atom("connects", (door, a, b)) for door, rooms in DOORS.items() for a, b in (rooms, rooms[::-1])
)


def _at(name: str) -> int:
    return int(field_slice(name).start)


@dataclass(frozen=True, slots=True)
class RoomsDetector:
    """Map rooms observations to symbolic states.

    :ivar config: the world's constants (room floors, robot and grasp radii).
    :ivar fluents: whether to add the numeric ``distance`` fluents.
    :ivar grid: cell size (m) fluents are rounded to; ``None`` keeps the exact binary value.
    :ivar eps: slack (m) against float32 rounding: room tests widen by it, ``near`` narrows by
        it (so that ``near`` implies that closing the hand grasps).
    """

    config: RoomsConfig = field(default_factory=RoomsConfig)
    fluents: bool = False
    grid: Fraction | None = Fraction(1, 100)
    eps: float = 1e-4

    def __call__(self, obs: np.ndarray | list[float]) -> State:
        """Return the symbolic state the observation shows.

        :raises ValueError: the observation does not have the rooms layout's length.
        """
        o = obs.tolist() if isinstance(obs, np.ndarray) else list(obs)
        if len(o) != OBS_DIM:
            raise ValueError(f"expected a rooms observation of length {OBS_DIM}, got {len(o)}")
        facts = self._facts(o)
        fluents = FluentMap(self._distances(o)) if self.fluents else FluentMap()
        return State(frozenset(facts), fluents)

    def room_of(self, x: float, half: float) -> str | None:
        """Return the room whose floor holds ``[x - half, x + half]``, if one does."""
        e = self.eps
        for room in ROOMS:
            lo, hi = self.config.floor(room)
            if lo - e <= x - half and x + half <= hi + e:
                return room
        return None

    def _facts(self, o: list[float]) -> list[Atom]:
        facts: list[Atom] = list(_CONNECTS)
        room = self.room_of(o[0], self.config.robot_radius)
        if room is not None:
            facts.append(_IN[room])
        if o[_at("hand_closed")] < 0.5:
            facts.append(_HAND_OPEN)
        for item in ITEMS:
            facts += self._item_facts(o, item)
        for door in DOORS:
            if o[_at(f"{door}_open")] > 0.5:
                facts.append(Atom("open", (door,)))
            if o[_at(f"{door}_locked")] > 0.5:
                facts.append(Atom("locked", (door,)))
        light = _at("light")
        facts += [_LIGHT[room] for i, room in enumerate(ROOMS) if o[light + i] > 0.5]
        return facts

    def _item_facts(self, o: list[float], item: str) -> list[Atom]:
        if o[_at(f"{item}_seen")] < 0.5:
            return []
        if o[_at(f"{item}_held")] > 0.5:
            return [Atom("holding", (ROBOT, item)), Atom("near", (ROBOT, item))]
        facts = []
        room = self.room_of(o[_at(f"{item}_pos")], 0.0)
        if room is not None:
            facts.append(Atom("at", (item, room)))
        rel = _at(f"{item}_rel")
        if math.hypot(o[rel], o[rel + 1]) <= self.config.grasp_radius - self.eps:
            facts.append(Atom("near", (ROBOT, item)))
        return facts

    def _distances(self, o: list[float]) -> dict[Atom, Number]:
        x, y = o[0], o[1]
        raw: dict[Atom, float] = {}
        for item in ITEMS:
            if o[_at(f"{item}_seen")] > 0.5:
                rel = _at(f"{item}_rel")
                raw[Atom("distance", (ROBOT, item))] = math.hypot(o[rel], o[rel + 1])
        for door in DOORS:
            i = _at(f"{door}_pos")
            raw[Atom("distance", (ROBOT, door))] = math.hypot(o[i] - x, o[i + 1] - y)
        for pad in ("button", "switch"):
            if o[_at(f"{pad}_present")] > 0.5:
                i = _at(f"{pad}_pos")
                raw[Atom("distance", (ROBOT, pad))] = math.hypot(o[i] - x, o[i + 1] - y)
        return {atom: quantise(v, self.grid) for atom, v in raw.items()}
