"""Worlds for open-world adaptation: the seam, the registry and the built-in worlds.

Numpy and Gymnasium only. The pieces:

- :mod:`.world`: the :class:`World` protocol, all that Algorithms 1 and 2 know of a world;
- :mod:`.registry`: worlds by name (:func:`make_world` for an environment, :func:`load_world`
  for a :class:`World`);
- :mod:`.executors`: executors ``<I, pi, beta>`` and running them; :mod:`.recording`: symbolic
  transitions as JSON lines;
- :mod:`.pickplace`: the pick-and-place task shared by the two built-in simulators
  (observation layout, detector, base operators, controllers, novelties, oracles);
- :mod:`.tabletop` (the fast numpy world) and :mod:`.robosuite` (robosuite's PickPlaceCan;
  robosuite is imported only when one is made);
- :mod:`.rooms`: a second task, a disc robot carrying a parcel through doorways, with its own
  domain, executors and novelties.
"""

from cdi_rl.envs.executors import (
    ExecutionResult,
    Executor,
    GroundOperator,
    PlanRun,
    SnapshotEnv,
    condition,
    execute,
    run_plan,
)
from cdi_rl.envs.pickplace.controllers import ControllerConfig, Controllers
from cdi_rl.envs.pickplace.detector import Detector, DetectorConfig
from cdi_rl.envs.pickplace.executors import base_executors
from cdi_rl.envs.pickplace.layout import WorldConfig
from cdi_rl.envs.pickplace.novelties import (
    Elevated,
    Hole,
    LightOff,
    Locked,
    Novelty,
    Obstacle,
    get_novelty,
    novelty_names,
    register_novelty,
)
from cdi_rl.envs.pickplace.observation import OBS_DIM, field_slice
from cdi_rl.envs.pickplace.operators import (
    BASE_OPERATORS,
    BASE_PLAN,
    OBJECT_TYPES,
    TASK_GOAL,
)
from cdi_rl.envs.pickplace.oracles import base_plan, oracle_plan, register_oracle
from cdi_rl.envs.pickplace.world import PickPlaceWorld
from cdi_rl.envs.recording import TransitionRecorder
from cdi_rl.envs.registry import load_world, make_world, register_world, world_names
from cdi_rl.envs.robosuite import ROBOSUITE_GYM_ID, make_robosuite
from cdi_rl.envs.rooms import ROOMS_GYM_ID, RoomsWorld, make_rooms
from cdi_rl.envs.tabletop import GYM_ID, TabletopEnv, WorldSnapshot, make_tabletop
from cdi_rl.envs.world import Frame, Poke, World

__all__ = [
    "BASE_OPERATORS",
    "BASE_PLAN",
    "GYM_ID",
    "OBJECT_TYPES",
    "OBS_DIM",
    "ROBOSUITE_GYM_ID",
    "ROOMS_GYM_ID",
    "TASK_GOAL",
    "ControllerConfig",
    "Controllers",
    "Detector",
    "DetectorConfig",
    "Elevated",
    "ExecutionResult",
    "Executor",
    "Frame",
    "GroundOperator",
    "Hole",
    "LightOff",
    "Locked",
    "Novelty",
    "Obstacle",
    "PickPlaceWorld",
    "PlanRun",
    "Poke",
    "RoomsWorld",
    "SnapshotEnv",
    "TabletopEnv",
    "TransitionRecorder",
    "World",
    "WorldConfig",
    "WorldSnapshot",
    "base_executors",
    "base_plan",
    "condition",
    "execute",
    "field_slice",
    "get_novelty",
    "load_world",
    "make_robosuite",
    "make_rooms",
    "make_tabletop",
    "make_world",
    "novelty_names",
    "oracle_plan",
    "register_novelty",
    "register_oracle",
    "register_world",
    "run_plan",
    "world_names",
]
