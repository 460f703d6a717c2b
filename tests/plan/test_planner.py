from __future__ import annotations

import importlib.util
import re
import subprocess
import sys
import tempfile
from dataclasses import replace
from fractions import Fraction
from pathlib import Path

import pytest

from cdi_plan.domain import Domain, Operator, Signature
from cdi_plan.exceptions import InputError, PlanningError
from cdi_plan.io.pddl_read import read_domain, read_problem
from cdi_plan.model import Atom, State
from cdi_plan.planning.cache import PlanCache
from cdi_plan.planning.enhsp import RawAnswer, parse_output
from cdi_plan.planning.planner import Planner, PlannerConfig, _result, encode, plan
from cdi_plan.planning.result import PlanStatus
from cdi_plan.planning.validate import InvalidPlanError, plan_cost, simulate
from cdi_plan.problem import Goal, Problem

ROOT = Path(__file__).resolve().parents[2]
FIXTURES = ROOT / "tests" / "fixtures" / "domains"
ROOMS = ROOT / "domains" / "rooms.pddl"


def rooms(name: str) -> tuple[Domain, Problem]:
    domain = read_domain(ROOMS)
    return domain, read_problem(ROOT / "problems" / f"rooms-{name}.pddl", domain)


@pytest.fixture
def private_tmp(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """A temporary folder of this test's own (others' ENHSP runs use the shared one)."""
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    return tmp_path


def leftover_tmp(folder: Path) -> set[str]:
    return {p.name for p in folder.glob("cdi-enhsp-*")}


# -- no engine needed ---------------------------------------------------------------------------


def test_import_cdi_plan_loads_neither_unified_planning_nor_torch() -> None:
    code = (
        "import sys, cdi_plan, cdi_plan.planning.planner, cdi_plan.imagine, "
        "cdi_plan.io.pddl_read, cdi_plan.io.pddl_write, cdi_plan.evaluate, cdi_plan.cli.plan\n"
        "bad = sorted(m for m in sys.modules if m.split('.')[0] in ('unified_planning', 'torch'))\n"
        "print(','.join(bad))"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=ROOT
    )
    assert out.stdout.strip() == ""


ENHSP_SOLVED = """Domain parsed
Problem parsed
Grounding..
h(I):3.0
Problem Solved

Found Plan:
0.0: (unstack b2 b1)
1.0: (put_down b2)

Plan-Length:2
Metric (Search):2.0
"""


def test_parse_output_reads_plans_and_proofs() -> None:
    status, actions, _ = parse_output(ENHSP_SOLVED, "", 0)
    assert status is PlanStatus.FOUND
    assert actions == (Atom("unstack", ("b2", "b1")), Atom("put_down", ("b2",)))
    for text in ("h(I):4.0\nProblem unsolvable\n", "Aibr Preprocessing\nUnsolvable Problem\n"):
        assert parse_output(text, "", 0)[0] is PlanStatus.UNSOLVABLE
    status, _, message = parse_output("Domain parsed\n", "Exception in thread main: boom\n", 1)
    assert status is PlanStatus.ERROR and "boom" in message and "exit status 1" in message
    old_java = "Error: UnsupportedClassVersionError: class file version 61.0"
    assert "Java 17" in parse_output("", old_java, 1)[2]


def test_simulate_computes_states_and_rejects_bad_plans() -> None:
    domain, problem = rooms("open")
    steps = [
        Atom("open-door", ("d1", "hall", "kitchen")),
        Atom("move", ("d1", "hall", "kitchen")),
        Atom("open-door", ("d2", "kitchen", "lab")),
        Atom("move", ("d2", "kitchen", "lab")),
    ]
    states = simulate(domain, problem, steps)
    assert len(states) == 4 and problem.goal.satisfied(states[-1])
    assert (
        Atom("open", ("d1",)) in states[0].facts
        and Atom("robot-at", ("kitchen",)) in states[1].facts
    )
    assert plan_cost(domain, steps) == 12
    cases = [
        (steps[1:], 0, "precondition (open d1) is false"),
        (steps[:3], 3, "does not reach the goal: (robot-at lab)"),
        ([Atom("fly", ("lab",))], 0, "no operator 'fly'"),
        ([Atom("move", ("d1", "hall"))], 0, "takes 3 argument"),
        ([Atom("move", ("hall", "hall", "kitchen"))], 0, "'hall' is a room, but ?d needs a door"),
        ([Atom("move", ("d9", "hall", "kitchen"))], 0, "unknown object 'd9'"),
    ]
    for bad, step, message in cases:
        with pytest.raises(InvalidPlanError, match=re.escape(message)) as e:
            simulate(domain, problem, bad)
        assert e.value.step == step


def test_excluded_grounding_is_not_applicable() -> None:
    domain, problem = rooms("open")
    move = domain.operator("move").exclude(("d1", "hall", "kitchen"))
    domain = domain.with_operators(move if o.name == "move" else o for o in domain.operators)
    steps = [Atom("open-door", ("d1", "hall", "kitchen")), Atom("move", ("d1", "hall", "kitchen"))]
    with pytest.raises(InvalidPlanError, match="excluded"):
        simulate(domain, problem, steps)


def test_an_invalid_engine_plan_becomes_an_error_result() -> None:
    domain, problem = rooms("open")
    enc = encode(domain, problem)
    raw = RawAnswer(PlanStatus.FOUND, (Atom("move", ("d1", "hall", "kitchen")),), 0.1)
    result = _result(domain, problem, "enhsp", enc, raw)
    assert result.status is PlanStatus.ERROR and "invalid in the domain" in result.message


def test_goal_true_initially_needs_no_engine(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("PATH", "")
    domain, problem = rooms("open")
    trivial = problem.with_goal(Goal(frozenset({Atom("robot-at", ("hall",))})))
    result = plan(domain, trivial)
    assert result.found and result.steps == () and result.cost == 0


def test_problem_that_does_not_fit_is_an_input_error() -> None:
    domain, problem = rooms("open")
    bad = problem.with_goal(Goal(frozenset({Atom("robot-at", ("attic",))})))
    with pytest.raises(InputError, match="unknown object 'attic'"):
        plan(domain, bad)


def test_missing_java_and_missing_enhsp_say_what_to_install(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    domain, problem = rooms("open")
    monkeypatch.setenv("PATH", "")
    with pytest.raises(PlanningError, match="Java is not on PATH"):
        plan(domain, problem)
    monkeypatch.undo()
    real = importlib.util.find_spec
    monkeypatch.setattr(
        importlib.util,
        "find_spec",
        lambda name, *a: None if name == "up_enhsp" else real(name, *a),
    )
    with pytest.raises(PlanningError, match="pip install up-enhsp"):
        plan(domain, problem)


def test_cache_keeps_definite_results_only_and_evicts_lru() -> None:
    domain, problem = rooms("open")
    cache = PlanCache(maxsize=2)
    from cdi_plan.planning.result import PlanResult

    found = PlanResult(PlanStatus.FOUND, engine="enhsp")
    cache.put("enhsp", domain, problem, PlanResult(PlanStatus.TIMEOUT))
    assert cache.get("enhsp", domain, problem) is None
    cache.put("enhsp", domain, problem, found)
    hit = cache.get("enhsp", domain, problem)
    assert hit is not None and hit.cached and hit.time < 1e-3
    assert cache.get("enhsp-opt", domain, problem) is None
    other = problem.with_init(State(problem.init.facts | {Atom("open", ("d1",))}))
    cache.put("enhsp", domain, other, found)
    cache.put("enhsp", domain, problem.with_goal(Goal()), found)
    assert cache.get("enhsp", domain, problem) is None  # least recently used, evicted
    assert cache.stats.size == 2 and cache.stats.hits == 1
    with pytest.raises(ValueError):
        PlanCache(0)


def test_cache_hit_on_the_same_large_domain_object_takes_under_a_millisecond() -> None:
    domain, problem = rooms("open")
    move = domain.operator("move")
    many = domain.with_operators(
        [*domain.operators, *(replace(move, name=f"move{i}", cost=i + 5) for i in range(1000))]
    )
    from cdi_plan.planning.result import PlanResult

    cache = PlanCache()
    cache.put("enhsp", many, problem, PlanResult(PlanStatus.FOUND))
    times = []
    for _ in range(20):
        hit = cache.get("enhsp", many, problem)
        assert hit is not None
        times.append(hit.time)
    assert sorted(times)[10] < 1e-3
    rebuilt = many.with_operators(many.operators)  # equal, not identical: still a hit
    assert cache.get("enhsp", rebuilt, problem) is not None


# -- real ENHSP ---------------------------------------------------------------------------------


@pytest.mark.java
@pytest.mark.parametrize(
    "name", ["blocksworld", "ferry", "grippers", "miconic", "rovers", "satellite", "transport"]
)
def test_enhsp_solves_fixture_problems_with_valid_plans(name: str, private_tmp: Path) -> None:
    domain = read_domain(FIXTURES / name / "domain.pddl")
    problem = read_problem(FIXTURES / name / "p01.pddl", domain)
    result = plan(domain, problem)
    assert result.status is PlanStatus.FOUND, result.message
    assert result.steps and len(result.states) == len(result.steps)
    assert simulate(domain, problem, result.steps) == result.states
    assert problem.goal.satisfied(result.states[-1])
    assert result.cost == len(result.steps) and result.engine == "enhsp" and result.time > 0
    assert leftover_tmp(private_tmp) == set()


@pytest.mark.java
def test_enhsp_opt_finds_the_cheapest_plan_and_costs_are_exact() -> None:
    domain, problem = rooms("key")
    sat = plan(domain, problem)
    opt = plan(domain, problem, engine="enhsp-opt")
    assert sat.found and opt.found
    assert opt.cost == 16 and sat.cost is not None and opt.cost <= sat.cost
    cheap = domain.with_operators(
        o.with_cost(Fraction(1, 3)) if o.name == "move" else o for o in domain.operators
    )
    again = plan(cheap, problem, engine="enhsp-opt")
    assert again.cost == Fraction(2, 3) + 2 + 3 + 1 + 2  # 2 moves, 2 opens, unlock, pick-key


@pytest.mark.java
def test_unsolvable_is_a_result() -> None:
    domain, problem = rooms("locked")
    result = plan(domain, problem)
    assert result.status is PlanStatus.UNSOLVABLE and result.cost is None and not result.steps
    bw = read_domain(FIXTURES / "blocksworld" / "domain.pddl")
    cycle = Problem.build(
        "cycle",
        "blocksworld",
        [("a", "block"), ("b", "block")],
        State(
            frozenset(Atom(p, (x,)) for p in ("ontable", "clear") for x in "ab")
            | {Atom("handempty")}
        ),
        Goal(frozenset({Atom("on", ("a", "b")), Atom("on", ("b", "a"))})),
    )
    assert plan(bw, cycle).status is PlanStatus.UNSOLVABLE


@pytest.mark.java
def test_timeout_is_a_result_and_leaves_nothing_behind(private_tmp: Path) -> None:
    domain, problem = rooms("open")
    result = plan(domain, problem, timeout=0.01)
    assert result.status is PlanStatus.TIMEOUT and "0.01" in result.message
    assert leftover_tmp(private_tmp) == set()


@pytest.mark.java
def test_cached_replan_is_fast_and_identical() -> None:
    domain, problem = rooms("key")
    planner = Planner(PlannerConfig("enhsp"), PlanCache())
    first = planner.plan(domain, problem)
    rebuilt = read_domain(ROOMS)  # an equal but distinct object hits too
    second = planner.plan(rebuilt, problem)
    assert first.found and not first.cached and second.cached
    assert second.steps == first.steps and second.states == first.states
    assert second.time < 1e-3
    changed = domain.with_operators(o.with_cost(7) for o in domain.operators)
    assert not planner.plan(changed, problem).cached


@pytest.mark.java
def test_names_are_sanitised_for_the_engine_and_mapped_back() -> None:
    domain = Domain(
        "Shop",
        types=(("Place", "object"),),
        predicates=(Signature("At", ("Place",)), Signature("Linked", ("Place", "Place"))),
        operators=(
            Operator(
                "Go_To",
                (("?from", "Place"), ("?to", "Place")),
                frozenset({Atom("At", ("?from",)), Atom("Linked", ("?from", "?to"))}),
                add=frozenset({Atom("At", ("?to",))}),
                delete=frozenset({Atom("At", ("?from",))}),
            ),
        ),
    )
    problem = Problem.build(
        "P",
        "Shop",
        [("Home", "Place"), ("Shop 1", "Place")],
        State(frozenset({Atom("At", ("Home",)), Atom("Linked", ("Home", "Shop 1"))})),
        Goal(frozenset({Atom("At", ("Shop 1",))})),
    )
    result = plan(domain, problem)
    assert result.found, result.message
    assert result.steps == (Atom("Go_To", ("Home", "Shop 1")),)


@pytest.mark.java
def test_unified_planning_engine_agrees() -> None:
    domain, problem = rooms("key")
    direct = plan(domain, problem, engine="enhsp")
    through_up = plan(domain, problem, engine="up:enhsp")
    assert through_up.status is PlanStatus.FOUND, through_up.message
    assert through_up.steps == direct.steps and through_up.engine == "up:enhsp"
    assert plan(*rooms("locked"), engine="up:enhsp").status is PlanStatus.UNSOLVABLE


@pytest.mark.java
def test_plans_agree_with_unified_planning_validator() -> None:
    from unified_planning.engines import ValidationResultStatus
    from unified_planning.io import PDDLReader
    from unified_planning.shortcuts import PlanValidator

    domain = read_domain(FIXTURES / "depots" / "domain.pddl")
    problem = read_problem(FIXTURES / "depots" / "p01.pddl", domain)
    result = plan(domain, problem)
    enc = encode(domain, problem)
    up_problem = PDDLReader().parse_problem_string(enc.domain_text, enc.problem_text)
    text = "\n".join(str(a) for a in result.steps)
    up_plan = PDDLReader().parse_plan_string(up_problem, text)
    with PlanValidator(name="sequential_plan_validator") as validator:
        assert validator.validate(up_problem, up_plan).status is ValidationResultStatus.VALID


def test_unknown_up_engine_says_what_to_install() -> None:
    domain, problem = rooms("open")
    with pytest.raises(PlanningError, match="pip install up-pyperplan"):
        plan(domain, problem, engine="pyperplan")
    with pytest.raises(PlanningError, match="knows no engine 'nosuch'"):
        plan(domain, problem, engine="up:nosuch")


@pytest.mark.java
def test_jvm_options_reach_java_and_do_not_change_the_plan() -> None:
    domain, problem = rooms("key")
    fast = plan(domain, problem, jvm_options=("-XX:TieredStopAtLevel=1",))
    assert fast.found and fast.steps == plan(domain, problem).steps
    bogus = plan(domain, problem, jvm_options=("-Xbogus",))
    assert bogus.status is PlanStatus.ERROR and "Java Virtual Machine" in bogus.message


@pytest.mark.java
def test_numeric_domain_plans_and_states_carry_exact_fluents() -> None:
    from cdi_plan.io.pddl_read import parse_domain_text, parse_problem_text
    from tests.plan.test_pddl_files import NUMERIC

    domain = parse_domain_text(NUMERIC)
    problem = parse_problem_text(
        """(define (problem trip) (:domain rover)
          (:objects a b c - place)
          (:init (at a) (link a b) (link b c) (= (charge) 5) (= (trips) 0)
                 (= (dist a b) 2) (= (dist b c) 2))
          (:goal (and (at c) (>= (charge) 6))))""",
        domain,
    )
    result = plan(domain, problem, engine="enhsp-opt")
    assert result.found, result.message
    assert result.steps == (
        Atom("go", ("a", "b")),
        Atom("recharge", ("b",)),
        Atom("go", ("b", "c")),
    )
    charge = [s.value(Atom("charge")) for s in result.states]
    assert charge == [1, Fraction(21, 2), Fraction(13, 2)]
    assert result.states[-1].value(Atom("trips")) == 2


@pytest.mark.java
def test_a_grounding_that_adds_and_deletes_an_atom_is_read_as_pddl_does() -> None:
    """ENHSP applies deletes last, PDDL adds last: move(a, a) must not be taken to leave a."""
    from cdi_plan.io.pddl_read import parse_domain_text, parse_problem_text
    from cdi_plan.planning.planner import plan as plan_fn

    domain = parse_domain_text(
        """(define (domain collide) (:requirements :strips :negative-preconditions)
        (:constants a)
        (:predicates (at ?p) (done))
        (:action move :parameters (?from ?to) :precondition (at ?from)
            :effect (and (at ?to) (not (at ?from))))
        (:action mark :parameters () :precondition (not (at a)) :effect (done)))"""
    )
    problem = parse_problem_text(
        "(define (problem p) (:domain collide) (:objects b) (:init (at a)) (:goal (done)))",
        domain,
    )
    result = plan_fn(domain, problem)
    assert result.found, result.message
    assert [str(a) for a in result.steps] == ["(move a b)", "(mark)"]
