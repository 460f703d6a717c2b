"""The tabletop world: a fast numpy simulation of the pick-and-place task and its novelties.

:func:`make_tabletop` builds it with a novelty and a time limit; it is registered as the world
``tabletop`` (:func:`cdi_rl.envs.registry.make_world`) and as the Gymnasium id ``GYM_ID``.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import gymnasium as gym
from gymnasium.wrappers import TimeLimit

from cdi_plan.exceptions import InputError
from cdi_rl.envs.pickplace.layout import WorldConfig
from cdi_rl.envs.pickplace.novelties import Novelty
from cdi_rl.envs.pickplace.world import PickPlaceWorld
from cdi_rl.envs.registry import register_gym_id, register_world
from cdi_rl.envs.tabletop.env import TabletopEnv, WorldSnapshot

__all__ = ["GYM_ID", "TabletopEnv", "WorldSnapshot", "make_tabletop", "tabletop_world"]

GYM_ID = "cdi/Tabletop-v0"
"""The Gymnasium id of the tabletop world (``gym.make(GYM_ID, novelty="locked")``)."""

NoveltySpec = str | Novelty | Sequence[str | Novelty]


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


def tabletop_world(novelty: str = "base") -> PickPlaceWorld:
    """Return the tabletop world under ``novelty`` as the hybrid agent sees it."""
    TabletopEnv(novelty)  # an unknown novelty fails here, with the valid names
    return PickPlaceWorld("tabletop", novelty, TabletopEnv)


register_world("tabletop", make_tabletop, world=tabletop_world, replace=True)
register_gym_id(GYM_ID, "cdi_rl.envs.tabletop.env:TabletopEnv", WorldConfig().max_episode_steps)
