"""The planner seam: what the hybrid agent and CDI call to plan.

Any callable ``planner(domain, problem) -> PlanResult`` is a :class:`PlanFunction`: the bound
method :meth:`cdi_plan.planning.planner.Planner.plan` (ENHSP through unified-planning), a cache in
front of it, a fallback chain (:func:`with_fallback`), or a test double.
"""

from __future__ import annotations

from typing import Protocol

from cdi_plan.domain import Domain
from cdi_plan.planning.result import PlanResult, PlanStatus
from cdi_plan.problem import Problem

__all__ = ["PlanFunction", "with_fallback"]


class PlanFunction(Protocol):
    """Plan ``problem`` in ``domain``."""

    def __call__(self, domain: Domain, problem: Problem) -> PlanResult:
        """Return the plan found, or why there is none."""
        ...


def with_fallback(first: PlanFunction, fallback: PlanFunction) -> PlanFunction:
    """Return a planner that asks ``fallback`` when ``first`` times out."""

    def plan(domain: Domain, problem: Problem) -> PlanResult:
        result = first(domain, problem)
        if result.status is PlanStatus.TIMEOUT:
            return fallback(domain, problem)
        return result

    return plan
