"""The solving check: plan with a learned domain (real ENHSP), validate in the true domain."""

from __future__ import annotations

import re
from pathlib import Path

import pddl
import pytest

from cdi_plan.exceptions import InputError, PlanningError
from cdi_plan.model import Atom, parse_atom
from cdi_plan.planning.retype import nearest_type, parse_objects, retype_problem

FIXTURES = Path(__file__).parents[1] / "fixtures"
DOMAINS = sorted(p.parent for p in (FIXTURES / "domains").glob("*/domain.pddl"))
SOLVING = FIXTURES / "solving"
CHAIN = FIXTURES / "walk" / "chain.pddl"
GAP = SOLVING / "chain-gap.pddl"
CHAIN_P01 = FIXTURES / "walk" / "chain-p01.pddl"
BW = FIXTURES / "domains" / "blocksworld"


def _depots_supertyped(tmp_path: Path) -> Path:
    """Depots without the types depot and distributor: parameters typed place instead."""
    text = (FIXTURES / "domains" / "depots" / "domain.pddl").read_text()
    text = re.sub(r"\s*depot distributor - place\n", "\n", text)
    for sub in ("depot", "distributor"):
        text = re.sub(rf"- {sub}\b", "- place", text)
    assert "depot" not in text.replace("(domain depots)", "")
    path = tmp_path / "depots-learned.pddl"
    path.write_text(text)
    return path


# ---- re-typing (pure)


def test_nearest_type_walks_up_the_true_hierarchy() -> None:
    parents = {"crate": "surface", "surface": "locatable", "locatable": None, "depot": "place"}
    assert nearest_type("crate", parents, {"locatable", "place"}) == "locatable"
    assert nearest_type("crate", parents, {"crate", "locatable"}) == "crate"
    assert nearest_type("Depot", parents, {"locatable"}) == "object"
    assert nearest_type("crate", {"crate": "crate"}, set()) == "object"  # cycles end


def test_parse_objects_handles_untyped_and_grouped_names() -> None:
    assert parse_objects("a b - t c\n d - u e") == [
        ("a", "t"),
        ("b", "t"),
        ("c", "u"),
        ("d", "u"),
        ("e", "object"),
    ]
    with pytest.raises(InputError, match="no type"):
        parse_objects("a -")


def test_retype_problem_rewrites_only_objects(tmp_path: Path) -> None:
    true = pddl.parse_domain(FIXTURES / "domains" / "depots" / "domain.pddl")
    parents = {k: v for k, v in true.types.items()}
    text = (FIXTURES / "domains" / "depots" / "s01.pddl").read_text()
    out = retype_problem(text, parents, {"place", "locatable"}, {"depot0"})
    assert "crate0 - locatable" in out and "distributor1 - place" in out
    assert "depot0 -" not in out and "depot1 - place" in out
    init = text[text.index("(:init") :]
    assert out.endswith(init)
    untyped = retype_problem(text, parents, set(), set(), typed=False)
    assert " - " not in untyped[: untyped.index("(:init")].split("(:objects", 1)[1]


# ---- with ENHSP


solving = pytest.importorskip("cdi_plan.planning.solving")


@pytest.mark.java
@pytest.mark.parametrize("domain", DOMAINS, ids=lambda d: d.name)
def test_true_domain_solves_its_first_solving_fixture(domain: Path) -> None:
    # s01 only, to keep the suite short (one JVM start per problem); all s*.pddl were checked
    # when the fixtures were chosen (tests/fixtures/domains/README.md).
    problems = [domain / "s01.pddl"]
    report = solving.solve_check(domain / "domain.pddl", domain / "domain.pddl", problems)
    for result in report.results:
        assert result.status == "valid", (result.problem, result.message)
        assert result.plan.steps and result.plan.engine == "enhsp"
    assert report.solved == report.valid == report.problems == len(problems)


@pytest.mark.java
def test_untyped_renamed_domain_gives_valid_plans() -> None:
    problems = [BW / "s01.pddl", BW / "s03.pddl"]
    report = solving.solve_check(SOLVING / "blocksworld-untyped.pddl", BW / "domain.pddl", problems)
    assert [r.status for r in report.results] == ["valid"] * 2, report.to_json()
    assert any(step.name == "put-down" for step in report.results[0].plan.steps)


@pytest.mark.java
def test_supertyped_domain_gives_valid_plans(tmp_path: Path) -> None:
    depots = FIXTURES / "domains" / "depots"
    report = solving.solve_check(
        _depots_supertyped(tmp_path), depots / "domain.pddl", [depots / "s01.pddl"]
    )
    assert report.valid == 1, report.to_json()


@pytest.mark.java
def test_false_plans_unsolvable_and_unreadable_learned_domains() -> None:
    bad = solving.solve_check(SOLVING / "chain-nolink.pddl", CHAIN, [GAP, CHAIN_P01])
    assert [r.status for r in bad.results] == ["invalid"] * 2
    assert bad.solved == 2 and bad.valid == 0
    assert re.match(
        r"step 1 \(move l1 l3\) is not applicable in the true domain$", bad.results[0].message
    ), bad.results[0].message
    never = solving.solve_check(SOLVING / "chain-never.pddl", CHAIN, [CHAIN_P01])
    assert never.results[0].status == "unsolvable" and never.solved == 0
    broken = solving.solve_check(SOLVING / "chain-broken.pddl", CHAIN, [CHAIN_P01])
    (result,) = broken.results
    assert result.status == "error"
    assert re.match(
        r"\S*chain-broken\.pddl:7:36: \(linked \?from \?to\) uses predicate 'linked', which "
        "the domain does not declare$",
        result.message,
    ), result.message
    assert broken.to_json()["results"][0]["status"] == "error"


def _steps(*texts: str) -> list[Atom]:
    return [parse_atom(t) for t in texts]


def test_replay_reports_why_a_plan_fails() -> None:
    from cdi_plan.planning.up_reader import read_problem

    depots = FIXTURES / "domains" / "depots"
    bad = solving._replay(
        read_problem(depots / "domain.pddl", depots / "s01.pddl"),
        _steps("(drive crate0 depot0 distributor1)"),
    )
    assert (
        bad == "step 1 (drive crate0 depot0 distributor1): crate0 is not a truck "
        "of the true problem"
    )
    problem = read_problem(CHAIN, CHAIN_P01)
    assert solving._replay(problem, _steps("(move l1 l2)", "(move l2 l3)")) is None
    assert solving._replay(problem, _steps("(move l1 l2)")) == (
        "the plan ends in a state that does not satisfy the goal"
    )
    assert "no action jump" in solving._replay(problem, _steps("(jump l1 l3)"))
    assert "l9 is not a loc" in solving._replay(problem, _steps("(move l1 l9)"))
    assert "takes 2 parameters" in solving._replay(problem, _steps("(move l1)"))
    assert "step 2 (move l1 l2) is not applicable" in solving._replay(
        problem, _steps("(MOVE l1 l2)", "(move l1 l2)")
    )


def test_bad_inputs_and_unknown_engines(tmp_path: Path) -> None:
    with pytest.raises(InputError, match=r"none\.pddl: cannot read the file"):
        solving.solve_check(tmp_path / "none.pddl", CHAIN, [CHAIN_P01])
    with pytest.raises(PlanningError, match="knows no engine 'no-such-planner'"):
        solving.solve_check(CHAIN, CHAIN, [CHAIN_P01], engine="no-such-planner")
    with pytest.raises(InputError, match=r"missing\.pddl: cannot read the file"):
        solving.solve_check(CHAIN, CHAIN, [tmp_path / "missing.pddl"])
