"""Method presets: what each method sets in ``[rewards]`` and ``[cdi]``, and the aids as switches.

:data:`AIDS` names the project's additions to Algorithm 2 as written, each one config switch;
every preset in :data:`PRESETS` sets each of them explicitly. No dataclasses here (plain data
that :mod:`cdi_rl.configs` builds its sections from).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from cdi_plan.exceptions import InputError

__all__ = ["ABLATIONS", "AIDS", "PRESETS", "method_section"]

AIDS: dict[str, tuple[str, str, object]] = {
    "pokes": ("cdi", "explore", "none"),
    "repair_tests": ("cdi", "test_repairs", False),
    "delegation": ("cdi", "delegate_repairs", False),
    "hypotheses": ("cdi", "hypotheses", False),
    "patience": ("cdi", "patience", 0),
    "replan_on_change": ("cdi", "replan_on_change", 0),
    "dense_shaping": ("rewards", "shaping", "none"),
    "crm": ("rewards", "crm", False),
}
"""The project's additions to Algorithm 2 as written, each one config switch: name ->
``(section, key, value that turns it off)``. Landmark pokes, repair tests, delegation to a
confirmed repair, imagined repairs (hypotheses, with their cost priors), the patience rule,
re-planning when ``sigma_im`` changed, the dense waypoint potential and CRM relabelling. Every
method preset below sets each of them explicitly; ``bimodel-paper`` turns them all off."""

_ON: dict[str, dict[str, object]] = {
    "cdi": {"explore": "landmarks", "test_repairs": True, "delegate_repairs": True,
            "hypotheses": True, "patience": 3_000, "replan_on_change": 1_000},
    "rewards": {"shaping": "dense", "crm": True},
}  # fmt: skip
"""The aids as the tuned presets set them."""
_OFF: dict[str, dict[str, object]] = {
    "cdi": {key: off for section, key, off in AIDS.values() if section == "cdi"},
    "rewards": {key: off for section, key, off in AIDS.values() if section == "rewards"},
}

_SPARSE: dict[str, object] = {"combine": "extrinsic", "curiosity": False}
"""SAC on the machine's reward alone."""
TASK_HORIZON = 200
"""Steps per episode of the methods that learn the whole task (twice an operator's 100)."""
_TASK: dict[str, object] = {"scope": "task", "horizon": TASK_HORIZON}

PRESETS: dict[str, dict[str, dict[str, object]]] = {
    "sac": {"rewards": {"machine": "goal", "combine": "extrinsic", "curiosity": False,
                        "crm": False, "shaping": "none"}, "cdi": _ON["cdi"]},
    "icm": {"rewards": {"machine": "goal", "combine": "paper", "curiosity": True, "crm": False,
                        "shaping": "none"}, "cdi": _ON["cdi"]},
    "prm": {"rewards": {"machine": "plan", "combine": "extrinsic", "curiosity": False,
                        **_ON["rewards"]}, "cdi": _ON["cdi"]},
    "bimodel": {"rewards": {"machine": "plan", "combine": "paper", "curiosity": True,
                            **_ON["rewards"]}, "cdi": _ON["cdi"]},
    "bimodel-paper": {"rewards": {"machine": "plan", "combine": "paper", "curiosity": True,
                                  **_OFF["rewards"]}, "cdi": _OFF["cdi"]},
    "rapidlearn": {"rewards": {"machine": "goal", **_SPARSE, **_OFF["rewards"]},
                   "cdi": _OFF["cdi"]},
    "sac-task": {"task": _TASK, "rewards": {"machine": "goal", **_SPARSE, **_OFF["rewards"]},
                 "cdi": _OFF["cdi"]},
    "ltlgo": {"task": _TASK, "rewards": {"machine": "plan", **_SPARSE, **_OFF["rewards"]},
              "cdi": _OFF["cdi"]},
}  # fmt: skip
"""Each method's ``[rewards]`` and ``[cdi]`` presets (a config's own keys win over them).
``bimodel-paper`` is Algorithm 2 as the paper writes it: the ICM and the plan's reward machine
(``R_m`` on the next checkpoint, else ``R_intrinsic``), the θ rule and ``f_p``, no aid. The
paper's baselines get no aid either: ``rapidlearn`` (Algorithm 1 + SAC on the sparse ``β``),
``sac-task`` (SAC on the task's sparse reward from the task's start) and ``ltlgo`` (SAC on the
reward machine of the known domain's plan of the task, from its start)."""

ABLATIONS: dict[str, str] = {f"bimodel-no-{aid.replace('_', '-')}": aid for aid in AIDS}
"""The ablation presets: ``bimodel`` with one aid off (``bimodel-no-pokes``, ...) -> the aid."""
for _name, _aid in ABLATIONS.items():
    _section, _key, _off = AIDS[_aid]
    _base = PRESETS["bimodel"]
    PRESETS[_name] = {**_base, _section: {**_base[_section], _key: _off}}


def method_section(
    method: str, section: str, overrides: Mapping[str, Any] | None = None
) -> dict[str, Any]:
    """Return ``method``'s preset of ``section`` (``rewards``, ``cdi``) with ``overrides``.

    :raises InputError: an unknown method.
    """
    if method not in PRESETS:
        raise InputError(f"unknown method {method!r}; known: {', '.join(PRESETS)}")
    return {**PRESETS[method].get(section, {}), **(overrides or {})}
