"""The flat observation vector of the tabletop world: one fixed layout for every novelty.

Entries of a feature a novelty does not have are 0 with their ``*_present`` flag 0. In the dark
(``lightoff`` before the switch) the can's entries are 0: the vector never leaks its pose.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["FIELDS", "OBS_DIM", "field_slice", "observation_bounds"]

FIELDS: tuple[tuple[str, int, str], ...] = (
    ("gripper_pos", 3, "gripper position x, y, z (m)"),
    ("gripper_closed", 1, "1 when the gripper is closed"),
    ("can_pos", 3, "centre of the can x, y, z (m); 0 in the dark"),
    ("can_grasped", 1, "1 when the can is held (felt, so also in the dark)"),
    ("can_rel", 3, "can centre minus gripper position (m); 0 in the dark"),
    ("door_angle", 1, "door opening angle (rad, 0 closed, pi/2 fully open); 0 without a door"),
    ("door_locked", 1, "1 while the door is locked"),
    ("light_on", 1, "1 when the light is on (always 1 without the lightoff novelty)"),
    ("pick_bin", 3, "pick bin centre x, y and floor height (m)"),
    ("drop_bin", 3, "drop bin centre x, y and floor height (m)"),
    ("drop_rim", 1, "height of the top of the drop bin's walls (m)"),
    ("hole_present", 1, "1 with a plate over the drop bin"),
    ("hole", 3, "hole centre x, y and half size (m)"),
    ("pole_present", 1, "1 with a pole"),
    ("pole", 3, "pole centre x, y and radius (m)"),
    ("door_present", 1, "1 with a wall and a door between the bins"),
    ("door_hinge", 2, "door hinge x, y (m)"),
    ("lock_present", 1, "1 with a lock sensor zone"),
    ("lock_zone", 3, "lock sensor zone centre x, y, z (m)"),
    ("switch_present", 1, "1 with a light switch zone"),
    ("switch_zone", 3, "light switch zone centre x, y, z (m)"),
)
"""``(name, width, meaning)`` of each block, in order."""

_OFFSETS: dict[str, slice] = {}
_start = 0
for _name, _width, _ in FIELDS:
    _OFFSETS[_name] = slice(_start, _start + _width)
    _start += _width

OBS_DIM: int = _start
"""Length of the observation vector."""

DYNAMIC_DIM: int = _OFFSETS["light_on"].stop
"""The first ``DYNAMIC_DIM`` entries change within an episode; the rest are fixed at reset."""


def field_slice(name: str) -> slice:
    """Return the slice of the block ``name`` in the observation vector.

    :raises KeyError: no such block.
    """
    return _OFFSETS[name]


def observation_bounds() -> tuple[np.ndarray, np.ndarray]:
    """Return the ``(low, high)`` bounds of the observation space."""
    low = np.full(OBS_DIM, -1.0, dtype=np.float32)
    high = np.full(OBS_DIM, 1.0, dtype=np.float32)
    angle = _OFFSETS["door_angle"].start
    low[angle], high[angle] = 0.0, math.pi / 2 + 1e-3
    return low, high
