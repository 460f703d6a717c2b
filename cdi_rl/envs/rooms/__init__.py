"""The rooms world: a disc robot carries a parcel through doorways; a second world for CDI.

Numpy, Gymnasium and :mod:`cdi_plan` only. The pieces: :class:`RoomsEnv` (the world),
:mod:`.novelties` (``locked``, ``keyed``, ``dark`` and their registry), :class:`RoomsDetector`
(observation -> symbolic state over ``domains/delivery.pddl``), :mod:`.executors` (one
``<I, pi, beta>`` per grounded action), :mod:`.oracles` (plans that solve each novelty),
:mod:`.pokes` (landmark visits from a failure state) and :class:`RoomsWorld` (all of it behind
the :class:`~cdi_rl.envs.world.World` protocol). Importing it registers the world as
``rooms`` (:func:`cdi_rl.envs.make_world`) and as the Gymnasium id ``cdi/Rooms-v0``.
"""

from cdi_rl.envs.registry import register_gym_id, register_world
from cdi_rl.envs.rooms.config import DOORS, ITEMS, PADS, ROBOT, ROOMS, RoomsConfig
from cdi_rl.envs.rooms.controllers import RoomsControllers
from cdi_rl.envs.rooms.detector import RoomsDetector
from cdi_rl.envs.rooms.env import RoomsEnv
from cdi_rl.envs.rooms.executors import BASE_PLAN, GOAL, ground_operator, rooms_executors, solved
from cdi_rl.envs.rooms.layout import Door, Item, Pad, RoomsLayout, RoomsSnapshot
from cdi_rl.envs.rooms.novelties import NOVELTIES, Dark, Keyed, Locked, RoomsNovelty
from cdi_rl.envs.rooms.observation import OBS_DIM, field_slice
from cdi_rl.envs.rooms.oracles import oracle_plan, register_oracle
from cdi_rl.envs.rooms.pokes import RoomsPoke
from cdi_rl.envs.rooms.world import OBJECT_TYPES, RoomsWorld, make_rooms

__all__ = [
    "BASE_PLAN",
    "DOORS",
    "GOAL",
    "ITEMS",
    "NOVELTIES",
    "OBJECT_TYPES",
    "OBS_DIM",
    "PADS",
    "ROBOT",
    "ROOMS",
    "ROOMS_GYM_ID",
    "Dark",
    "Door",
    "Item",
    "Keyed",
    "Locked",
    "Pad",
    "RoomsConfig",
    "RoomsControllers",
    "RoomsDetector",
    "RoomsEnv",
    "RoomsLayout",
    "RoomsNovelty",
    "RoomsPoke",
    "RoomsSnapshot",
    "RoomsWorld",
    "field_slice",
    "ground_operator",
    "make_rooms",
    "oracle_plan",
    "register_oracle",
    "rooms_executors",
    "solved",
]

ROOMS_GYM_ID = "cdi/Rooms-v0"
"""The Gymnasium id of the rooms world (``gym.make(ROOMS_GYM_ID, novelty="locked")``)."""

register_world("rooms", make_rooms, world=RoomsWorld, replace=True)
register_gym_id(ROOMS_GYM_ID, "cdi_rl.envs.rooms.env:RoomsEnv", RoomsConfig().max_episode_steps)
