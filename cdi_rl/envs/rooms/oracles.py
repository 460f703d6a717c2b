"""Oracles of the rooms world: executor plans that know each novelty's trick.

An oracle rewrites the base plan: it puts a trick executor in front of the step that would
fail (roll onto the button; roll onto the light switch on entering ``mid``) or adds known
steps around it (fetch the key before the locked door, put it down before reaching for the
parcel). Rewrites compose in any order (``"keyed+locked+dark"``): the light goes on before
anything is put down in ``mid``. Register one for your own novelty with
:func:`register_oracle`.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping

from cdi_plan.exceptions import InputError
from cdi_plan.model import parse_atom
from cdi_rl.envs.executors import Executor, condition
from cdi_rl.envs.rooms.controllers import RoomsControllers
from cdi_rl.envs.rooms.executors import BASE_PLAN, plan_executors
from cdi_rl.envs.rooms.novelties import NoveltySpec, resolve

__all__ = ["OracleRewrite", "oracle_names", "oracle_plan", "register_oracle"]

OracleRewrite = Callable[[list[Executor], Mapping[str, Executor], RoomsControllers], list[Executor]]
"""Rewrite a plan (executors) so that it works under one novelty, given the world's
executors by grounded action text and its controllers."""


def _insert(
    plan: list[Executor], at: str, new: list[Executor], *, after: bool = False
) -> list[Executor]:
    """Return ``plan`` with ``new`` put before (or after) the step whose action is ``at``.

    :raises InputError: the plan has no such step.
    """
    action = parse_atom(at)
    for i, ex in enumerate(plan):
        if ex.action == action:
            j = i + 1 if after else i
            return [*plan[:j], *new, *plan[j:]]
    raise InputError(f"the plan has no step {at}: this oracle cannot rewrite it")


def _locked(
    plan: list[Executor], ex: Mapping[str, Executor], c: RoomsControllers
) -> list[Executor]:
    press = Executor(
        "press_button",
        condition(["in(robot,mid)", "locked(d2)"]),
        c.visit("button"),
        condition(negative=["locked(d2)"]),
        60,
    )
    return _insert(plan, "(move robot mid east d2)", [press])


def _keyed(plan: list[Executor], ex: Mapping[str, Executor], c: RoomsControllers) -> list[Executor]:
    fetch = [ex["(reach robot key west)"], ex["(pick robot key west)"]]
    plan = _insert(plan, "(move robot west mid d1)", fetch)
    return _insert(plan, "(reach robot parcel mid)", [ex["(drop robot key mid)"]])


def _dark(plan: list[Executor], ex: Mapping[str, Executor], c: RoomsControllers) -> list[Executor]:
    light = Executor(
        "switch_on_light",
        condition(["in(robot,mid)"], ["light_on(mid)"]),
        c.visit("switch"),
        condition(["light_on(mid)"]),
        60,
    )
    return _insert(plan, "(move robot west mid d1)", [light], after=True)


_ORACLES: dict[str, OracleRewrite] = {"locked": _locked, "keyed": _keyed, "dark": _dark}


def register_oracle(novelty: str, rewrite: OracleRewrite, *, replace: bool = False) -> None:
    """Register how to rewrite a rooms plan so that it solves the task under ``novelty``.

    :raises InputError: an oracle for ``novelty`` exists and ``replace`` is false.
    """
    if novelty in _ORACLES and not replace:
        raise InputError(f"a rooms oracle for novelty {novelty!r} is already registered")
    _ORACLES[novelty] = rewrite


def oracle_names() -> tuple[str, ...]:
    """Return the novelties that have an oracle, sorted."""
    return tuple(sorted(_ORACLES))


def oracle_plan(
    novelty: NoveltySpec, executors: Mapping[str, Executor], controllers: RoomsControllers
) -> list[Executor]:
    """Return the executors that solve the task under ``novelty`` (``"a+b"`` composes).

    :param executors: the world's executors by grounded action text.
    :raises InputError: the novelty is unknown or has no oracle.
    """
    plan = plan_executors(executors, BASE_PLAN)
    for nov in resolve(novelty):
        rewrite = _ORACLES.get(nov.name)
        if rewrite is None:
            known = ", ".join(oracle_names())
            raise InputError(
                f"no rooms oracle for novelty {nov.name!r}; oracles exist for: {known}"
            )
        plan = rewrite(plan, executors, controllers)
    return plan
