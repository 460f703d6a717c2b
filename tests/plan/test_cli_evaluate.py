"""cdi-eval: syntactic scores (classical + numeric), with --problems the solving ratio too."""

from __future__ import annotations

import json
import re
import shutil
import sys
from pathlib import Path

import pytest
from click.testing import CliRunner

from cdi_plan.cli import evaluate as cli
from cdi_plan.cli.evaluate import main, problem_files
from cdi_plan.evaluate import evaluate_files
from cdi_plan.exceptions import InputError

FIXTURES = Path(__file__).parents[1] / "fixtures"
FIX = FIXTURES / "evaluate" / "counters"
BW = FIXTURES / "domains" / "blocksworld" / "domain.pddl"
BW_LEARNED = FIXTURES / "evaluate" / "blocksworld-learned.pddl"
STATUSES = ("valid", "invalid", "unsolvable", "timeout", "error")
TRUE = FIX / "true.pddl"
PROBLEMS = FIX / "problems"


def _fake_report(statuses: list[str]) -> object:
    from cdi_plan.planning.result import PlanResult, PlanStatus
    from cdi_plan.planning.solving import ProblemResult, SolvingReport

    plan = {
        "valid": PlanStatus.FOUND,
        "invalid": PlanStatus.FOUND,
        "unsolvable": PlanStatus.UNSOLVABLE,
        "timeout": PlanStatus.TIMEOUT,
        "error": PlanStatus.ERROR,
    }
    results = tuple(
        ProblemResult(
            f"p{i}.pddl",
            PlanResult(plan[s], message="" if plan[s] is PlanStatus.FOUND else f"why {s}"),
            f"why {s}" if s == "invalid" else None,
        )
        for i, s in enumerate(statuses)
    )
    return SolvingReport("fake", results)


@pytest.fixture
def fake_solver(monkeypatch: pytest.MonkeyPatch) -> list[tuple[str, ...]]:
    """Replace the planner by a report with one problem of each status; record the calls."""
    pytest.importorskip("unified_planning")
    calls: list[tuple[str, ...]] = []

    def solve(learned: str, true: str, problems: list[Path], planner: str, timeout: float, done):
        calls.append((learned, true, *(p.name for p in problems), planner, str(timeout)))
        report = _fake_report(list(STATUSES))
        for result in report.results:
            done(result)
        return report

    monkeypatch.setattr(cli, "_solve", solve)
    return calls


def _invoke(*args: str) -> object:
    return CliRunner().invoke(main, list(args))


def test_table_has_numeric_columns_and_solving_counts(fake_solver: list[tuple[str, ...]]) -> None:
    learned = FIX / "learned-wrong.pddl"
    res = _invoke(str(learned), str(TRUE), "--problems", str(PROBLEMS), "-v", "--timeout", "5")
    assert res.exit_code == 0, res.output
    lines = res.stdout.splitlines()
    assert "num-pre P/R" in lines[0] and "num-eff P/R" in lines[0]
    increment = next(line for line in lines if line.startswith("increment"))
    assert increment.split()[1:3] == ["0.00", "0.00"]
    assert "    + num-eff (value ?c) := (value ?c) + 2" in lines
    assert "    - num-pre -(max_int) + (value ?c) + 1 <= 0" in lines
    assert lines[-1] == (
        "solving ratio 1/5 with fake (1 valid, 1 invalid, 1 unsolvable, 1 timeout, 1 error)"
    )
    # the domain file in the problems folder is skipped
    assert fake_solver == [(str(learned), str(TRUE), "p1.pddl", "p2.pddl", "enhsp", "5.0")]


def test_json_holds_both_parts(fake_solver: list[tuple[str, ...]]) -> None:
    learned = FIX / "learned-equivalent.pddl"
    res = _invoke(str(learned), str(TRUE), "--problems", str(PROBLEMS), "--json")
    assert res.exit_code == 0, res.output
    data = json.loads(res.stdout)
    assert data["syntactic"] == json.loads(json.dumps(evaluate_files(learned, TRUE).to_json()))
    assert data["syntactic"]["precision"] == data["syntactic"]["recall"] == 1.0
    assert data["syntactic"]["categories"]["num_eff"] == {"precision": 1.0, "recall": 1.0}
    assert data["solving"]["counts"] == dict.fromkeys(STATUSES, 1)
    assert data["solving"]["solving_ratio"] == 0.2
    assert [r["status"] for r in data["solving"]["results"]] == list(STATUSES)


