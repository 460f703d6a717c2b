from __future__ import annotations

import importlib.util
import json
import os
import signal
import subprocess
import sys
import types
from pathlib import Path

import pytest
from click.testing import CliRunner

from cdi_plan.cli.plan import main
from cdi_plan.io.pddl_read import read_domain, read_problem
from cdi_plan.model import parse_atom
from cdi_plan.planning.validate import simulate

ROOT = Path(__file__).resolve().parents[2]
DOMAIN = str(ROOT / "domains" / "rooms.pddl")


def problem(name: str) -> str:
    return str(ROOT / "problems" / f"rooms-{name}.pddl")


def run(*args: str) -> tuple[int, str, str]:
    result = CliRunner().invoke(main, list(args))
    assert result.exception is None or isinstance(result.exception, SystemExit), result.exception
    return result.exit_code, result.stdout, result.stderr


@pytest.mark.java
def test_found_prints_one_action_per_line_then_the_cost() -> None:
    code, out, err = run(DOMAIN, problem("key"), "--planner", "enhsp-opt")
    assert code == 0 and err == ""
    lines = out.splitlines()
    assert len(lines) == 7 and lines[-1] == "; cost = 16 (6 steps)"
    domain = read_domain(DOMAIN)
    states = simulate(
        domain, read_problem(problem("key"), domain), [parse_atom(x) for x in lines[:-1]]
    )
    assert len(states) == 6  # the printed plan is valid and reaches the goal


@pytest.mark.java
def test_json_has_every_state_and_the_initial_one() -> None:
    code, out, _ = run(DOMAIN, problem("open"), "--json")
    assert code == 0
    data = json.loads(out)
    assert data["status"] == "found" and data["cost"] == 12 and data["engine"] == "enhsp"
    assert "(robot-at hall)" in data["initial_state"]["facts"]
    steps = data["steps"]
    assert [s["action"] for s in steps][-1] == "(move d2 kitchen lab)"
    assert "(robot-at lab)" in steps[-1]["state"]["facts"]
    assert "(robot-at kitchen)" not in steps[-1]["state"]["facts"]
    assert "(open d1)" in steps[0]["state"]["facts"]


@pytest.mark.java
def test_unsolvable_exits_1_with_one_line() -> None:
    code, out, err = run(DOMAIN, problem("locked"))
    assert (code, out) == (1, "")
    assert err.count("\n") == 1 and err.startswith("cdi-plan: unsolvable: ")


@pytest.mark.java
def test_unsolvable_json_still_reports() -> None:
    code, out, _ = run(DOMAIN, problem("locked"), "--json")
    assert code == 1 and json.loads(out)["status"] == "unsolvable"


@pytest.mark.java
def test_timeout_exits_3() -> None:
    code, _, err = run(DOMAIN, problem("open"), "--timeout", "0.01")
    assert code == 3 and err.startswith("cdi-plan: timeout: ") and err.count("\n") == 1


def test_syntax_error_exits_2_with_file_line_column(tmp_path: Path) -> None:
    bad = tmp_path / "bad.pddl"
    text = Path(problem("open")).read_text().replace("(robot-at hall)", "(robot-at hall")
    bad.write_text(text)
    code, out, err = run(DOMAIN, str(bad))
    assert code == 2 and out == ""
    assert err.startswith(f"cdi-plan: {bad}:") and err.count("\n") == 1
    line, column = err.split(":")[2:4]
    assert line.isdigit() and column.isdigit()


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        ("(robot-at hall)", "(robot-at attic)", "unknown object 'attic'"),
        ("(handempty)", "(hands-free)", "predicate 'hands-free'"),
        ("d1 d2 - door", "d1 d2 - portal", "type 'portal'"),
        ("(:goal (robot-at lab))", "(:goal (robot-at cellar))", "unknown object 'cellar'"),
    ],
)
def test_problem_that_does_not_fit_the_domain_exits_2(
    tmp_path: Path, old: str, new: str, message: str
) -> None:
    text = Path(problem("open")).read_text()
    assert old in text
    bad = tmp_path / "p.pddl"
    bad.write_text(text.replace(old, new))
    code, _, err = run(DOMAIN, str(bad))
    assert code == 2 and message in err and err.startswith(f"cdi-plan: {bad}:")


def test_missing_file_exits_2() -> None:
    code, _, err = run(DOMAIN, "/nonexistent/p.pddl")
    assert code == 2 and "/nonexistent/p.pddl: cannot read the file" in err


