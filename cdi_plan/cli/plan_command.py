"""The ``cdi-plan`` command (see :mod:`cdi_plan.cli.plan`, its entry point): options, output.

Exit status: 0 plan found, 1 no plan (the engine proved, or its search concluded, that there is
none), 3 timeout, 2 bad input, missing planner or Java, or an engine crash; 130 interrupted.
Every failure prints one line ``cdi-plan: ...`` on standard error.
"""

from __future__ import annotations

import json
from typing import Any

import click

from cdi_plan.cli.common import (
    BAD_INPUT,
    NO_RESULT,
    OK,
    TIMEOUT,
    Failure,
    Seconds,
    command,
    elapsed,
    progress_option,
)
from cdi_plan.planning.early import EarlyRun, run_key, start_early
from cdi_plan.planning.enhsp_launch import ENHSP_SEARCH
from cdi_plan.planning.result import PlanResult, PlanStatus, state_to_json

# The PDDL reader and printer (pddl, lark) are imported inside main(), after ENHSP has been
# started on the files, so that the JVM's start-up and Python's imports and parsing overlap.
# The program itself (cdi_plan.cli.plan.run) starts ENHSP even before importing this module.

__all__ = ["main"]

_EXIT = {
    PlanStatus.FOUND: OK,
    PlanStatus.UNSOLVABLE: NO_RESULT,
    PlanStatus.TIMEOUT: TIMEOUT,
    PlanStatus.ERROR: BAD_INPUT,
}


def _text(result: PlanResult) -> str:
    from cdi_plan.io.pddl_write import format_number

    lines = [str(a) for a in result.steps]
    cost = format_number(result.cost) if result.cost is not None else "?"
    lines.append(f"; cost = {cost} ({len(result.steps)} steps)")
    return "\n".join(lines)


def _json(result: PlanResult, problem: Any, domain_file: str, problem_file: str) -> str:
    data = {"domain": domain_file, "problem": problem_file, **result.to_json()}
    data["initial_state"] = state_to_json(problem.init)
    return json.dumps(data, indent=2)


@command(
    "cdi-plan",
    exit_status="0 plan found; 1 no plan (unsolvable); 2 bad input, missing planner or "
    "Java, or an engine crash; 3 timeout; 130 interrupted.",
)
@click.pass_context
@click.argument("domain_file", metavar="DOMAIN.pddl")
@click.argument("problem_file", metavar="PROBLEM.pddl")
@click.option("--json", "as_json", is_flag=True, help="Print the plan and every state as JSON.")
@click.option(
    "--planner",
    default="enhsp",
    help=f"Engine: {', '.join(sorted(ENHSP_SEARCH))} (ENHSP run directly; enhsp-opt is "
    "cost-optimal), "
    "or any installed unified-planning engine, e.g. up:enhsp, pyperplan, fast-downward.",
)
@click.option(
    "--timeout",
    type=Seconds(),
    default=60.0,
    help="Seconds for the engine, JVM start included.",
)
@click.option(
    "--jvm-option",
    "jvm_options",
    multiple=True,
    metavar="OPT",
    help="An option for java when ENHSP runs directly, e.g. -XX:TieredStopAtLevel=1 (repeatable).",
)
@progress_option
def main(
    ctx: click.Context,
    domain_file: str,
    problem_file: str,
    as_json: bool,
    planner: str,
    timeout: float,
    jvm_options: tuple[str, ...],
    no_progress: bool,
) -> int:
    """Solve PROBLEM.pddl in DOMAIN.pddl and print one (action arg ...) per line, then the cost."""
    early = _early_run(ctx.obj, planner, domain_file, problem_file, timeout, jvm_options)
    try:
        with elapsed(enabled=not no_progress, limit=timeout, desc="planning"):
            result, problem = _solve(
                domain_file, problem_file, planner, timeout, jvm_options, early
            )
    finally:
        if early is not None:
            early.cancel()
    if as_json:
        click.echo(_json(result, problem, domain_file, problem_file))
    elif result.found:
        click.echo(_text(result))
    code = _EXIT[result.status]
    if code != OK:
        raise Failure(f"{result.status.value}: {result.message}", code)
    return OK


def _early_run(
    started: object,
    engine: str,
    domain_file: str,
    problem_file: str,
    timeout: float,
    jvm: tuple[str, ...],
) -> EarlyRun | None:
    """Return the run started from the raw command line if it fits the options, else a new one."""
    if isinstance(started, EarlyRun):
        if started.key == run_key(engine, domain_file, problem_file, timeout, jvm):
            return started
        started.cancel()
    return start_early(engine, domain_file, problem_file, timeout, jvm)


def _solve(
    domain_file: str,
    problem_file: str,
    engine: str,
    timeout: float,
    jvm_options: tuple[str, ...],
    early: EarlyRun | None,
) -> tuple[PlanResult, Any]:
    from cdi_plan.io.pddl_read import read_domain, read_problem
    from cdi_plan.planning.planner import Planner, PlannerConfig, result_from_answer

    domain = read_domain(domain_file)
    problem = read_problem(problem_file, domain)  # checked against the domain, with positions
    if early is not None:
        result = result_from_answer(domain, problem, engine, early.answer())
        if result is not None:
            return result, problem
    config = PlannerConfig(engine, timeout, check=False, jvm_options=jvm_options)
    return Planner(config).plan(domain, problem), problem
