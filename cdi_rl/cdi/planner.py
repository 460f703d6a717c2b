"""The planner of the hybrid agent and of CDI, from ``[cdi] planner``, ``planner_fallback``."""

from __future__ import annotations

from cdi_plan.planning.protocol import PlanFunction, with_fallback
from cdi_rl.configs import CDIConfig

__all__ = ["default_planner"]


def default_planner(config: CDIConfig) -> PlanFunction:
    """Return a cached ENHSP planner (with its fallback engine on a timeout, when set)."""
    from cdi_plan.planning.cache import PlanCache
    from cdi_plan.planning.planner import Planner, PlannerConfig

    cache = PlanCache()
    planner = Planner(PlannerConfig(config.planner, config.planner_timeout), cache=cache)
    if not config.planner_fallback or config.planner_fallback == config.planner:
        return planner.plan
    fallback = Planner(PlannerConfig(config.planner_fallback, config.planner_timeout), cache=cache)
    return with_fallback(planner.plan, fallback.plan)
