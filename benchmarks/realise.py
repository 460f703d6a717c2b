"""Realisability of imagined plans: is each step of a learned domain's plan one true action?

An effects-mode domain (``cdi-learn-ops --mode effects``) has operators named after their
effects, not the true actions, so its plans cannot be replayed by name. Instead, each imagined
step is checked as the paper's agent would use it: from the true state before it, some grounded
action of the true domain must lead to exactly the state the learned operator predicts (every
boolean atom and every numeric value). A plan is *realisable* when every step is; the true
state then follows the imagined one step by step, so the goal is reached too.

Used by ``bench_ipc.py``; it needs unified-planning (ENHSP for planning, the sequential
simulator for both domains) and reuses the grounding and snapshot code of ``cdi-walk``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from unified_planning.engines.sequential_simulator import UPSequentialSimulator
from unified_planning.exceptions import UPException
from unified_planning.plans import ActionInstance

from cdi_plan.exceptions import PlanningError
from cdi_plan.io.pddl_read import read_pddl_domain
from cdi_plan.model import State
from cdi_plan.planning.result import PlanStatus
from cdi_plan.planning.solving import _Check  # the solving check's own steps
from cdi_plan.planning.up_adapter import solve_up_problem
from cdi_plan.planning.walk import _fluent_keys, _literal_holds, _ProblemSim

__all__ = ["Realisation", "realise"]


@dataclass(frozen=True)
class Realisation:
    """The outcome for one problem.

    :ivar status: ``realisable``, ``unrealisable`` (a step no true action realises),
        ``unsolvable``, ``timeout`` or ``error`` (from planning with the learned domain).
    :ivar steps: the imagined plan's length.
    :ivar realised: how many steps were realised before the first that is not.
    :ivar message: what went wrong.
    """

    status: str
    steps: int = 0
    realised: int = 0
    message: str = ""
    seconds: float = 0.0


def realise(learned: Path, true: Path, problem: Path, timeout: float) -> Realisation:
    """Plan ``problem`` with the learned domain and check every step against the true domain."""
    start = time.perf_counter()
    try:
        check = _Check(learned, true, read_pddl_domain(true), "enhsp", timeout)
        imagined = check._learned_problem(problem)
    except Exception as e:  # an unreadable learned domain is a failure of the learner
        return Realisation("error", message=f"{type(e).__name__}: {str(e)[:120]}")
    try:
        answer = solve_up_problem("enhsp", imagined, timeout)
    except PlanningError as e:
        return Realisation("error", message=str(e)[:120], seconds=time.perf_counter() - start)
    if answer.status is not PlanStatus.FOUND:
        seconds = time.perf_counter() - start
        return Realisation(answer.status.value, message=answer.message, seconds=seconds)
    steps = [
        ActionInstance(imagined.action(a.name), [imagined.object(o) for o in a.args])
        for a in answer.actions
    ]
    try:
        predicted, known = _predicted(imagined, steps)
        done, why = _follow(_ProblemSim(true, problem), predicted, known)
    except Exception as e:  # a simulator refusing the learned (or the true) problem
        return Realisation("error", len(steps), message=f"{type(e).__name__}: {str(e)[:120]}")
    status_text = "realisable" if done == len(steps) else "unrealisable"
    return Realisation(status_text, len(steps), done, why, time.perf_counter() - start)


def _predicted(problem: Any, steps: list[Any]) -> tuple[list[dict[str, Any]], set[str]]:
    """Return the learned domain's states along the plan (snapshots) and every atom it has."""
    sim = UPSequentialSimulator(problem, error_on_failed_checks=False)
    keys = _fluent_keys(problem, "<learned>")
    state = sim.get_initial_state()
    out = [_snapshot(state, keys)]
    for step in steps:
        state = sim.apply(state, step.action, step.actual_parameters)
        out.append(_snapshot(state, keys))
    return out, {str(k) for k, _ in keys}


def _snapshot(state: Any, keys: list[tuple[Any, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for atom, fluent in keys:
        key = str(atom)
        value = state.get_value(fluent)
        if value.is_bool_constant():
            if value.bool_constant_value():
                out[key] = True
        else:
            out[key] = value.constant_value()
    return out


def values_of(state: State) -> dict[str, Any]:
    """Return a state as ``{atom text: True or its number}`` (what the comparisons read)."""
    out: dict[str, Any] = {str(a): True for a in state.facts}
    out.update({str(f): v for f, v in state.fluents.items()})
    return out


def _follow(true: _ProblemSim, predicted: list[dict[str, Any]], known: set[str]) -> tuple[int, str]:
    """Return how many steps some true action realises in a row, and why the next fails."""
    state = true.sim.get_initial_state()
    values = values_of(true.snapshot(state))
    if not _same(values, predicted[0], known):
        return 0, "the learned problem's initial state differs from the true one"
    for i, target in enumerate(predicted[1:]):
        successor = _realising(true, state, values, target, known)
        if successor is None:
            return i, f"step {i + 1}: no true action leads there"
        state = successor
        values = values_of(true.snapshot(state))
    return len(predicted) - 1, ""


def _realising(
    true: _ProblemSim, state: Any, values: dict[str, Any], target: dict[str, Any], known: set[str]
) -> Any:
    """Return the true successor equal to ``target``, or ``None``."""
    facts = true.snapshot(state).facts
    for action, params, names in true.groundings:
        if not all(_literal_holds(lit, names, facts) for lit in true.literals[action]):
            continue
        try:
            nxt = true.sim.apply(state, action, params)
        except UPException:
            nxt = None
        if nxt is not None and _same(values_of(true.snapshot(nxt)), target, known):
            return nxt
    return None


def _same(true_values: dict[str, Any], imagined: dict[str, Any], known: set[str]) -> bool:
    """Compare two snapshots on the atoms the learned domain has (it may lack some)."""
    facts = {k for k, v in true_values.items() if v is True and k in known}
    imagined_facts = {k for k, v in imagined.items() if v is True}
    if facts != imagined_facts:
        return False
    return all(
        true_values[k] == v for k, v in imagined.items() if v is not True and k in true_values
    )
