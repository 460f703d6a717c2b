"""The detector ``d``: observation vector -> symbolic :class:`~cdi_plan.model.State`.

Predicates and fluents use the vocabulary of ``domains/pickplace.pddl``. Objects: ``gripper``,
``can``, the locations ``pick_bin`` and ``drop_bin``, and, when the world has them, ``door``,
``lock`` and ``switch``. Facts about the can (and distances to it) exist only while the light is
on. See ``docs/worlds.md`` for the table of predicates and thresholds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from fractions import Fraction

import numpy as np

from cdi_plan.model import Atom, FluentMap, Number, State
from cdi_rl.envs.perception import quantise
from cdi_rl.envs.pickplace.layout import WorldConfig
from cdi_rl.envs.pickplace.observation import OBS_DIM, field_slice

__all__ = ["Detector", "DetectorConfig", "quantise"]


@dataclass(frozen=True, slots=True)
class DetectorConfig:
    """Thresholds and output options of the detector."""

    grid: Fraction | None = Fraction(1, 100)
    """Cell size (m) numeric fluents are rounded to; ``None`` keeps the exact binary value."""
    fluents: bool = True
    """Whether to emit numeric fluents at all."""
    open_angle: float = math.pi / 4
    """Door angle (rad) from which ``open(door)`` holds."""
    eps: float = 1e-4
    """Slack (m) against float32 rounding: bin tests widen by it, ``near`` narrows by it (so
    that ``near`` implies the world would grasp)."""


_G, _CAN, _DOOR = "gripper", "can", "door"
_GRASPED = Atom("grasped", (_CAN,))
_OPEN_GRIPPER = Atom("gripper_open", (_G,))
_NEAR = Atom("near", (_G, _CAN))
_LOCKED = Atom("locked", (_DOOR,))
_OPEN = Atom("open", (_DOOR,))
_LIGHT = Atom("light_on")
_LOCATIONS = ("pick_bin", "drop_bin")
_AT = {loc: Atom("at", (_CAN, loc)) for loc in _LOCATIONS}
_AT_GRIPPER = {loc: Atom("at_gripper", (_G, loc)) for loc in _LOCATIONS}


def _idx(name: str) -> int:
    return int(field_slice(name).start)


@dataclass(frozen=True, slots=True)
class Detector:
    """Map tabletop observations to symbolic states.

    :ivar world: the world's constants (bin sizes, can size, grasp tolerances).
    :ivar config: thresholds and output options.
    """

    world: WorldConfig = field(default_factory=WorldConfig)
    config: DetectorConfig = field(default_factory=DetectorConfig)

    def __call__(self, obs: np.ndarray | list[float]) -> State:
        """Return the symbolic state the observation shows.

        :raises ValueError: the observation does not have the tabletop layout's length.
        """
        o = obs.tolist() if isinstance(obs, np.ndarray) else list(obs)
        if len(o) != OBS_DIM:
            raise ValueError(f"expected a tabletop observation of length {OBS_DIM}, got {len(o)}")
        facts = self._facts(o)
        fluents = FluentMap(self._fluents(o)) if self.config.fluents else FluentMap()
        return State(frozenset(facts), fluents)

    # --------------------------------------------------------------------------- booleans
    def _facts(self, o: list[float]) -> list[Atom]:
        facts: list[Atom] = []
        gx, gy = o[0], o[1]
        if o[_idx("gripper_closed")] < 0.5:
            facts.append(_OPEN_GRIPPER)
        if o[_idx("can_grasped")] > 0.5:
            facts.append(_GRASPED)
        for loc in _LOCATIONS:
            if self._over_bin(gx, gy, o, loc):
                facts.append(_AT_GRIPPER[loc])
        if o[_idx("light_on")] > 0.5:
            facts.append(_LIGHT)
            facts += self._can_facts(o)
        if o[_idx("door_present")] > 0.5:
            if o[_idx("door_locked")] > 0.5:
                facts.append(_LOCKED)
            if o[_idx("door_angle")] >= self.config.open_angle:
                facts.append(_OPEN)
        return facts

    def _bin(self, o: list[float], loc: str) -> tuple[float, float, float, float]:
        i = _idx(loc)
        floor = o[i + 2]
        return o[i], o[i + 1], floor, floor + self.world.wall_height

    def _over_bin(self, x: float, y: float, o: list[float], loc: str) -> bool:
        bx, by, _, _ = self._bin(o, loc)
        hx, hy = self.world.bin_half
        e = self.config.eps
        return abs(x - bx) <= hx + e and abs(y - by) <= hy + e

    def _can_facts(self, o: list[float]) -> list[Atom]:
        w, e = self.world, self.config.eps
        i = _idx("can_pos")
        cx, cy, cz = o[i], o[i + 1], o[i + 2]
        bottom = cz - 0.5 * w.can_height
        facts = []
        for loc in _LOCATIONS:
            _, _, floor, rim = self._bin(o, loc)
            if self._over_bin(cx, cy, o, loc) and floor - e <= bottom < rim:
                facts.append(_AT[loc])
        j = _idx("can_rel")
        dxy = math.hypot(o[j], o[j + 1])
        dz = o[j + 2] - 0.5 * w.can_height + w.grasp_height
        if dxy <= w.grasp_tolerance_xy - e and abs(dz) <= w.grasp_tolerance_z - e:
            facts.append(_NEAR)
        return facts

    # --------------------------------------------------------------------------- numbers
    def _fluents(self, o: list[float]) -> dict[Atom, Number]:
        w, grid = self.world, self.config.grid
        g = (o[0], o[1], o[2])
        raw: dict[Atom, float] = {Atom("height", (_G,)): g[2]}
        for loc in _LOCATIONS:
            bx, by, _, rim = self._bin(o, loc)
            raw[Atom("distance", (_G, loc))] = math.dist(g, (bx, by, rim))
        if o[_idx("light_on")] > 0.5:
            i = _idx("can_pos")
            c = (o[i], o[i + 1], o[i + 2])
            grasp = (c[0], c[1], c[2] - 0.5 * w.can_height + w.grasp_height)
            raw[Atom("height", (_CAN,))] = c[2] - 0.5 * w.can_height
            raw[Atom("distance", (_G, _CAN))] = math.dist(g, grasp)
            bx, by, _, rim = self._bin(o, "drop_bin")
            raw[Atom("distance", (_CAN, "drop_bin"))] = math.dist(c, (bx, by, rim))
        for zone, name in (("lock", "lock"), ("switch", "switch")):
            if o[_idx(f"{zone}_present")] > 0.5:
                i = _idx(f"{zone}_zone")
                raw[Atom("distance", (_G, name))] = math.dist(g, (o[i], o[i + 1], o[i + 2]))
        if o[_idx("door_present")] > 0.5:
            raw[Atom("opening", (_DOOR,))] = o[_idx("door_angle")] / (0.5 * math.pi)
        return {atom: quantise(v, grid) for atom, v in raw.items()}
