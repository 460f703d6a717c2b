from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pddl
import pytest
from click.testing import CliRunner

from cdi_plan.cli.learn_ops import main

BW = (
    '{"state": ["(ontable a)", "(clear a)", "(handempty)"], "next_state": ["(holding a)"],'
    ' "action": "(pick-up a)", "objects": {"a": "block"}, "cost": 4}\n'
    '{"state": ["(holding a)", "(clear b)", "(ontable b)"], "next_state": ["(on a b)",'
    ' "(clear a)", "(handempty)", "(ontable b)"], "action": "stack(a,b)",'
    ' "objects": {"b": "block"}, "cost": 2}\n'
)


def run(*args: str, stdin: str | None = None):
    return CliRunner().invoke(main, list(args), input=stdin)


def test_learns_a_domain_file_and_report(tmp_path: Path) -> None:
    src = tmp_path / "t.jsonl"
    src.write_text(BW)
    out, report = tmp_path / "d.pddl", tmp_path / "r.json"
    result = run(str(src), "-o", str(out), "--report", str(report))
    assert result.exit_code == 0, result.output
    domain = pddl.parse_domain(str(out))
    assert {a.name for a in domain.actions} == {"pick-up", "stack"}
    data = json.loads(report.read_text())
    assert [(o["name"], o["support"], o["cost"]) for o in data["operators"]] == [
        ("pick-up", 1, 4),
        ("stack", 1, 2),
    ]
    assert data["transitions"] == 2


def test_stdin_and_stdout_are_deterministic() -> None:
    first, second = run("-", stdin=BW), run("-", stdin=BW)
    assert first.exit_code == 0 and first.output == second.output
    assert first.output.startswith("(define (domain learned)")


def test_effects_mode_names_operators_after_effects() -> None:
    result = run("-", "--mode", "effects", stdin=BW)
    assert "(:action holding-not-clear-handempty-ontable" in result.output


@pytest.mark.parametrize(
    "name, message",
    [
        ("missing-next-state", ":2: 'next_state' is missing"),
        ("malformed-json", ":1:65: not valid JSON: Expecting ',' delimiter"),
        ("arity-conflict", ":2: (p a b) has 2 argument(s) but 'p' had 1 earlier"),
        ("type-conflict", ":2: object 'a' is declared of type 'table' but earlier of type 'block'"),
        ("boolean-and-numeric", ":1: (p a) is numeric here but boolean earlier"),
        ("nan", ":1: NaN is not a number"),
        ("empty", ":1: the file holds no transitions"),
        ("action-arity", ":2: action (go a b) has 2 argument(s) but 'go' had 1 earlier"),
        ("failure-without-action", ":1: a failed transition ('success': false) needs its 'action'"),
    ],
)
def test_bad_input_exits_2_with_one_line_and_keeps_the_old_output(
    fixtures, tmp_path: Path, name: str, message: str
) -> None:
    src = fixtures / "transitions" / "bad" / f"{name}.jsonl"
    out = tmp_path / "domain.pddl"
    out.write_text("old contents")
    result = run(str(src), "-o", str(out))
    assert result.exit_code == 2
    assert result.output == f"{src}{message}" + result.output[len(f"{src}{message}") :]
    assert result.output.count("\n") == 1 and "Traceback" not in result.output
    assert out.read_text() == "old contents"
    assert list(tmp_path.iterdir()) == [out]


def test_missing_file(tmp_path: Path) -> None:
    result = run(str(tmp_path / "nope.jsonl"))
    assert result.exit_code == 2
    assert (
        result.output.strip()
        == f"{tmp_path / 'nope.jsonl'}: cannot read the file: No such file or directory"
    )


def test_console_script_runs_in_a_subprocess(tmp_path: Path) -> None:
    src = tmp_path / "t.jsonl"
    src.write_text(BW + "not json\n")
    proc = subprocess.run(
        [sys.executable, "-m", "cdi_plan.cli.learn_ops", str(src)], capture_output=True, text=True
    )
    assert proc.returncode == 2
    assert proc.stderr.strip() == f"{src}:3:1: not valid JSON: Expecting value"
    assert proc.stdout == ""
