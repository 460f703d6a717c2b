"""The scripted executors of the pick-and-place domain's four base operators."""

from __future__ import annotations

from cdi_rl.envs.executors import Executor
from cdi_rl.envs.pickplace.controllers import Controllers, Policy
from cdi_rl.envs.pickplace.operators import BASE_OPERATORS

__all__ = ["base_executors"]


def base_executors(controllers: Controllers | None = None, budget: int = 60) -> dict[str, Executor]:
    """Return the scripted executors of the base operators, by operator name."""
    c = controllers if controllers is not None else Controllers()
    policies: dict[str, Policy] = {
        "reach_pick": c.reach_pick,
        "pick": c.pick,
        "reach_drop": c.reach_drop,
        "drop": c.drop,
    }
    return {
        name: Executor(op.name, op.precondition, policies[name], op.effect, budget, op.action)
        for name, op in BASE_OPERATORS.items()
    }
