"""The solving check: plan with a learned domain, validate each plan in the true domain.

Each problem (written for the true domain) is re-typed for the learned domain
(:mod:`cdi_plan.planning.retype`), read by unified-planning and solved with a one-shot planner
(``enhsp`` by default). A plan found is mapped back to the true problem by action names
(case-insensitive, ``-`` and ``_`` equivalent, as in :mod:`cdi_plan.evaluate`) and object names,
and replayed step by step with unified-planning's sequential simulator: it is valid when every
step is applicable and the last state satisfies the goal. AMLGym's *solving ratio* is
``valid / problems``; its *false plans ratio* ``(solved - valid) / problems``.

A learned domain that unified-planning cannot read, or a planner that fails on it, counts as a
problem not solved (status ``ERROR``, with the reason), as AMLGym counts syntax errors; a bad true
domain or problem file is the caller's error (:class:`InputError`).
"""

from __future__ import annotations

import enum
import os
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import unified_planning.model as up_model
from unified_planning.engines import PlanGenerationResultStatus
from unified_planning.engines.sequential_simulator import UPSequentialSimulator
from unified_planning.exceptions import UPException, UPNoRequestedEngineAvailableException
from unified_planning.io import PDDLReader
from unified_planning.plans import ActionInstance

from cdi_plan.exceptions import InputError, PlanningError
from cdi_plan.io.pddl_read import declared_types, read_pddl_domain
from cdi_plan.planning.retype import retype_problem
from cdi_plan.planning.up_reader import (
    check_readable,
    convert_error,
    quiet_environment,
    read_problem,
)

__all__ = ["ProblemResult", "SolveStatus", "SolvingReport", "solve_check", "solve_problem"]


class SolveStatus(enum.Enum):
    """How one problem of the solving check ended."""

    VALID = "valid"
    """A plan was found with the learned domain and it is valid in the true domain."""
    INVALID = "invalid"
    """A plan was found but it fails in the true domain (a false plan)."""
    UNSOLVABLE = "unsolvable"
    """The planner reported that the problem has no plan in the learned domain."""
    TIMEOUT = "timeout"
    """The planner ran out of time."""
    ERROR = "error"
    """The learned domain could not be read or the planner failed; see ``message``."""


@dataclass(frozen=True, slots=True)
class ProblemResult:
    """The outcome for one problem.

    :ivar problem: the problem file.
    :ivar status: how it ended.
    :ivar plan: the plan found with the learned domain, actions written ``(name arg ...)``.
    :ivar message: why a plan is invalid, or what went wrong; empty when valid.
    :ivar seconds: wall-clock time of planning and validation.
    """

    problem: str
    status: SolveStatus
    plan: tuple[str, ...] = ()
    message: str = ""
    seconds: float = 0.0

    @property
    def solved(self) -> bool:
        """Return whether the planner found a plan (valid or not)."""
        return self.status in (SolveStatus.VALID, SolveStatus.INVALID)


@dataclass(frozen=True, slots=True)
class SolvingReport:
    """The outcome of the solving check over several problems."""

    engine: str
    results: tuple[ProblemResult, ...]

    @property
    def problems(self) -> int:
        """Return the number of problems tried."""
        return len(self.results)

    @property
    def solved(self) -> int:
        """Return the number of problems for which the learned domain gave a plan."""
        return sum(r.solved for r in self.results)

    @property
    def valid(self) -> int:
        """Return the number of plans that are valid in the true domain."""
        return sum(r.status is SolveStatus.VALID for r in self.results)

    def to_json(self) -> dict[str, Any]:
        """Return the report as plain JSON-ready data."""
        return {
            "engine": self.engine,
            "problems": self.problems,
            "solved": self.solved,
            "valid": self.valid,
            "results": [
                {
                    "problem": r.problem,
                    "status": r.status.value,
                    "plan": list(r.plan),
                    "message": r.message,
                    "seconds": round(r.seconds, 3),
                }
                for r in self.results
            ],
        }


def solve_check(
    learned: str | os.PathLike[str],
    true: str | os.PathLike[str],
    problems: Sequence[str | os.PathLike[str]],
    *,
    engine: str = "enhsp",
    timeout: float = 60.0,
) -> SolvingReport:
    """Plan every problem with the learned domain and validate the plans in the true domain.

    :param learned: the learned domain file.
    :param true: the true domain file.
    :param problems: problem files written for the true domain.
    :param engine: a unified-planning one-shot planner name (``enhsp``, ``fast-downward``, ...).
    :param timeout: seconds per planner call.
    :raises InputError: the learned domain file is missing, or a true domain or problem file is
        missing or invalid.
    :raises PlanningError: the engine is not installed.
    """
    check_readable(learned)
    _check_engine(engine)
    results = tuple(
        solve_problem(learned, true, p, engine=engine, timeout=timeout) for p in problems
    )
    return SolvingReport(engine, results)


def solve_problem(
    learned: str | os.PathLike[str],
    true: str | os.PathLike[str],
    problem: str | os.PathLike[str],
    *,
    engine: str = "enhsp",
    timeout: float = 60.0,
) -> ProblemResult:
    """Run the solving check on one problem (see :func:`solve_check`)."""
    start = time.perf_counter()
    true_problem = read_problem(true, problem, quiet_environment())
    path = str(problem)
    try:
        learned_problem = _learned_problem(Path(learned), Path(true), Path(problem))
    except InputError as e:
        return ProblemResult(path, SolveStatus.ERROR, message=str(e))
    except Exception as e:  # unified-planning's reader fails in many ways
        return ProblemResult(path, SolveStatus.ERROR, message=str(convert_error(e, str(learned))))
    status, plan, message = _plan(learned_problem, engine, timeout)
    if plan is None:
        return ProblemResult(path, status, message=message, seconds=time.perf_counter() - start)
    steps = tuple(_action_text(a) for a in plan.actions)
    problem_msg = _replay(true_problem, steps)
    status = SolveStatus.VALID if problem_msg is None else SolveStatus.INVALID
    return ProblemResult(path, status, steps, problem_msg or "", time.perf_counter() - start)


