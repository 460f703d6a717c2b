"""World registry: make a world by name, with a novelty, wrapped with its time limit.

``tabletop`` (the built-in world) is always there; other worlds (robosuite) register themselves.
The tabletop world is also a Gymnasium id, ``cdi/Tabletop-v0``.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import gymnasium as gym
from gymnasium.wrappers import TimeLimit

from cdi_plan.exceptions import InputError
from cdi_rl.envs.layout import WorldConfig
from cdi_rl.envs.novelties import Novelty
from cdi_rl.envs.tabletop import TabletopEnv

__all__ = ["GYM_ID", "make_tabletop", "make_world", "register_world", "world_names"]

GYM_ID = "cdi/Tabletop-v0"
"""The Gymnasium id of the tabletop world (``gym.make(GYM_ID, novelty="locked")``)."""

NoveltySpec = str | Novelty | Sequence[str | Novelty]
WorldFactory = Callable[..., gym.Env[Any, Any]]
"""Build a world: ``factory(novelty=..., **options)``."""


def make_tabletop(
    novelty: NoveltySpec = "base",
    config: WorldConfig | None = None,
    max_episode_steps: int | None = None,
) -> gym.Env[Any, Any]:
    """Return the tabletop world with ``novelty``, truncated after ``max_episode_steps``.

    :param max_episode_steps: the horizon; ``None`` takes the config's.
    :raises InputError: an unknown novelty, or a horizon below 1.
    """
    env = TabletopEnv(novelty, config)
    horizon = env.config.max_episode_steps if max_episode_steps is None else max_episode_steps
    if horizon < 1:
        raise InputError(f"max_episode_steps must be at least 1, got {horizon}")
    return TimeLimit(env, max_episode_steps=horizon)


_WORLDS: dict[str, WorldFactory] = {"tabletop": make_tabletop}


def register_world(name: str, factory: WorldFactory, *, replace: bool = False) -> None:
    """Register a world factory under ``name``.

    :raises InputError: the name is taken and ``replace`` is false.
    """
    if name in _WORLDS and not replace:
        raise InputError(f"a world named {name!r} is already registered")
    _WORLDS[name] = factory


def world_names() -> tuple[str, ...]:
    """Return the registered world names, sorted."""
    return tuple(sorted(_WORLDS))


def make_world(name: str = "tabletop", novelty: NoveltySpec = "base", **options: Any) -> Any:
    """Build world ``name`` with ``novelty``; ``options`` go to its factory.

    :raises InputError: an unknown world or novelty (the message lists the valid names).
    """
    factory = _WORLDS.get(name)
    if factory is None:
        raise InputError(f"unknown world {name!r}; valid names: {', '.join(world_names())}")
    return factory(novelty=novelty, **options)


if GYM_ID not in gym.registry:
    gym.register(
        GYM_ID,
        entry_point="cdi_rl.envs.tabletop:TabletopEnv",
        max_episode_steps=WorldConfig().max_episode_steps,
    )
