"""Run any unified-planning engine: the only module of cdi that imports ``unified_planning``.

The import is done inside the functions (it costs about 1.3 s), so importing this module, and
``cdi_plan``, stays cheap. The problem reaches unified-planning as the same canonical PDDL texts
the direct ENHSP runner gets, read by unified-planning's own reader, so both paths plan on
identical input. Results are validated by :mod:`cdi_plan.planning.validate` afterwards, since
unified-planning 1.3 does not validate them (a ``__post__init`` typo).
"""

from __future__ import annotations

import time
from dataclasses import replace
from typing import Any

from cdi_plan.exceptions import PlanningError
from cdi_plan.model import Atom
from cdi_plan.planning.enhsp import RawAnswer
from cdi_plan.planning.enhsp_launch import find_java
from cdi_plan.planning.result import PlanStatus

__all__ = ["available_engines", "check_engine", "install_hint", "run_up", "solve_up_problem"]


def _import_up() -> Any:
    try:
        import unified_planning.shortcuts as shortcuts
    except ImportError as e:
        raise PlanningError(
            "unified-planning is not installed: pip install 'unified-planning==1.3.*' "
            "(or the 'planner' extra: pip install cdi[planner])"
        ) from e
    shortcuts.get_environment().credits_stream = None
    return shortcuts


def install_hint(engine: str) -> str:
    """Return what to install for a unified-planning engine that is not available."""
    from unified_planning.engines.factory import DEFAULT_ENGINES

    entry = DEFAULT_ENGINES.get(engine)
    if entry is None:
        return f"unified-planning knows no engine {engine!r}"
    package = entry[0].split(".")[0].replace("_", "-")
    return f"the planner {engine!r} is not installed: pip install {package}"


def available_engines() -> list[str]:
    """Return the names of the one-shot planning engines unified-planning can run here."""
    shortcuts = _import_up()
    factory = shortcuts.get_environment().factory
    return sorted(str(name) for name in factory.engines)


def check_engine(engine: str) -> None:
    """Check that the unified-planning engine ``engine`` can run here (and Java, for ENHSP).

    :raises PlanningError: unified-planning, the engine or Java is missing; the message says
        what to install.
    """
    shortcuts = _import_up()
    if engine not in shortcuts.get_environment().factory.engines:
        raise PlanningError(install_hint(engine))
    if engine.startswith("enhsp"):
        find_java()


def _status(up_status: Any) -> PlanStatus:
    """Map unified-planning's status; an incomplete search that ends is read as unsolvable."""
    from unified_planning.engines import PlanGenerationResultStatus as S

    if up_status in (S.SOLVED_SATISFICING, S.SOLVED_OPTIMALLY):
        return PlanStatus.FOUND
    if up_status in (S.UNSOLVABLE_PROVEN, S.UNSOLVABLE_INCOMPLETELY):
        return PlanStatus.UNSOLVABLE
    if up_status == S.TIMEOUT:
        return PlanStatus.TIMEOUT
    return PlanStatus.ERROR


def _actions(plan: Any) -> tuple[Atom, ...]:
    out = []
    for inst in plan.actions:
        args = tuple(str(p).lower() for p in inst.actual_parameters)
        out.append(Atom(inst.action.name.lower(), args))
    return tuple(out)


def solve_up_problem(engine: str, problem: Any, timeout: float | None = None) -> RawAnswer:
    """Solve a unified-planning problem with the one-shot engine ``engine``.

    :raises PlanningError: the engine is missing, does not support the problem, or fails
        (Java missing, a crash); the message is one line.
    """
    check_engine(engine)
    shortcuts = _import_up()
    start = time.perf_counter()
    try:
        with shortcuts.OneshotPlanner(name=engine) as planner:
            if not planner.supports(problem.kind):
                raise PlanningError(f"the planner {engine!r} does not support these features")
            result = planner.solve(problem, timeout=timeout)
    except PlanningError:
        raise
    except Exception as e:  # engines fail in many ways (Java, crashes, their own errors)
        first = str(e).strip().split("\n", 1)[0].strip()
        raise PlanningError(f"{engine} failed: {type(e).__name__}: {first}") from e
    return _answer(engine, result, time.perf_counter() - start)


def run_up(
    engine: str, domain_text: str, problem_text: str, timeout: float | None = None
) -> RawAnswer:
    """Solve PDDL texts with the unified-planning engine ``engine``.

    :raises PlanningError: as :func:`solve_up_problem`, or unified-planning cannot read the texts.
    """
    _import_up()
    from unified_planning.exceptions import UPException
    from unified_planning.io import PDDLReader

    start = time.perf_counter()
    try:
        problem = PDDLReader().parse_problem_string(domain_text, problem_text)
    except (UPException, SyntaxError, ValueError) as e:  # pyparsing errors are ValueErrors
        raise PlanningError(f"unified-planning cannot read the problem: {e}") from e
    answer = solve_up_problem(engine, problem, timeout)
    return replace(answer, seconds=time.perf_counter() - start)


def _answer(engine: str, result: Any, seconds: float) -> RawAnswer:
    status = _status(result.status)
    if status is PlanStatus.FOUND:
        return RawAnswer(status, _actions(result.plan), seconds)
    logs = " ".join(m.message.strip() for m in result.log_messages or [] if m.message.strip())
    message = f"{engine} ended with status {result.status.name}" + (
        f": {logs[:300]}" if logs else ""
    )
    return RawAnswer(status, (), seconds, message)
