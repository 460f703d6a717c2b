"""The solving check: plan with a learned domain, validate each plan in the true domain.

Each problem (written for the true domain) is re-typed for the learned domain
(:mod:`cdi_plan.planning.retype`), read by unified-planning and solved with a one-shot planner
(``enhsp`` by default). A plan found is mapped back to the true problem by action names
(case-insensitive, ``-`` and ``_`` equivalent, as in :mod:`cdi_plan.evaluate`) and object names,
and replayed step by step with unified-planning's sequential simulator: it is valid when every
step is applicable and the last state satisfies the goal. AMLGym's *solving ratio* is
``valid / problems``; its *false plans ratio* ``(solved - valid) / problems``.

The planner's answer is the :class:`~cdi_plan.planning.result.PlanResult` of every cdi planner
call; each problem's outcome is one of :data:`STATUSES`. A learned domain that cannot be read,
that cannot read a problem, or on which the planner fails counts as a problem not solved
(``error``, with the reason), as AMLGym counts syntax errors; a bad true domain or problem file
is the caller's error (:class:`InputError`), and so is an engine that is not installed
(:class:`PlanningError`, raised before the first problem). Domains and problems are read and
checked as every cdi command reads them (:mod:`cdi_plan.io.pddl_read`).
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

import unified_planning.model as up_model
from unified_planning.engines.sequential_simulator import UPSequentialSimulator
from unified_planning.exceptions import UPException
from unified_planning.io import PDDLReader

from cdi_plan.exceptions import InputError, PlanningError
from cdi_plan.io.pddl_read import (
    declared_types,
    parse_pddl_domain,
    read_pddl_domain,
    read_pddl_problem,
    read_text,
)
from cdi_plan.model import Atom
from cdi_plan.planning.result import PlanResult, PlanStatus
from cdi_plan.planning.retype import retype_problem
from cdi_plan.planning.up_adapter import check_engine, solve_up_problem
from cdi_plan.planning.up_reader import convert_error, quiet_environment, read_problem

if TYPE_CHECKING:
    import pddl.core

__all__ = ["STATUSES", "Outcome", "ProblemResult", "SolvingReport", "solve_check"]

Outcome = Literal["valid", "invalid", "unsolvable", "timeout", "error"]
"""How one problem of the solving check ended: ``valid`` (a plan, valid in the true domain),
``invalid`` (a plan that fails there: a false plan), ``unsolvable``, ``timeout``, ``error`` (the
learned domain cannot be read with the problem, or the planner failed on it)."""

STATUSES: tuple[Outcome, ...] = ("valid", "invalid", "unsolvable", "timeout", "error")
"""The outcomes, in the order they are printed."""


@dataclass(frozen=True, slots=True)
class ProblemResult:
    """The outcome for one problem.

    :ivar problem: the problem file.
    :ivar plan: the planner's answer with the learned domain (steps in its names; no states: the
        plan is replayed in the true domain, not in ours).
    :ivar failure: why the plan found fails in the true domain; ``None`` when it is valid or
        when no plan was found.
    :ivar seconds: wall-clock time of reading, planning and validation.
    """

    problem: str
    plan: PlanResult
    failure: str | None = None
    seconds: float = 0.0

    @property
    def status(self) -> Outcome:
        """Return the outcome (one of :data:`STATUSES`)."""
        if self.plan.found:
            return "valid" if self.failure is None else "invalid"
        outcomes: dict[PlanStatus, Outcome] = {
            PlanStatus.UNSOLVABLE: "unsolvable",
            PlanStatus.TIMEOUT: "timeout",
        }
        return outcomes.get(self.plan.status, "error")

    @property
    def solved(self) -> bool:
        """Return whether the planner found a plan (valid or not)."""
        return self.plan.found

    @property
    def message(self) -> str:
        """Return why the plan is invalid or what went wrong; empty when valid."""
        return self.failure if self.failure is not None else self.plan.message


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
        return sum(r.status == "valid" for r in self.results)

    def counts(self) -> dict[Outcome, int]:
        """Return how many problems ended in each of :data:`STATUSES`."""
        counts = dict.fromkeys(STATUSES, 0)
        for r in self.results:
            counts[r.status] += 1
        return counts

    def to_json(self) -> dict[str, Any]:
        """Return the report as plain JSON-ready data, with the counts and the solving ratio."""
        return {
            "engine": self.engine,
            "problems": self.problems,
            "solved": self.solved,
            "valid": self.valid,
            "counts": self.counts(),
            "solving_ratio": self.valid / self.problems if self.problems else 0.0,
            "results": [
                {
                    "problem": r.problem,
                    "status": r.status,
                    "plan": [str(a) for a in r.plan.steps],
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
    progress: Callable[[ProblemResult], object] | None = None,
) -> SolvingReport:
    """Plan every problem with the learned domain and validate the plans in the true domain.

    :param learned: the learned domain file.
    :param true: the true domain file.
    :param problems: problem files written for the true domain.
    :param engine: a unified-planning one-shot planner name (``enhsp``, ``fast-downward``, ...).
    :param timeout: seconds per planner call.
    :param progress: called with each problem's result as it is known.
    :raises InputError: the learned domain file cannot be read, or the true domain or a problem
        file is missing or invalid.
    :raises PlanningError: the engine (or Java, for ENHSP) is not installed.
    """
    true_pddl = read_pddl_domain(true)
    check_engine(engine)
    checker = _Check(Path(learned), Path(true), true_pddl, engine, timeout)
    results = []
    for p in problems:
        result = checker.solve(Path(p))
        results.append(result)
        if progress is not None:
            progress(result)
    return SolvingReport(engine, tuple(results))


class _Check:
    """The solving check of one learned domain against one true domain."""

    def __init__(
        self, learned: Path, true: Path, true_pddl: pddl.core.Domain, engine: str, timeout: float
    ) -> None:
        self.learned, self.true, self.true_pddl = learned, true, true_pddl
        self.engine, self.timeout = engine, timeout
        self.learned_text = read_text(learned)  # a missing file is the caller's error
        self.learned_pddl: pddl.core.Domain | None = None
        self.learned_error = ""
        try:
            self.learned_pddl = parse_pddl_domain(self.learned_text, str(learned))
        except InputError as e:  # an invalid learned domain solves nothing
            self.learned_error = str(e)

    def solve(self, problem: Path) -> ProblemResult:
        """Run the check on one problem."""
        start = time.perf_counter()
        read_pddl_problem(problem, self.true_pddl)  # the caller's file: an error is raised
        true_problem = read_problem(self.true, problem, quiet_environment())
        path = str(problem)
        try:
            learned_problem = self._learned_problem(problem)
        except InputError as e:
            return ProblemResult(path, self._error(str(e)))
        except Exception as e:  # unified-planning's reader fails in many ways
            return ProblemResult(path, self._error(str(convert_error(e, str(self.learned)))))
        plan = self._plan(learned_problem)
        failure = _replay(true_problem, plan.steps) if plan.found else None
        return ProblemResult(path, plan, failure, time.perf_counter() - start)

    def _error(self, message: str) -> PlanResult:
        return PlanResult(PlanStatus.ERROR, engine=self.engine, message=message)

    def _learned_problem(self, problem: Path) -> up_model.Problem:
        """Read ``problem`` with the learned domain, its objects re-typed for that domain."""
        if self.learned_pddl is None:
            raise InputError(self.learned_error)
        learned_types = set(declared_types(self.learned_pddl))
        constants = {str(c.name).lower() for c in self.learned_pddl.constants}
        requirements = {str(r) for r in self.learned_pddl.requirements}
        text = retype_problem(
            read_text(problem),
            declared_types(self.true_pddl),
            learned_types,
            constants,
            typed=bool(learned_types) or ":typing" in requirements,
            path=str(problem),
        )
        reader = PDDLReader(quiet_environment())
        return reader.parse_problem_string(self.learned_text, text)

    def _plan(self, problem: up_model.Problem) -> PlanResult:
        try:
            raw = solve_up_problem(self.engine, problem, self.timeout)
        except PlanningError as e:
            return self._error(str(e))
        return PlanResult(
            raw.status, raw.actions, engine=self.engine, time=raw.seconds, message=raw.message
        )


def _replay(problem: up_model.Problem, steps: Sequence[Atom]) -> str | None:
    """Return why the plan ``steps`` fails in ``problem``, or ``None`` when it is valid."""
    sim = UPSequentialSimulator(problem)
    em = problem.environment.expression_manager
    actions = {_op_key(a.name): a for a in problem.actions}
    objects = {o.name.lower(): o for o in problem.all_objects}
    state = sim.get_initial_state()
    for i, step in enumerate(steps):
        action = actions.get(_op_key(step.name))
        if action is None:
            return f"step {i + 1} {step}: the true domain has no action {step.name}"
        if step.arity != len(action.parameters):
            return f"step {i + 1} {step}: {step.name} takes {len(action.parameters)} parameters"
        params = []
        for arg, param in zip(step.args, action.parameters, strict=True):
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
