"""The methods an experiment compares, behind one interface, found by name.

A method is a function ``run(spec, out)`` that learns the run's task (``spec.config``: world,
novelty, seed, budget, evaluation) in the run folder ``out`` and returns the evaluation curve:
one row per evaluation, at least ``step`` and ``success_rate`` (``eval.csv``'s columns). It
resumes from ``out/checkpoint`` when the folder holds one (the runner removes any other leftover
of an interrupted run first).

==================  =================================================================
``bimodel``         CDI, the paper's method: ICM + the imagined plans' reward machines
``bimodel-paper``   Algorithm 2 as written: ICM + plan machine, θ rule, ``f_p``, no aid
``prm``             CDI with the imagined plans' machines, no ICM
``icm``             CDI with ICM curiosity on the sparse effects reward, no plan machine
``sac``             CDI with plain SAC on the sparse effects reward
``rapidlearn``      RapidLearn-like: Algorithm 1 + SAC on the sparse ``β``, no aid
``hygoal``          HyGOAL-like: goal-conditioned SAC + HER towards ``β`` (:mod:`.her`)
``her``             the same as ``hygoal`` (its earlier name)
``sac-task``        pure RL: SAC on the task's sparse reward from the task's start
``ltlgo``           LTL&GO-like: SAC on the known domain's plan machine, from the task's start
``bridge``          a bridge policy: SAC + a "call the planner" action (:mod:`.bridge`)
``bimodel-no-<aid>`` ``bimodel`` with one aid off (:data:`cdi_rl.presets.ABLATIONS`)
``<preset>-oracle`` ``cdi-train`` of the preset on the oracle's task (:func:`train_method`): no
                    CDI loop (no imagination, no pokes, no stop at ``eta``); the machine
                    methods get the oracle's plan (they know the trick), ``sac``/``icm`` only
                    its ``s_f`` and ``beta``. Issue 8's learning check.
==================  =================================================================

Every method trains from the same failure states (``[task] pool``) and is evaluated once from
each of the same held-out states (``[task] held_out``), under the same regressed ``β``;
``sac-task`` and ``ltlgo`` learn the whole task, from the starts of those same episodes, and
succeed on the task's goal. docs/experiments.md describes each with the paper's words.

No torch at import: each method imports its learning code when it runs.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from cdi_plan.exceptions import InputError
from cdi_rl.experiments.spec import RunSpec
from cdi_rl.learning.eval_log import Row, read_rows, write_rows
from cdi_rl.presets import ABLATIONS

__all__ = [
    "Method",
    "get_method",
    "method_names",
    "method_preset",
    "register_method",
]

RunFn = Callable[[RunSpec, Path], list[Row]]
"""``run(spec, out)`` -> the evaluation rows."""


@dataclass(frozen=True, slots=True)
class Method:
    """A method of the comparison.

    :ivar name: its name in experiment files.
    :ivar preset: the cdi-train method whose configuration (``[rewards]`` preset) a run gets.
    :ivar run: the run function; module level, so that worker processes can import it.
    :ivar summary: one line for listings.
    """

    name: str
    preset: str
    run: RunFn
    summary: str


_REGISTRY: dict[str, Method] = {}


def register_method(method: Method, *, replace: bool = False) -> None:
    """Add a method to the registry.

    :raises InputError: the name is taken and ``replace`` is false.
    """
    if method.name in _REGISTRY and not replace:
        raise InputError(f"method {method.name!r} is already registered")
    _REGISTRY[method.name] = method


def method_names() -> tuple[str, ...]:
    """Return the registered method names, in registration order."""
    return tuple(_REGISTRY)


def get_method(name: str) -> Method:
    """Return a registered method.

    :raises InputError: an unknown name.
    """
    if name not in _REGISTRY:
        raise InputError(f"unknown method {name!r}; known: {', '.join(_REGISTRY)}")
    return _REGISTRY[name]


def method_preset(name: str) -> str:
    """Return the cdi-train method whose configuration ``name``'s runs get."""
    return get_method(name).preset


def train_method(spec: RunSpec, out: Path) -> list[Row]:
    """Run ``cdi_rl.learning.train.train`` with the spec's config (resuming a checkpoint if any)."""
    from cdi_rl.learning.train import train

    train(spec.config, out, resume=True, progress=None, tensorboard=False)
    return read_rows(out / "eval.csv")


def cdi_method(spec: RunSpec, out: Path) -> list[Row]:
    """Run the hybrid agent and CDI (``cdi_rl.cdi.adapt.adapt_run``) with the method's preset.

    Every method but ``her`` goes through the same loop (same world, executors, failure,
    imaginary domain, budget and stop at ``[cdi] eta``); the presets differ in the reward:
    ``bimodel`` ICM + imagined-plan machine, ``prm`` the machine without ICM, ``icm`` curiosity
    and the sparse ``β`` machine, ``sac`` the sparse machine alone.
    """
    from cdi_rl.cdi.adapt import adapt_run

    keep = ("step", "success_rate", "mean_return", "mean_length", "train_success", "wall_s",
            "eval_episodes")  # fmt: skip
    rows = [{k: r[k] for k in keep if k in r} for r in adapt_run(spec.config, out)]
    write_rows(out / "eval.csv", rows, keep)
    return read_rows(out / "eval.csv")


def _her(spec: RunSpec, out: Path) -> list[Row]:
    """Run goal-conditioned SAC with hindsight experience replay (:mod:`.her`)."""
    from cdi_rl.experiments.her import train_her

    return train_her(spec.config, out)


def _bridge(spec: RunSpec, out: Path) -> list[Row]:
    """Run the bridge policy (:mod:`.bridge`)."""
    from cdi_rl.experiments.bridge import train_bridge

    return train_bridge(spec.config, out)


for _method in (
    Method("bimodel", "bimodel", cdi_method, "CDI: ICM + imagined-plan reward machine"),
    Method("bimodel-paper", "bimodel-paper", cdi_method, "Algorithm 2 as written: no aid"),
    Method("prm", "prm", cdi_method, "CDI's imagined-plan reward machine, no ICM"),
    Method("icm", "icm", cdi_method, "ICM on the sparse effects reward, no machine"),
    Method("sac", "sac", cdi_method, "plain SAC on the sparse effects reward"),
    Method("rapidlearn", "rapidlearn", cdi_method, "RapidLearn-like: SAC on the sparse β, no aid"),
    Method("hygoal", "rapidlearn", _her, "HyGOAL-like: goal-conditioned SAC + HER towards β"),
    Method("her", "rapidlearn", _her, "goal-conditioned SAC + HER towards β (= hygoal)"),
    Method("sac-task", "sac-task", train_method, "pure RL: SAC on the task from its start"),
    Method("ltlgo", "ltlgo", train_method, "LTL&GO-like: the known plan's machine, from start"),
    Method("bridge", "rapidlearn", _bridge, "bridge policy: SAC + a call-the-planner action"),
    Method("prm-oracle", "prm", train_method, "cdi-train prm: the oracle's plan (knows the trick)"),
    Method("bimodel-oracle", "bimodel", train_method, "cdi-train bimodel: the oracle's plan + ICM"),
    Method("icm-oracle", "icm", train_method, "cdi-train icm: curiosity, sparse effects reward"),
    Method("sac-oracle", "sac", train_method, "cdi-train sac: SAC on the sparse effects reward"),
):
    register_method(_method)
for _name, _aid in ABLATIONS.items():
    register_method(Method(_name, _name, cdi_method, f"bimodel without one aid: {_aid}"))
