"""The rooms world behind the :class:`~cdi_rl.envs.world.World` seam, and its Gymnasium factory.

:class:`RoomsWorld` is what Algorithms 1 and 2 see: the known domain and the task read from
``domains/delivery.pddl`` and ``problems/delivery.pddl``, fresh environments, the detector, the
scripted executors, the waypoint frames and the landmark pokes. :func:`make_rooms` is the
factory registered as world ``rooms`` (a time-limited Gymnasium env).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from functools import cache
from pathlib import Path
from types import MappingProxyType
from typing import TYPE_CHECKING, Any

import gymnasium as gym
import numpy as np
from gymnasium.wrappers import TimeLimit

from cdi_plan.domain import Domain
from cdi_plan.exceptions import InputError
from cdi_plan.model import Atom
from cdi_plan.problem import Problem
from cdi_rl.envs.executors import Executor, PlanRun
from cdi_rl.envs.rooms.config import RoomsConfig
from cdi_rl.envs.rooms.controllers import RoomsControllers
from cdi_rl.envs.rooms.detector import RoomsDetector
from cdi_rl.envs.rooms.env import RoomsEnv
from cdi_rl.envs.rooms.executors import BASE_PLAN, plan_executors, rooms_executors, solved
from cdi_rl.envs.rooms.novelties import NoveltySpec, resolve
from cdi_rl.envs.rooms.observation import field_slice
from cdi_rl.envs.rooms.oracles import oracle_plan
from cdi_rl.envs.rooms.pokes import RoomsPoke, pokes
from cdi_rl.envs.world import Frame, World

__all__ = ["DOMAIN_PATH", "OBJECT_TYPES", "PROBLEM_PATH", "RoomsWorld", "make_rooms"]

_REPO = Path(__file__).resolve().parents[3]
DOMAIN_PATH = _REPO / "domains" / "delivery.pddl"
"""The known domain of the rooms world."""
PROBLEM_PATH = _REPO / "problems" / "delivery.pddl"
"""The task as stated: the parcel into ``east``, from the state the detector shows at seed 0."""

OBJECT_TYPES: Mapping[str, str] = MappingProxyType(
    {
        "robot": "agent",
        "parcel": "item",
        "key": "item",
        "west": "room",
        "mid": "room",
        "east": "room",
        "d1": "doorway",
        "d2": "doorway",
        "button": "pad",
        "switch": "pad",
    }
)
"""The PDDL type of every object the rooms detector may report."""


def _columns(name: str) -> tuple[int, ...]:
    s = field_slice(name)
    return tuple(range(s.start, s.stop))


FRAMES: tuple[Frame, ...] = (
    Frame("robot", _columns("robot"), frozenset({"robot"})),
    Frame("parcel-robot", _columns("parcel_rel"), frozenset({"parcel", "robot"})),
    Frame("key-robot", _columns("key_rel"), frozenset({"key", "robot"})),
)
"""The robot's position, and each item's offset from it (reaching an item is a point there)."""


@cache
def _domain(path: Path) -> Domain:
    from cdi_plan.io.pddl_read import read_domain  # the PDDL parser (lark) on first use only

    return read_domain(path)


@cache
def _problem(path: Path, domain_path: Path) -> Problem:
    from cdi_plan.io.pddl_read import read_problem

    return read_problem(path, _domain(domain_path))


class RoomsWorld:
    """The rooms world with a novelty, as Algorithms 1 and 2 see it (a ``World``).

    Cheap to build: the PDDL files are read once per process, on first use.

    :param novelty: ``"base"``, a registered rooms novelty, ``"a+b"``, or novelty objects.
    :param config: world constants.
    :param controllers: the scripted policies (default: for ``config``).
    :param budget: the step budget of each scripted executor.
    :param domain_path: the known domain (default ``domains/delivery.pddl``).
    :param problem_path: the task (default ``problems/delivery.pddl``).
    :raises InputError: an unknown novelty.
    """

    def __init__(
        self,
        novelty: NoveltySpec = "base",
        config: RoomsConfig | None = None,
        *,
        controllers: RoomsControllers | None = None,
        budget: int = 60,
        domain_path: Path = DOMAIN_PATH,
        problem_path: Path = PROBLEM_PATH,
    ) -> None:
        self._novelties = resolve(novelty)
        self.config = config if config is not None else RoomsConfig()
        self.controllers = controllers or RoomsControllers(self.config)
        self.budget = budget
        self._paths = (Path(domain_path), Path(problem_path))
        self._executors: Mapping[str, Executor] | None = None

    @property
    def name(self) -> str:
        """Return ``rooms``."""
        return "rooms"

    @property
    def novelty(self) -> str:
        """Return the novelty the world was made with (``base`` for none)."""
        return "+".join(n.name for n in self._novelties) or "base"

    @property
    def known_domain(self) -> Domain:
        """Return the known domain ``sigma`` (``domains/delivery.pddl``)."""
        return _domain(self._paths[0])

    @property
    def task(self) -> Problem:
        """Return the task as stated (``problems/delivery.pddl``): the parcel into ``east``."""
        return _problem(self._paths[1], self._paths[0])

    @property
    def object_types(self) -> Mapping[str, str]:
        """Return the type of every object the detector may report."""
        return OBJECT_TYPES

    @property
    def frames(self) -> Sequence[Frame]:
        """Return the waypoint frames: the robot's position, then each item's offset."""
        return FRAMES

    def make_env(self, novelty: NoveltySpec | None = None) -> RoomsEnv:
        """Return a fresh environment (no time limit) with ``novelty`` (``None``: the world's)."""
        return RoomsEnv(self._novelties if novelty is None else novelty, self.config)

    def detector(self, *, fluents: bool = False) -> RoomsDetector:
        """Return the detector; ``fluents`` adds the ``distance`` fluents to the facts."""
        return RoomsDetector(self.config, fluents=fluents)

    def executors(self) -> Mapping[str, Executor]:
        """Return the scripted executors, keyed by grounded action text (``(pick robot key west)``).

        An operator name alone does not pick an executor here: ``move`` through ``d1`` and
        through ``d2`` are two executors with different tests.
        """
        if self._executors is None:
            built = rooms_executors(self.known_domain, self.controllers, self.budget)
            self._executors = MappingProxyType(built)
        return self._executors

    def executor(self, action: Atom) -> Executor:
        """Return the scripted executor of the grounded ``action``.

        :raises InputError: there is none (the message lists the groundings that have one).
        """
        ex = self.executors().get(str(action))
        if ex is None:
            known = ", ".join(sorted(self.executors()))
            raise InputError(f"no scripted executor for {action}; executors exist for: {known}")
        return ex

    def base_plan(self) -> list[Executor]:
        """Return the executors of the base plan (:data:`~.executors.BASE_PLAN`)."""
        return plan_executors(self.executors(), BASE_PLAN)

    def oracle_plan(self, novelty: NoveltySpec | None = None) -> list[Executor]:
        """Return the executors that solve the task under ``novelty`` (``None``: the world's).

        :raises InputError: a novelty without an oracle.
        """
        spec = self._novelties if novelty is None else novelty
        return oracle_plan(spec, self.executors(), self.controllers)

    def solved(self, result: PlanRun) -> bool:
        """Return whether a plan run succeeded step by step and ended in the task's goal."""
        return solved(result, self.task.goal)

    def pokes(self, obs: np.ndarray) -> Sequence[RoomsPoke]:
        """Return the landmark pokes from ``obs`` (pads, items, the doorways of its room)."""
        return pokes(np.asarray(obs), self.config, self.controllers)

    def __repr__(self) -> str:
        return f"RoomsWorld({self.novelty!r})"


def make_rooms(
    novelty: NoveltySpec = "base",
    config: RoomsConfig | None = None,
    max_episode_steps: int | None = None,
    render_mode: str | None = None,
) -> gym.Env[Any, Any]:
    """Return the rooms world with ``novelty``, truncated after ``max_episode_steps``.

    :param max_episode_steps: the horizon; ``None`` takes the config's (200).
    :raises InputError: an unknown novelty, or a horizon below 1.
    """
    env = RoomsEnv(novelty, config, render_mode)
    horizon = env.config.max_episode_steps if max_episode_steps is None else max_episode_steps
    if horizon < 1:
        raise InputError(f"max_episode_steps must be at least 1, got {horizon}")
    return TimeLimit(env, max_episode_steps=horizon)


if TYPE_CHECKING:  # mypy checks the class against the protocol (Poke is not runtime-checkable)
    _WORLD: World = RoomsWorld()
