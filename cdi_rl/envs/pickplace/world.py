"""The pick-and-place task as a :class:`~cdi_rl.envs.world.World`, for either simulator.

The tabletop world and the robosuite world share one task: the same observation layout
(:mod:`.observation`), detector, known domain (``domains/pickplace.pddl``), base operators and
scripted controllers. :class:`PickPlaceWorld` joins them to one simulator's environments.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from functools import cached_property
from pathlib import Path

import gymnasium as gym
import numpy as np

from cdi_plan.domain import Domain
from cdi_plan.io.pddl_read import read_domain, read_problem
from cdi_plan.model import Atom
from cdi_plan.problem import Problem
from cdi_rl.envs.executors import Executor
from cdi_rl.envs.pickplace.controllers import Controllers
from cdi_rl.envs.pickplace.detector import Detector, DetectorConfig
from cdi_rl.envs.pickplace.executors import base_executors
from cdi_rl.envs.pickplace.layout import WorldConfig
from cdi_rl.envs.pickplace.operators import OBJECT_TYPES
from cdi_rl.envs.pickplace.pokes import poke_policies
from cdi_rl.envs.world import Frame, Poke

__all__ = ["DOMAIN_FILE", "FRAMES", "PROBLEM_FILE", "PickPlaceWorld"]

_ROOT = Path(__file__).resolve().parents[3]
DOMAIN_FILE = _ROOT / "domains" / "pickplace.pddl"
"""The known domain of the pick-and-place worlds."""
PROBLEM_FILE = _ROOT / "problems" / "pickplace.pddl"
"""The task as stated: its initial state is what the agent believes when perception shows no
plan (e.g. in the dark)."""

FRAMES: tuple[Frame, ...] = (
    Frame("gripper", (0, 1, 2), frozenset({"gripper"})),
    Frame("can", (4, 5, 6), frozenset({"can"})),
    Frame("can-gripper", (8, 9, 10), frozenset({"can", "gripper"})),
)
"""The waypoint frames of the observation layout (``docs/worlds.md``): the gripper's position,
the can's, and the can minus the gripper."""


class PickPlaceWorld:
    """The pick-and-place task in one simulator.

    :param name: the simulator's registry name (``tabletop``, ``robosuite``).
    :param novelty: the novelty its environments have.
    :param make: builds the simulator's environment for a novelty (unwrapped, no time limit).
    :param world_config: the constants the detector and the controllers read.
    :param controllers: the simulator's scripted controllers.
    """

    def __init__(
        self,
        name: str,
        novelty: str,
        make: Callable[[str], gym.Env[np.ndarray, np.ndarray]],
        *,
        world_config: WorldConfig | None = None,
        controllers: Controllers | None = None,
    ) -> None:
        self._name, self._novelty, self._make = name, novelty, make
        self.world_config = world_config if world_config is not None else WorldConfig()
        self.controllers = controllers if controllers is not None else Controllers()
        self._executors = base_executors(self.controllers)

    @property
    def name(self) -> str:
        """Return the simulator's registry name."""
        return self._name

    @property
    def novelty(self) -> str:
        """Return the novelty of the world's environments."""
        return self._novelty

    @cached_property
    def known_domain(self) -> Domain:
        """Return ``domains/pickplace.pddl``."""
        return read_domain(DOMAIN_FILE)

    @cached_property
    def task(self) -> Problem:
        """Return ``problems/pickplace.pddl``: the can in the drop bin."""
        return read_problem(PROBLEM_FILE, self.known_domain)

    @property
    def object_types(self) -> Mapping[str, str]:
        """Return the type of every object the detector names."""
        return OBJECT_TYPES

    @property
    def frames(self) -> Sequence[Frame]:
        """Return the gripper's, the can's and the can-minus-gripper frames."""
        return FRAMES

    def make_env(self, novelty: str | None = None) -> gym.Env[np.ndarray, np.ndarray]:
        """Return a fresh environment with ``novelty`` (default: the world's own)."""
        return self._make(self._novelty if novelty is None else novelty)

    def detector(self, *, fluents: bool = False) -> Detector:
        """Return the pick-and-place detector (with its numeric fluents when ``fluents``)."""
        return Detector(world=self.world_config, config=DetectorConfig(fluents=fluents))

    def executor(self, action: Atom) -> Executor | None:
        """Return the scripted executor of a base operator (one serves every grounding)."""
        return self._executors.get(action.name)

    def pokes(self, obs: np.ndarray) -> Sequence[Poke]:
        """Return a poke per perceived landmark, approach and gripper toggle."""
        return poke_policies(obs, self.controllers)