def test_counts() -> None:
    pytest.importorskip("unified_planning")
    report = _fake_report(["valid", "valid", "timeout", "error"])
    assert report.counts() == {  # type: ignore[attr-defined]
        "valid": 2,
        "invalid": 0,
        "unsolvable": 0,
        "timeout": 1,
        "error": 1,
    }


def test_problem_files_skip_domains(tmp_path: Path) -> None:
    assert [p.name for p in problem_files(str(PROBLEMS))] == ["p1.pddl", "p2.pddl"]
    assert problem_files(str(PROBLEMS / "p2.pddl")) == [PROBLEMS / "p2.pddl"]
    with pytest.raises(InputError, match=r"domain\.pddl: defines a domain, not a problem"):
        problem_files(str(PROBLEMS / "domain.pddl"))
    with pytest.raises(InputError, match="no problem files"):
        problem_files(str(tmp_path))
    with pytest.raises(InputError, match="no such file or folder"):
        problem_files(str(tmp_path / "nope"))


def _bad_cases(tmp_path: Path) -> list[tuple[list[str], str]]:
    bad_domain = tmp_path / "bad.pddl"
    bad_domain.write_text("(define (domain d)\n (:action a :parameters (?x) (:effect")
    empty = tmp_path / "empty"
    empty.mkdir()
    bad_problems = tmp_path / "badp"
    bad_problems.mkdir()
    (bad_problems / "p1.pddl").write_text("(define (problem p) (:domain counters)\n (:init (")
    return [
        (
            [str(tmp_path / "nope.pddl"), str(TRUE), "--problems", str(PROBLEMS)],
            r"^cdi-eval: \S+nope\.pddl: cannot read the file: No such file or directory$",
        ),
        (
            [str(bad_domain), str(TRUE), "--problems", str(PROBLEMS)],
            r"^cdi-eval: \S+bad\.pddl:2:\d+: ",
        ),
        (
            [str(TRUE), str(bad_domain), "--problems", str(PROBLEMS)],
            r"^cdi-eval: \S+bad\.pddl:2:\d+: ",
        ),
        (
            [str(TRUE), str(TRUE), "--problems", str(empty)],
            r"^cdi-eval: \S+empty: no problem files",
        ),
        (
            [str(TRUE), str(TRUE), "--problems", str(bad_problems)],
            r"^cdi-eval: \S+badp/p1\.pddl:\d+",
        ),
    ]


def test_bad_input_exits_2_with_one_line(tmp_path: Path) -> None:
    pytest.importorskip("unified_planning")
    limit = getattr(sys, "tracebacklimit", None)
    empty = tmp_path / "empty.pddl"
    empty.write_text("")
    cases = [
        *_bad_cases(tmp_path),
        ([str(empty), str(TRUE)], r"^cdi-eval: \S+empty\.pddl(:1:1)?: unexp"),
    ]
    for args, pattern in cases:
        res = _invoke(*args)
        assert res.exit_code == 2, (args, res.output)
        assert res.stdout == "" and len(res.stderr.splitlines()) == 1, res.stderr
        assert re.match(pattern, res.stderr.strip()), (pattern, res.stderr)
    assert getattr(sys, "tracebacklimit", None) == limit  # pddl's failed parses leave it at 0


def test_without_problems_only_the_syntactic_scores() -> None:
    res = _invoke(str(BW_LEARNED), str(BW), "-v")
    assert res.exit_code == 0, res.output
    lines = res.stdout.splitlines()
    assert "num-pre P/R" not in lines[0]  # a classical domain: the four classical columns
    assert lines[-2].split()[:3] == ["mean", "0.90", "0.68"]
    assert "unstack (missing)" in res.stdout and "noop" in lines[-1]
    assert "    - del (handempty)" in lines
    data = json.loads(_invoke(str(BW_LEARNED), str(BW), "--json").stdout)
    assert data == {"syntactic": json.loads(json.dumps(evaluate_files(BW_LEARNED, BW).to_json()))}
    assert data["syntactic"]["categories"]["neg_pre"]["precision"] == 0.75


