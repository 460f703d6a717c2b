"""Constants of the rooms world: three rooms in a row, their walls, doorways and the robot.

::

    y=1 +-----------+-----------+-----------+
        |   west    |    mid    |    east   |
        |  (start)  d1 (parcel) d2  (goal)  |
        |           |           |           |
    y=0 +-----------+-----------+-----------+
       x=0         x=1         x=2         x=3

Each inner wall has one doorway, closed by a sliding door that opens when pushed (unless
locked). Everything here is fixed; what one episode samples is in :mod:`.layout`.
"""

from __future__ import annotations

from dataclasses import dataclass

from cdi_plan.exceptions import InputError

__all__ = ["DOORS", "ITEMS", "PADS", "ROBOT", "ROOMS", "RoomsConfig"]

ROBOT = "robot"
"""The robot's object name."""
ROOMS: tuple[str, ...] = ("west", "mid", "east")
"""The rooms, west to east."""
ITEMS: tuple[str, ...] = ("parcel", "key")
"""The items the robot can carry (the key exists under the ``keyed`` novelty only)."""
DOORS: dict[str, tuple[str, str]] = {"d1": ("west", "mid"), "d2": ("mid", "east")}
"""Each doorway and the rooms it joins, west first; ``d1`` is in the wall at ``x = 1``."""
PADS: tuple[str, ...] = ("button", "switch")
"""Floor pads that trigger something when the robot rolls onto them (novelties only)."""


@dataclass(frozen=True, slots=True)
class RoomsConfig:
    """Sizes (metres), speeds and horizons of the rooms world."""

    room_size: float = 1.0
    """Side of each (square) room, wall centre to wall centre."""
    wall_half: float = 0.02
    """Half thickness of the inner walls."""
    door_half: float = 0.12
    """Half width of a doorway's opening."""
    door_range: tuple[float, float] = (0.3, 0.7)
    """Interval the centre ``y`` of each doorway is drawn from at every reset."""
    robot_radius: float = 0.06
    """Radius of the robot's disc."""
    max_step: float = 0.05
    """Displacement of the robot per axis for an action component of 1."""
    grasp_radius: float = 0.05
    """Closing the hand grasps a seen item whose centre is within this of the robot's centre."""
    item_radius: float = 0.04
    """Radius of an item (for pictures: items are flat and never obstruct the robot)."""
    pad_radius: float = 0.06
    """A pad triggers while the robot's centre is within this of the pad's centre."""
    approach: float = 0.05
    """Gap the scripted ``move`` keeps between the robot and a wall before and after a doorway."""
    start_region: tuple[float, float, float, float] = (0.15, 0.8, 0.15, 0.85)
    """Box ``(x0, x1, y0, y1)`` the robot starts in (inside ``west``)."""
    parcel_region: tuple[float, float, float, float] = (1.3, 1.7, 0.25, 0.75)
    """Box ``(x0, x1, y0, y1)`` the parcel starts in (inside ``mid``)."""
    max_episode_steps: int = 200
    """Horizon of :func:`~cdi_rl.envs.rooms.make_rooms` (a truncation, not a termination)."""

    def __post_init__(self) -> None:
        """Reject sizes that would break the kinematics.

        :raises InputError: a non-positive size, a doorway the robot does not fit through, or a
            step long enough to jump through a wall (collisions are tested at the end of a
            move, so a diagonal step must stay below the wall's thickness plus the robot's
            diameter).
        """
        sizes = (self.room_size, self.wall_half, self.door_half, self.robot_radius,
                 self.max_step, self.grasp_radius, self.item_radius, self.pad_radius)  # fmt: skip
        if min(sizes) <= 0.0:
            raise InputError("every size and the step of a RoomsConfig must be positive")
        if self.door_half <= self.robot_radius:
            raise InputError(
                f"door_half {self.door_half} must exceed robot_radius {self.robot_radius}: "
                "the robot would not fit through a doorway"
            )
        limit = 2.0 * (self.wall_half + self.robot_radius)
        if self.max_step * 2.0**0.5 >= limit:
            raise InputError(
                f"max_step {self.max_step} lets the robot jump through a wall: keep "
                f"max_step * sqrt(2) below 2 * (wall_half + robot_radius) = {limit:g}"
            )
        if self.max_episode_steps < 1:
            raise InputError(f"max_episode_steps must be at least 1, got {self.max_episode_steps}")

    @property
    def width(self) -> float:
        """Return the length of the whole floor along ``x``."""
        return self.room_size * len(ROOMS)

    def wall_x(self, door: str) -> float:
        """Return the ``x`` of the wall holding ``door``."""
        return self.room_size * (1 + ROOMS.index(DOORS[door][0]))

    def floor(self, room: str) -> tuple[float, float]:
        """Return the ``x`` interval of ``room``'s floor (between the faces of its walls)."""
        i = ROOMS.index(room)
        lo = i * self.room_size + (self.wall_half if i > 0 else 0.0)
        hi = (i + 1) * self.room_size - (self.wall_half if i < len(ROOMS) - 1 else 0.0)
        return lo, hi

    def room_at(self, x: float) -> str:
        """Return the room whose side of the walls' centre lines ``x`` is on."""
        i = min(max(int(x // self.room_size), 0), len(ROOMS) - 1)
        return ROOMS[i]
