"""The robosuite world: the pick-and-place task on robosuite's PickPlaceCan (Panda, OSC).

:func:`make_robosuite` builds it with a novelty and a time limit; it is registered as the world
``robosuite`` and as the Gymnasium id ``ROBOSUITE_GYM_ID``. Importing this package does not
import robosuite or MuJoCo: :mod:`.env` (the only module that does) is loaded when an
environment is made.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import gymnasium as gym
from gymnasium.wrappers import TimeLimit

from cdi_plan.exceptions import InputError
from cdi_rl.envs.pickplace.novelties import Novelty
from cdi_rl.envs.pickplace.world import PickPlaceWorld
from cdi_rl.envs.registry import register_gym_id, register_world
from cdi_rl.envs.robosuite.controllers import RobosuiteControllers
from cdi_rl.envs.robosuite.layout import (
    INSTALL_HINT,
    ROBOSUITE_WORLD,
    RobosuiteConfig,
    check_novelties,
)

if TYPE_CHECKING:
    from cdi_rl.envs.robosuite.env import RobosuitePickPlaceEnv

__all__ = ["ROBOSUITE_GYM_ID", "make_robosuite", "robosuite_world"]

ROBOSUITE_GYM_ID = "cdi/RobosuitePickPlaceCan-v0"
"""The Gymnasium id of the robosuite world (``gym.make(ROBOSUITE_GYM_ID, novelty="hole")``)."""


def _env(
    novelty: str | Novelty | Sequence[str | Novelty],
    config: RobosuiteConfig,
    render_mode: str | None = None,
) -> RobosuitePickPlaceEnv:
    try:
        from cdi_rl.envs.robosuite.env import RobosuitePickPlaceEnv
    except ImportError as e:
        raise ImportError(f"the robosuite world needs robosuite and MuJoCo: {INSTALL_HINT}") from e
    return RobosuitePickPlaceEnv(novelty, config, render_mode)


def make_robosuite(
    novelty: str | Novelty | Sequence[str | Novelty] = "base",
    config: RobosuiteConfig | None = None,
    max_episode_steps: int | None = None,
    render_mode: str | None = None,
) -> gym.Env[Any, Any]:
    """Return the robosuite world with ``novelty``, truncated after ``max_episode_steps``.

    :param max_episode_steps: the horizon; ``None`` takes the config's.
    :raises InputError: an unknown novelty (or one without a robosuite version), or a horizon
        below 1.
    :raises ImportError: robosuite or MuJoCo is missing (the message says what to install).
    """
    check_novelties(novelty)
    cfg = config if config is not None else RobosuiteConfig()
    horizon = cfg.max_episode_steps if max_episode_steps is None else max_episode_steps
    if horizon < 1:
        raise InputError(f"max_episode_steps must be at least 1, got {horizon}")
    return TimeLimit(_env(novelty, cfg, render_mode), max_episode_steps=horizon)


def robosuite_world(novelty: str = "base") -> PickPlaceWorld:
    """Return the robosuite world under ``novelty`` as the hybrid agent sees it."""
    check_novelties(novelty)
    return PickPlaceWorld(
        "robosuite",
        novelty,
        lambda n: _env(n, RobosuiteConfig()),
        world_config=ROBOSUITE_WORLD,
        controllers=RobosuiteControllers(),
    )


register_world("robosuite", make_robosuite, world=robosuite_world, replace=True)
register_gym_id(
    ROBOSUITE_GYM_ID,
    "cdi_rl.envs.robosuite.env:RobosuitePickPlaceEnv",
    RobosuiteConfig().max_episode_steps,
)
