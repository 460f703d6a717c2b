"""domains/pickplace.pddl and problems/pickplace.pddl parse with both PDDL readers and plan."""

from __future__ import annotations

import shutil
from typing import Any

import pddl
import pytest

from .conftest import DOMAIN, PROBLEM


def test_pddl_library_parses_domain_and_problem() -> None:
    domain = pddl.parse_domain(DOMAIN)
    problem = pddl.parse_problem(PROBLEM)
    assert domain.name == "pickplace" and problem.domain_name == "pickplace"
    assert {a.name for a in domain.actions} == {"reach_pick", "pick", "reach_drop", "drop"}


def _up_problem() -> Any:
    pytest.importorskip("unified_planning")
    from unified_planning.io import PDDLReader

    return PDDLReader().parse_problem(str(DOMAIN), str(PROBLEM))


def test_unified_planning_reads_domain_and_problem() -> None:
    problem = _up_problem()
    assert {a.name for a in problem.actions} == {"reach_pick", "pick", "reach_drop", "drop"}
    assert {o.name for o in problem.all_objects} == {"gripper", "can", "pick_bin", "drop_bin"}


@pytest.mark.java
def test_enhsp_finds_the_base_plan() -> None:
    if shutil.which("java") is None:
        pytest.skip("java is not installed")
    pytest.importorskip("up_enhsp")
    from unified_planning.shortcuts import OneshotPlanner, get_environment

    get_environment().credits_stream = None
    with OneshotPlanner(name="enhsp") as planner:
        result = planner.solve(_up_problem())
    names = [a.action.name for a in result.plan.actions]
    assert names == ["reach_pick", "pick", "reach_drop", "drop"]
