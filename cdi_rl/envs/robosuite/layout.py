"""The robosuite world's geometry, task frame and novelty layouts (no robosuite import).

Everything here is plain numpy so that the detector, the controllers and the registry can use the
robosuite world's constants without loading MuJoCo. :mod:`cdi_rl.envs.robosuite.env` (the only
module importing robosuite) builds the simulation from a :class:`RobosuiteLayout`.

**Task frame.** Observations, actions and every position below are in a frame in which the
robosuite world looks like the tabletop world: the origin is on the boundary between robosuite's
two bins at the height of their floors (world ``z = 0.82``), ``+x`` runs from the pick bin to the
drop bin (world ``+y``), ``+y`` points towards the robot (world ``-x``), ``z`` is up. See
:func:`to_world` and :func:`to_task`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from cdi_plan.exceptions import InputError
from cdi_rl.envs.pickplace.layout import WorldConfig, Zone
from cdi_rl.envs.pickplace.novelties import Novelty, resolve_novelties

__all__ = [
    "FLOOR_Z",
    "INSTALL_HINT",
    "ORIGIN_X",
    "ORIGIN_Y",
    "ROBOSUITE_NOVELTIES",
    "ROBOSUITE_WORLD",
    "DoorSpec",
    "RobosuiteConfig",
    "RobosuiteLayout",
    "check_novelties",
    "sample_robosuite_layout",
    "to_task",
    "to_world",
]

ORIGIN_X = 0.2
"""World x of the task frame's origin: the centre line of the can's target compartment."""
ORIGIN_Y = 0.015
"""World y of the task frame's origin: the gap between robosuite's ``bin1`` and ``bin2``."""
FLOOR_Z = 0.82
"""World z of the top of both bins' floors (task ``z = 0``)."""

ROBOSUITE_WORLD = WorldConfig(
    x_range=(-0.55, 0.55),
    y_range=(-0.2, 0.45),
    z_max=0.45,
    max_step=0.1,
    gripper_radius=0.045,
    gripper_half_height=0.03,
    can_radius=0.025,
    can_height=0.08,
    grasp_height=0.045,
    grasp_tolerance_xy=0.02,
    grasp_tolerance_z=0.02,
    pick_center=(-0.39, 0.0),
    drop_center=(0.39, 0.0),
    bin_half=(0.115, 0.09),
    wall_thickness=0.02,
    wall_height=0.08,
    start_region=(-0.15, -0.1, 0.15, 0.35, 0.15, 0.2),
    max_episode_steps=300,
)
"""The robosuite world's constants as the detector and the controllers read them (task frame).

``pick_bin`` is the quadrant of ``bin1`` mirroring the can's target compartment of ``bin2``
(``drop_bin``, robosuite's own success region for the can): both have interior half sizes
0.115 x 0.09 and walls 0.08 high. ``max_step`` is the OSC controller's ``output_max``: an action
component of 1 puts the controller's goal 0.1 m away. The can is robosuite's ``CanObject``
(radius 0.025, mesh height 0.0814; ``can_height`` 0.08 absorbs the
0.3 mm a resting can sinks into a floor, so a can on a floor counts as standing on it)."""