def _check_engine(engine: str) -> None:
    env = quiet_environment()
    if engine not in env.factory.engines:
        from unified_planning.engines.factory import DEFAULT_ENGINES

        entry = DEFAULT_ENGINES.get(engine)
        hint = (
            f"pip install {entry[0].split('.')[0].replace('_', '-')}"
            if entry
            else "installed engines: " + ", ".join(sorted(env.factory.engines))
        )
        raise PlanningError(f"the planning engine {engine!r} is not available: {hint}")


def _learned_problem(learned: Path, true: Path, problem: Path) -> up_model.Problem:
    """Read ``problem`` with the learned domain, its objects re-typed for that domain."""
    learned_pddl = read_pddl_domain(learned)
    true_pddl = read_pddl_domain(true)
    parents = declared_types(true_pddl)
    learned_types = set(declared_types(learned_pddl))
    constants = {str(c.name).lower() for c in learned_pddl.constants}
    typed = bool(learned_types) or any(str(r) == ":typing" for r in learned_pddl.requirements)
    text = retype_problem(
        problem.read_text(encoding="utf-8"),
        parents,
        learned_types,
        constants,
        typed=typed,
        path=str(problem),
    )
    reader = PDDLReader(quiet_environment())
    return reader.parse_problem_string(learned.read_text(encoding="utf-8"), text)


def _plan(problem: up_model.Problem, engine: str, timeout: float) -> tuple[SolveStatus, Any, str]:
    env = quiet_environment()
    try:
        with env.factory.OneshotPlanner(name=engine) as planner:
            if not planner.supports(problem.kind):
                return SolveStatus.ERROR, None, f"{engine} does not support the learned domain"
            result = planner.solve(problem, timeout=timeout)
    except UPNoRequestedEngineAvailableException as e:
        raise PlanningError(f"the planning engine {engine!r} is not available") from e
    except Exception as e:  # engines fail in many ways (Java missing, crashes)
        return SolveStatus.ERROR, None, f"{engine} failed: {_one_line(e) or type(e).__name__}"
    st = result.status
    if result.plan is not None and st in (
        PlanGenerationResultStatus.SOLVED_SATISFICING,
        PlanGenerationResultStatus.SOLVED_OPTIMALLY,
    ):
        return SolveStatus.VALID, result.plan, ""
    if st in (
        PlanGenerationResultStatus.UNSOLVABLE_PROVEN,
        PlanGenerationResultStatus.UNSOLVABLE_INCOMPLETELY,
    ):
        return SolveStatus.UNSOLVABLE, None, f"{engine}: {st.name.lower()}"
    if st == PlanGenerationResultStatus.TIMEOUT:
        return SolveStatus.TIMEOUT, None, f"{engine}: no plan within {timeout:g} s"
    logs = " ".join(m.message.strip() for m in result.log_messages or [] if m.message.strip())
    return (
        SolveStatus.ERROR,
        None,
        f"{engine} ended with {st.name}" + (f": {logs[:200]}" if logs else ""),
    )


def _action_text(inst: ActionInstance) -> str:
    args = [str(p.object().name) for p in inst.actual_parameters]
    return "(" + " ".join([inst.action.name, *args]) + ")"


def _replay(problem: up_model.Problem, steps: Sequence[str]) -> str | None:
    """Return why the plan ``steps`` fails in ``problem``, or ``None`` when it is valid."""
    sim = UPSequentialSimulator(problem)
    em = problem.environment.expression_manager
    actions = {_op_key(a.name): a for a in problem.actions}
    objects = {o.name.lower(): o for o in problem.all_objects}
    state = sim.get_initial_state()
    for i, step in enumerate(steps):
        name, *args = step.strip("()").split()
        action = actions.get(_op_key(name))
        if action is None:
            return f"step {i + 1} {step}: the true domain has no action {name}"
        if len(args) != len(action.parameters):
            return f"step {i + 1} {step}: {name} takes {len(action.parameters)} parameters"
        params = []
        for arg, param in zip(args, action.parameters, strict=True):
            obj = objects.get(arg.lower())
            if obj is None or not obj.type.is_subtype(param.type):
                kind = param.type.name if param.type.is_user_type() else str(param.type)
                return f"step {i + 1} {step}: {arg} is not a {kind} of the true problem"
            params.append(em.ObjectExp(obj))
        try:
            nxt = sim.apply(state, action, tuple(params))
        except UPException:
            nxt = None
        if nxt is None:
            return f"step {i + 1} {step} is not applicable in the true domain"
        state = nxt
    if not sim.is_goal(state):
        return "the plan ends in a state that does not satisfy the goal"
    return None


def _op_key(name: str) -> str:
    """Normalise an action name as the evaluator does: case-insensitive, ``-`` equals ``_``."""
    return name.lower().replace("_", "-")


def _one_line(e: BaseException) -> str:
    return str(e).strip().split("\n", 1)[0].strip()
