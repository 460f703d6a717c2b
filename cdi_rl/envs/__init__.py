"""Worlds for open-world adaptation: the tabletop pick-and-place world, the rooms world, novelties.

Numpy and Gymnasium only. The pieces: :class:`TabletopEnv` (the world), :mod:`.novelties`
(named world changes and their registry), :class:`Detector` (observation -> symbolic state),
:mod:`.executors` (``<I, pi, beta>`` for the base operators), :mod:`.oracles` (plans that solve
each novelty) and :class:`TransitionRecorder` (symbolic transitions as JSON lines).
:mod:`.rooms` is a second world (a robot carrying a parcel through doorways) behind the
:class:`~cdi_rl.envs.world.World` protocol.
"""

from cdi_rl.envs.controllers import ControllerConfig, Controllers
from cdi_rl.envs.detector import Detector, DetectorConfig
from cdi_rl.envs.executors import (
    ExecutionResult,
    Executor,
    PlanResult,
    base_executors,
    execute,
    run_plan,
)
from cdi_rl.envs.layout import WorldConfig
from cdi_rl.envs.novelties import (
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
from cdi_rl.envs.observation import OBS_DIM, field_slice
from cdi_rl.envs.operators import BASE_OPERATORS, BASE_PLAN, Condition, GroundOperator, condition
from cdi_rl.envs.oracles import base_plan, oracle_plan, register_oracle
from cdi_rl.envs.recording import TransitionRecorder
from cdi_rl.envs.registry import GYM_ID, make_tabletop, make_world, register_world, world_names
from cdi_rl.envs.robosuite_world import ROBOSUITE_GYM_ID, make_robosuite  # no robosuite import
from cdi_rl.envs.rooms import ROOMS_GYM_ID, RoomsWorld, make_rooms  # registers world "rooms"
from cdi_rl.envs.tabletop import TabletopEnv, WorldSnapshot

__all__ = [
    "BASE_OPERATORS",
    "BASE_PLAN",
    "GYM_ID",
    "OBS_DIM",
    "ROBOSUITE_GYM_ID",
    "ROOMS_GYM_ID",
    "Condition",
    "ControllerConfig",
    "Controllers",
    "Detector",
    "DetectorConfig",
    "Elevated",
    "ExecutionResult",
    "Executor",
    "GroundOperator",
    "Hole",
    "LightOff",
    "Locked",
    "Novelty",
    "Obstacle",
    "PlanResult",
    "RoomsWorld",
    "TabletopEnv",
    "TransitionRecorder",
    "WorldConfig",
    "WorldSnapshot",
    "base_executors",
    "base_plan",
    "condition",
    "execute",
    "field_slice",
    "get_novelty",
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
