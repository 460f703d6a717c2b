"""World registry: make a world, or its environment, by name.

Each world registers an environment factory (``factory(novelty=..., **options)`` returning the
environment wrapped with its time limit) and, for Algorithms 1 and 2, a :class:`World` factory
(``world(novelty)``). The built-in worlds (``tabletop``, ``robosuite``) register themselves when
:mod:`cdi_rl.envs` is imported; a user's world registers the same way (``docs/byo-world.md``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import gymnasium as gym

from cdi_plan.exceptions import InputError
from cdi_rl.envs.world import World

__all__ = [
    "WorldFactory",
    "load_world",
    "make_world",
    "register_gym_id",
    "register_world",
    "world_names",
]

WorldFactory = Callable[..., gym.Env[Any, Any]]
"""Build a world's environment: ``factory(novelty=..., **options)``."""


@dataclass(frozen=True, slots=True)
class _Entry:
    env: WorldFactory
    world: Callable[[str], World] | None


_WORLDS: dict[str, _Entry] = {}


def register_world(
    name: str,
    factory: WorldFactory,
    *,
    world: Callable[[str], World] | None = None,
    replace: bool = False,
) -> None:
    """Register a world under ``name``.

    :param factory: builds its environment (``factory(novelty=..., **options)``).
    :param world: builds its :class:`~cdi_rl.envs.world.World` for a novelty (what
        ``cdi-adapt --world name`` needs); ``None`` for a world that only makes environments.
    :raises InputError: the name is taken and ``replace`` is false.
    """
    if name in _WORLDS and not replace:
        raise InputError(f"a world named {name!r} is already registered")
    _WORLDS[name] = _Entry(factory, world)


def world_names() -> tuple[str, ...]:
    """Return the registered world names, sorted."""
    return tuple(sorted(_WORLDS))


def _entry(name: str) -> _Entry:
    entry = _WORLDS.get(name)
    if entry is None:
        raise InputError(f"unknown world {name!r}; valid names: {', '.join(world_names())}")
    return entry


def make_world(name: str = "tabletop", novelty: Any = "base", **options: Any) -> Any:
    """Build world ``name``'s environment with ``novelty``; ``options`` go to its factory.

    :raises InputError: an unknown world or novelty (the message lists the valid names).
    """
    return _entry(name).env(novelty=novelty, **options)


def load_world(name: str = "tabletop", novelty: str = "base") -> World:
    """Return world ``name`` under ``novelty`` as the hybrid agent and CDI see it.

    :raises InputError: an unknown world or novelty, or a world registered without a
        :class:`~cdi_rl.envs.world.World`.
    """
    entry = _entry(name)
    if entry.world is None:
        raise InputError(f"world {name!r} has no World to adapt in (register it with world=...)")
    return entry.world(novelty)


def register_gym_id(gym_id: str, entry_point: str, max_episode_steps: int) -> None:
    """Register a world's environment as a Gymnasium id (once: a second call does nothing).

    :param entry_point: ``"package.module:EnvClass"``.
    :param max_episode_steps: the horizon ``gym.make`` wraps it in.
    """
    if gym_id not in gym.registry:
        gym.register(gym_id, entry_point=entry_point, max_episode_steps=max_episode_steps)