@dataclass(frozen=True, slots=True)
class RobosuiteConfig:
    """Options of the robosuite world."""

    max_episode_steps: int = 300
    """Horizon of gymnasium's ``TimeLimit`` (robosuite runs with ``ignore_done=True``)."""
    control_freq: int = 20
    """Policy steps per simulated second."""
    sim_timestep: float = 0.005
    """MuJoCo's timestep (robosuite's ``macros.SIMULATION_TIMESTEP``, default 0.002 there): 10
    substeps per action instead of 25, about 2.2 times the steps/s, the same executor success
    rates (``docs/worlds.md``)."""
    osc_output_max: float = 0.1
    """Largest goal offset (m) of the ``OSC_POSITION`` controller per unit action (robosuite's
    default is 0.05, which caps the arm at about 0.012 m per step)."""
    osc_kp: float = 150.0
    """Stiffness of the ``OSC_POSITION`` controller."""
    joint_noise: float = 0.02
    """Standard deviation (rad) of the arm's start joint angles around robosuite's home pose."""
    render_size: tuple[int, int] = (480, 640)
    """``(height, width)`` of frames from ``render()``."""

    def __post_init__(self) -> None:
        """Reject impossible values.

        :raises InputError: a non-positive horizon, frequency, timestep or gain, or a timestep
            that does not divide the control period.
        """
        if self.max_episode_steps < 1 or self.control_freq < 1:
            raise InputError("max_episode_steps and control_freq must be at least 1")
        if self.sim_timestep <= 0.0 or self.osc_output_max <= 0.0 or self.osc_kp <= 0.0:
            raise InputError("sim_timestep, osc_output_max and osc_kp must be positive")
        substeps = 1.0 / (self.control_freq * self.sim_timestep)
        if abs(substeps - round(substeps)) > 1e-6:
            raise InputError(
                f"sim_timestep {self.sim_timestep} does not divide the control period "
                f"1/{self.control_freq} s"
            )


@dataclass(frozen=True, slots=True)
class DoorSpec:
    """A door leaf in a doorway of a wall across the task's x axis (task frame, metres).

    The leaf hangs on a vertical hinge at ``(x, hinge_y)`` and, closed, spans
    ``[hinge_y, hinge_y + width]`` along ``y``; it opens towards the drop bin (``+x``).
    """

    x: float
    hinge_y: float
    width: float
    height: float
    wall_y: tuple[float, float] = (-0.45, 0.45)
    """The wall's extent along ``y`` (the doorway is cut out of it)."""


@dataclass(slots=True)
class RobosuiteLayout:
    """What one episode of the robosuite world looks like (task frame)."""

    can: tuple[float, float]
    """Start ``(x, y)`` of the can, standing on the pick bin's floor."""
    drop_floor: float = 0.0
    """Height of the drop bin's floor (``elevated`` raises robosuite's ``bin2``)."""
    hole: tuple[float, float, float] | None = None
    """Centre ``(x, y)`` and half side of the square hole in a plate over the drop bin."""
    pole: tuple[float, float, float] | None = None
    """Centre ``(x, y)`` and radius of a fixed pole."""
    door: DoorSpec | None = None
    """A wall with a hinged door between the bins."""
    lock_zone: Zone | None = None
    """Entering it with the gripper unlocks the door."""
    switch_zone: Zone | None = None
    """Entering it with the gripper turns the light on."""
    light_on: bool = True
    """Whether the light starts on."""
    extra: dict[str, float] = field(default_factory=dict)
    """Free parameters of user novelties."""


HOLE_HALF = 0.04
"""Half side of the plate's hole: 0.015 of play around the can (radius 0.025)."""
POLE_RADIUS = 0.03
"""Radius of the ``obstacle`` pole."""
POLE_HEIGHT = 0.6
"""Height of the pole above the bins' floors."""
ELEVATION = 0.2
"""How much ``elevated`` raises the drop bin."""
WALL_HEIGHT = 0.24
"""Height of the ``locked`` wall and door above the bins' floors."""
PLATE_THICKNESS = 0.01
"""Thickness of the ``hole`` plate, which lies on the drop bin's rim."""


def to_world(p: Sequence[float] | np.ndarray) -> np.ndarray:
    """Return the world coordinates of the task-frame point ``p``."""
    return np.array([ORIGIN_X - p[1], ORIGIN_Y + p[0], FLOOR_Z + p[2]])


def to_task(p: Sequence[float] | np.ndarray) -> np.ndarray:
    """Return the task-frame coordinates of the world point ``p``."""
    return np.array([p[1] - ORIGIN_Y, ORIGIN_X - p[0], p[2] - FLOOR_Z])


def _sample_can(rng: np.random.Generator) -> tuple[float, float]:
    cx, cy = ROBOSUITE_WORLD.pick_center
    return (cx + float(rng.uniform(-0.05, 0.05)), cy + float(rng.uniform(-0.035, 0.035)))