def test_every_problem_in_error_exits_1(monkeypatch: pytest.MonkeyPatch) -> None:
    pytest.importorskip("unified_planning")
    monkeypatch.setattr(cli, "_solve", lambda *a: _fake_report(["error", "error"]))
    res = _invoke(str(TRUE), str(TRUE), "--problems", str(PROBLEMS))
    assert res.exit_code == 1
    assert res.stdout.splitlines()[-1].startswith("solving ratio 0/2")
    assert res.stderr == "cdi-eval: no problem could be planned: why error\n"


# ---- real ENHSP runs


def _enhsp() -> None:
    pytest.importorskip("up_enhsp")
    if shutil.which("java") is None:
        pytest.skip("needs Java 17")


@pytest.mark.java
@pytest.mark.parametrize(
    ("learned", "status"),
    [
        ("learned-equivalent.pddl", "valid"),
        ("learned-wrong.pddl", "invalid"),
        ("learned-stuck.pddl", "unsolvable"),
        ("learned-nomax.pddl", "error"),
    ],
)
def test_enhsp_statuses(learned: str, status: str) -> None:
    _enhsp()
    res = _invoke(str(FIX / learned), str(TRUE), "--problems", str(PROBLEMS), "--json")
    assert res.exit_code == (1 if status == "error" else 0), res.output
    solving = json.loads(res.stdout)["solving"]
    assert solving["counts"][status] == 2, solving
    assert solving["solving_ratio"] == (1.0 if status == "valid" else 0.0)


@pytest.mark.java
def test_true_domain_solves_its_problems_in_the_table() -> None:
    _enhsp()
    res = _invoke(str(TRUE), str(TRUE), "--problems", str(PROBLEMS), "--timeout", "30")
    assert res.exit_code == 0, res.output
    assert res.stdout.splitlines()[-1].startswith("solving ratio 2/2 with enhsp (2 valid,")


# ---- issue 22: options refused at once, a missing planner or Java is bad input


@pytest.mark.parametrize("timeout", ["inf", "nan", "0", "1e30"])
def test_a_bad_timeout_is_refused_before_anything_runs(timeout: str) -> None:
    res = _invoke(str(TRUE), str(TRUE), "--problems", str(PROBLEMS), "--timeout", timeout)
    assert res.exit_code == 2 and res.stdout == ""
    assert res.stderr.startswith("cdi-eval: invalid value for '--timeout'")
    assert res.stderr.count("\n") == 1


def test_no_java_exits_2_before_any_problem(monkeypatch: pytest.MonkeyPatch) -> None:
    pytest.importorskip("up_enhsp")
    monkeypatch.setenv("PATH", "")
    res = _invoke(str(TRUE), str(TRUE), "--problems", str(PROBLEMS))
    assert res.exit_code == 2 and res.stdout == ""
    assert res.stderr.startswith("cdi-eval: Java is not on PATH") and res.stderr.count("\n") == 1


def test_an_engine_that_is_not_installed_exits_2() -> None:
    pytest.importorskip("unified_planning")
    res = _invoke(str(TRUE), str(TRUE), "--problems", str(PROBLEMS), "--planner", "nope")
    assert (
        res.exit_code == 2 and res.stderr == "cdi-eval: unified-planning knows no engine 'nope'\n"
    )


def test_a_domain_cdi_plan_refuses_is_refused_here_with_the_same_message(tmp_path: Path) -> None:
    from cdi_plan.cli.plan import main as plan

    bad = tmp_path / "learned.pddl"
    bad.write_text(TRUE.read_text().replace("(value ?c)", "(value ?c ?c)", 1))
    evaluated = _invoke(str(bad), str(TRUE))
    planned = CliRunner().invoke(plan, [str(bad), str(PROBLEMS / "p1.pddl")])
    assert evaluated.exit_code == planned.exit_code == 2
    why = evaluated.stderr.removeprefix("cdi-eval: ")
    assert why == planned.stderr.removeprefix("cdi-plan: ") and "takes 1" in why, why
