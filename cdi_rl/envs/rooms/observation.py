"""The flat observation vector of the rooms world: one fixed layout under every novelty.

Entries of a thing an episode does not have are 0 with its ``*_present`` flag 0. An item the
robot cannot see (lying in a dark room) has ``*_seen`` 0 and its position entries 0: the vector
never leaks it. The first :data:`DYNAMIC_DIM` entries change within an episode, the rest are
fixed at reset.
"""

from __future__ import annotations

from itertools import accumulate

import numpy as np

from cdi_rl.envs.rooms.config import RoomsConfig

__all__ = ["DYNAMIC_DIM", "FIELDS", "OBS_DIM", "field_slice", "observation_bounds"]

FIELDS: tuple[tuple[str, int, str], ...] = (
    ("robot", 2, "robot centre x, y (m)"),
    ("hand_closed", 1, "1 when the hand is closed"),
    ("parcel_seen", 1, "1 when the parcel is seen (held, or lying in a lit room)"),
    ("parcel_pos", 2, "parcel centre x, y (m); 0 when not seen"),
    ("parcel_held", 1, "1 while the robot holds the parcel"),
    ("parcel_rel", 2, "parcel centre minus robot centre (m); 0 when not seen"),
    ("key_seen", 1, "1 when the key is seen; 0 without a key"),
    ("key_pos", 2, "key centre x, y (m); 0 when not seen"),
    ("key_held", 1, "1 while the robot holds the key"),
    ("key_rel", 2, "key centre minus robot centre (m); 0 when not seen"),
    ("d1_open", 1, "1 once door d1 has slid open"),
    ("d1_locked", 1, "1 while door d1 is locked (its lock light is perceived)"),
    ("d2_open", 1, "1 once door d2 has slid open"),
    ("d2_locked", 1, "1 while door d2 is locked"),
    ("light", 3, "1 where the light is on: west, mid, east"),
    ("key_present", 1, "1 when the episode has a key"),
    ("d1_pos", 2, "doorway d1: its wall's x, its opening's centre y (m)"),
    ("d2_pos", 2, "doorway d2: its wall's x, its opening's centre y (m)"),
    ("button_present", 1, "1 with a button (it unlocks a door)"),
    ("button_pos", 2, "button centre x, y (m)"),
    ("switch_present", 1, "1 with a light switch"),
    ("switch_pos", 2, "light switch centre x, y (m)"),
)
"""``(name, width, meaning)`` of each block, in order."""

_ENDS = tuple(accumulate(width for _, width, _ in FIELDS))
_SLICES: dict[str, slice] = {
    name: slice(end - width, end) for (name, width, _), end in zip(FIELDS, _ENDS, strict=True)
}

OBS_DIM: int = _ENDS[-1]
"""Length of the observation vector."""

DYNAMIC_DIM: int = _SLICES["light"].stop
"""The first ``DYNAMIC_DIM`` entries change within an episode; the rest are fixed at reset."""


def field_slice(name: str) -> slice:
    """Return the slice of the block ``name`` in the observation vector.

    :raises KeyError: no such block.
    """
    return _SLICES[name]


def observation_bounds(cfg: RoomsConfig) -> tuple[np.ndarray, np.ndarray]:
    """Return the ``(low, high)`` bounds of the observation space.

    Flags lie in ``[0, 1]``, positions in the floor's box, relative positions in plus or
    minus the floor's width.
    """
    low = np.zeros(OBS_DIM, dtype=np.float32)
    high = np.ones(OBS_DIM, dtype=np.float32)
    for name, width, _ in FIELDS:
        s = _SLICES[name]
        if name.endswith("_rel"):
            low[s], high[s] = -cfg.width, cfg.width
        elif width == 2:  # positions: x, then y
            high[s.start], high[s.start + 1] = cfg.width, cfg.room_size
    return low, high