def _hole(layout: RobosuiteLayout, rng: np.random.Generator) -> None:
    # the hole's centre lies 0.07-0.075 from the compartment's centre along -x: a can released
    # within 0.006 of the compartment's centre lies (all but a millimetre) on the plate, so it
    # cannot tip into the hole; the hole still fits inside the compartment. Only the -x side:
    # the far (+x) side of the compartment is beyond the Panda's reach at drop height
    cx, cy = ROBOSUITE_WORLD.drop_center
    dx = -float(rng.uniform(0.07, 0.075))
    dy = float(rng.uniform(-0.04, 0.04))
    layout.hole = (cx + dx, cy + dy, HOLE_HALF)


def _elevated(layout: RobosuiteLayout, rng: np.random.Generator) -> None:
    layout.drop_floor = ELEVATION


def _obstacle(layout: RobosuiteLayout, rng: np.random.Generator) -> None:
    ax, ay = layout.can
    bx, by = ROBOSUITE_WORLD.drop_center
    t = (0.0 - ax) / (bx - ax)
    layout.pole = (0.0, ay + t * (by - ay), POLE_RADIUS)


def _zone(rng: np.random.Generator, other: Zone | None) -> Zone:
    """Sample a trigger zone over the far robot-side corner of the pick bin.

    The corner lies off every path the base executors take (start pose -> can -> drop bin), so
    a base plan never triggers a zone by chance. A second zone goes 0.15-0.2 higher.
    """
    z0 = 0.12 if other is None else other.z + 0.15
    return Zone(
        float(rng.uniform(-0.5, -0.45)),
        float(rng.uniform(0.17, 0.24)),
        float(rng.uniform(z0, z0 + 0.05)),
        0.03,
    )


def _locked(layout: RobosuiteLayout, rng: np.random.Generator) -> None:
    width = 0.22  # robosuite_mjcf.DOOR_WIDTH: the leaf is compiled at this width
    hinge = -0.5 * width + float(rng.uniform(-0.03, 0.03))
    layout.door = DoorSpec(0.0, hinge, width, WALL_HEIGHT)
    layout.lock_zone = _zone(rng, layout.switch_zone)


def _lightoff(layout: RobosuiteLayout, rng: np.random.Generator) -> None:
    layout.light_on = False
    layout.switch_zone = _zone(rng, layout.lock_zone)


ROBOSUITE_NOVELTIES = {
    "hole": _hole,
    "elevated": _elevated,
    "obstacle": _obstacle,
    "locked": _locked,
    "lightoff": _lightoff,
}
"""How each registered novelty edits a robosuite layout (``name -> apply(layout, rng)``)."""


def check_novelties(spec: str | Novelty | Sequence[str | Novelty]) -> tuple[str, ...]:
    """Return the novelty names of ``spec``, each of which has a robosuite version.

    :raises InputError: an unknown novelty, or one without a robosuite version.
    """
    names = tuple(n.name for n in resolve_novelties(spec))
    missing = [n for n in names if n not in ROBOSUITE_NOVELTIES]
    if missing:
        known = ", ".join(sorted(ROBOSUITE_NOVELTIES))
        raise InputError(f"novelty {missing[0]!r} has no robosuite version; it has: {known}")
    return names


def sample_robosuite_layout(names: Sequence[str], rng: np.random.Generator) -> RobosuiteLayout:
    """Sample an episode: the can's start, then each novelty's parameters, in order."""
    layout = RobosuiteLayout(can=_sample_can(rng))
    for name in names:
        ROBOSUITE_NOVELTIES[name](layout, rng)
    return layout


INSTALL_HINT = (
    'pip install "cdi[robosuite]" && pip install --no-deps "robosuite==1.5.2" (robosuite\'s own '
    "dependency mink pins numpy<2; its real runtime dependencies are in the extra)"
)
"""How to install what the robosuite world needs."""
