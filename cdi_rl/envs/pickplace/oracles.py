"""Oracles: scripted executor plans that know each novelty's trick, proving it solvable.

An oracle is the base plan with the broken executor replaced by one with the same ``I`` and
``beta`` but a policy that knows the trick (go through the hole, lift higher, go around the pole),
or with a trick executor put in front (visit the lock sensor, turn the light on). Register oracles
for your own novelties with :func:`register_oracle`.
"""

from __future__ import annotations

from collections.abc import Callable

from cdi_plan.exceptions import InputError
from cdi_rl.envs.executors import Executor, condition
from cdi_rl.envs.pickplace.controllers import Controllers
from cdi_rl.envs.pickplace.executors import base_executors
from cdi_rl.envs.pickplace.novelties import resolve_novelties
from cdi_rl.envs.pickplace.operators import BASE_PLAN

__all__ = ["OraclePlan", "base_plan", "oracle_plan", "register_oracle"]

OraclePlan = Callable[[list[Executor], Controllers], list[Executor]]
"""Rewrite a plan (a list of executors) so that it works under one novelty."""


def base_plan(controllers: Controllers | None = None, budget: int = 60) -> list[Executor]:
    """Return the base plan reach_pick -> pick -> reach_drop -> drop as executors."""
    ex = base_executors(controllers, budget)
    return [ex[name] for name in BASE_PLAN]


def _replace(plan: list[Executor], name: str, policy_name: str, c: Controllers) -> list[Executor]:
    out = []
    for ex in plan:
        if ex.name == name:
            policy = getattr(c, policy_name)
            ex = Executor(policy_name, ex.initiation, policy, ex.termination, ex.budget, ex.action)
        out.append(ex)
    return out


def _hole(plan: list[Executor], c: Controllers) -> list[Executor]:
    return _replace(plan, "drop", "drop_through_hole", c)


def _elevated(plan: list[Executor], c: Controllers) -> list[Executor]:
    return _replace(plan, "reach_drop", "reach_drop_high", c)


def _obstacle(plan: list[Executor], c: Controllers) -> list[Executor]:
    return _replace(plan, "reach_drop", "reach_drop_around", c)


def _locked(plan: list[Executor], c: Controllers) -> list[Executor]:
    unlock = Executor(
        "unlock",
        condition(["locked(door)"]),
        c.visit("lock"),
        condition(negative=["locked(door)"]),
        60,
    )
    return [unlock, *plan]


def _lightoff(plan: list[Executor], c: Controllers) -> list[Executor]:
    light = Executor(
        "light_on", condition(negative=["light_on"]), c.visit("switch"), condition(["light_on"]), 60
    )
    return [light, *plan]


_ORACLES: dict[str, OraclePlan] = {
    "hole": _hole,
    "elevated": _elevated,
    "obstacle": _obstacle,
    "locked": _locked,
    "lightoff": _lightoff,
}


def register_oracle(novelty: str, rewrite: OraclePlan, *, replace: bool = False) -> None:
    """Register how to rewrite a plan so that it solves the task under ``novelty``.

    :raises InputError: an oracle for ``novelty`` exists and ``replace`` is false.
    """
    if novelty in _ORACLES and not replace:
        raise InputError(f"an oracle for novelty {novelty!r} is already registered")
    _ORACLES[novelty] = rewrite


def oracle_plan(novelty: str, controllers: Controllers | None = None) -> list[Executor]:
    """Return the executors that solve the task under ``novelty`` (``"a+b"`` composes).

    :raises InputError: the novelty is unknown or has no oracle.
    """
    c = controllers if controllers is not None else Controllers()
    plan = base_plan(c)
    for nov in resolve_novelties(novelty):
        rewrite = _ORACLES.get(nov.name)
        if rewrite is None:
            known = ", ".join(sorted(_ORACLES))
            raise InputError(f"no oracle for novelty {nov.name!r}; oracles exist for: {known}")
        plan = rewrite(plan, c)
    return plan