def test_no_java_exits_2(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("PATH", "")
    code, _, err = run(DOMAIN, problem("open"))
    assert code == 2 and "Java is not on PATH" in err


def test_missing_up_enhsp_says_what_to_install(monkeypatch: pytest.MonkeyPatch) -> None:
    real = importlib.util.find_spec
    monkeypatch.setattr(
        importlib.util,
        "find_spec",
        lambda name, *a: None if name == "up_enhsp" else real(name, *a),
    )
    code, _, err = run(DOMAIN, problem("open"))
    assert code == 2 and "pip install up-enhsp" in err


def test_uninstalled_unified_planning_engine_exits_2() -> None:
    code, _, err = run(DOMAIN, problem("open"), "--planner", "fast-downward")
    assert code == 2 and "pip install up-fast-downward" in err


@pytest.mark.parametrize("timeout", ["0", "-1", "inf", "nan", "1e30", "soon"])
def test_bad_timeout_is_a_one_line_usage_error(timeout: str) -> None:
    code, out, err = run(DOMAIN, problem("open"), "--timeout", timeout)
    assert (code, out) == (2, "")
    assert err == (
        f"cdi-plan: invalid value for '--timeout': {timeout!r} is not a number of seconds in "
        "(0, 1e+07] (see cdi-plan --help)\n"
    )


def test_unified_planning_enhsp_without_java_exits_2_with_one_line(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    pytest.importorskip("up_enhsp")
    monkeypatch.setenv("PATH", "")
    code, out, err = run(DOMAIN, problem("open"), "--planner", "up:enhsp")
    assert (code, out) == (2, "")
    assert err.startswith("cdi-plan: Java is not on PATH") and err.count("\n") == 1


@pytest.mark.java
def test_as_a_subprocess_no_traceback_ever() -> None:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    cases = [
        ([DOMAIN, problem("open")], 0),
        ([DOMAIN, problem("locked")], 1),
        ([DOMAIN, str(ROOT / "problems" / "pickplace.pddl")], 2),  # another domain's problem
    ]
    for args, expected in cases:
        proc = subprocess.run(
            [sys.executable, "-m", "cdi_plan.cli.plan", *args],
            capture_output=True,
            text=True,
            env=env,
            cwd=ROOT,
        )
        assert proc.returncode == expected, proc.stderr
        assert "Traceback" not in proc.stderr


@pytest.mark.java
def test_engine_crash_exits_2_with_one_line() -> None:
    code, out, err = run(DOMAIN, problem("open"), "--jvm-option=-Xbogus")
    assert (code, out) == (2, "")
    assert err.startswith("cdi-plan: error: ENHSP ended without a plan") and err.count("\n") == 1


class _Early:
    cancelled = False

    def cancel(self) -> None:
        self.cancelled = True


class _Importing(types.ModuleType):
    """A ``plan_command`` whose import is cut short by a signal."""

    def __init__(self, signum: int) -> None:
        super().__init__("cdi_plan.cli.plan_command")
        self.signum = signum

    def __getattr__(self, name: str) -> object:
        if self.signum == signal.SIGINT:
            raise KeyboardInterrupt
        os.kill(os.getpid(), self.signum)  # the handler cdi-plan installed raises at once
        raise AssertionError("SIGTERM did not stop the import")


@pytest.mark.parametrize(
    ("sig", "code", "line"),
    [
        (signal.SIGINT, 130, "cdi-plan: interrupted\n"),
        (signal.SIGTERM, 143, "cdi-plan: terminated\n"),
    ],
)
def test_a_signal_while_the_early_jvm_starts_is_one_line_and_stops_it(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str], sig: int, code: int,
    line: str,
) -> None:  # fmt: skip
    import cdi_plan.planning.early as early_module
    from cdi_plan.cli import plan as plan_cli

    early = _Early()
    monkeypatch.setattr(early_module, "start_from_argv", lambda args: early)
    monkeypatch.setitem(sys.modules, "cdi_plan.cli.plan_command", _Importing(sig))
    monkeypatch.setattr(sys, "argv", ["cdi-plan", "d.pddl", "p.pddl"])
    before = signal.getsignal(signal.SIGTERM)
    with pytest.raises(SystemExit) as info:
        plan_cli.run()
    assert (info.value.code, capsys.readouterr().err) == (code, line)
    assert early.cancelled and signal.getsignal(signal.SIGTERM) is before
