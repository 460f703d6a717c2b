from __future__ import annotations

import json
import os
import signal
import stat
import subprocess
import sys
from pathlib import Path

import pddl
import pytest
from click.testing import CliRunner

from cdi_plan.cli.learn_ops import main
from tests.processes import DEADLINE, holds_open, wait_until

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
        ("nan", ":1:21: NaN is not a number"),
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
    assert result.stderr.startswith(f"cdi-learn-ops: {src}{message}")
    assert result.output.count("\n") == 1 and "Traceback" not in result.output
    assert out.read_text() == "old contents"
    assert list(tmp_path.iterdir()) == [out]


def test_missing_file(tmp_path: Path) -> None:
    result = run(str(tmp_path / "nope.jsonl"))
    assert result.exit_code == 2
    missing = tmp_path / "nope.jsonl"
    assert result.stderr == (
        f"cdi-learn-ops: {missing}: cannot read the file: No such file or directory\n"
    )


def test_console_script_runs_in_a_subprocess(tmp_path: Path) -> None:
    src = tmp_path / "t.jsonl"
    src.write_text(BW + "not json\n")
    proc = subprocess.run(
        [sys.executable, "-m", "cdi_plan.cli.learn_ops", str(src)], capture_output=True, text=True
    )
    assert proc.returncode == 2
    assert proc.stderr.strip() == f"cdi-learn-ops: {src}:3:1: not valid JSON: Expecting value"
    assert proc.stdout == ""


# ---- issue 22: outputs that respect what they replace, inputs that are never destroyed


def _source(tmp_path: Path) -> Path:
    src = tmp_path / "s.jsonl"
    src.write_text(BW)
    return src


def test_an_output_that_is_the_input_is_refused(tmp_path: Path) -> None:
    src = _source(tmp_path)
    link = tmp_path / "link.jsonl"
    link.symlink_to(src)
    for out, option in [(src, "-o"), (link, "-o"), (src, "--report")]:
        res = run(str(src), option, str(out))
        assert res.exit_code == 2 and res.stdout == ""
        assert res.stderr.count("\n") == 1 and "writing it would destroy the input" in res.stderr
        assert src.read_text() == BW


def test_a_symlinked_output_writes_its_target(tmp_path: Path) -> None:
    src, target = _source(tmp_path), tmp_path / "t.pddl"
    target.write_text("old")
    (tmp_path / "l.pddl").symlink_to(target)
    res = run(str(src), "-o", str(tmp_path / "l.pddl"))
    assert res.exit_code == 0, res.output
    assert (tmp_path / "l.pddl").is_symlink() and target.read_text().startswith("(define")


def test_outputs_keep_the_mode_of_the_file_or_the_umask(tmp_path: Path) -> None:
    src, out, report = _source(tmp_path), tmp_path / "d.pddl", tmp_path / "r.json"
    out.write_text("old")
    out.chmod(0o644)
    old = os.umask(0o022)
    try:
        assert run(str(src), "-o", str(out), "--report", str(report)).exit_code == 0
    finally:
        os.umask(old)
    assert stat.S_IMODE(out.stat().st_mode) == 0o644
    assert stat.S_IMODE(report.stat().st_mode) == 0o644  # new: 0666 & ~umask, not 0600


@pytest.mark.parametrize("kind", ["fifo", "folder", "missing folder"])
def test_an_output_that_is_no_regular_file_is_refused_before_any_work(
    tmp_path: Path, kind: str
) -> None:
    src = _source(tmp_path)
    out = {"fifo": tmp_path / "fifo", "folder": tmp_path, "missing folder": tmp_path / "no" / "x"}
    if kind == "fifo":
        os.mkfifo(out[kind])
    before = sorted(p.name for p in tmp_path.iterdir())
    res = run(str(src), "-o", str(out[kind]), "--report", str(tmp_path / "r.json"))
    assert res.exit_code == 2 and res.stderr.count("\n") == 1, res.output
    why = {"fifo": "is a FIFO", "folder": "is a folder", "missing folder": "does not exist"}
    assert res.stderr.startswith(f"cdi-learn-ops: {out[kind]}: ") and why[kind] in res.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == before  # no report left behind


def test_dash_is_standard_output_for_either_output(tmp_path: Path) -> None:
    src = _source(tmp_path)
    res = run(str(src), "-o", str(tmp_path / "d.pddl"), "--report", "-")
    assert res.exit_code == 0 and json.loads(res.stdout)["transitions"] == 2
    res = run(str(src), "-o", "-")
    assert res.stdout.startswith("(define (domain learned)")


@pytest.mark.parametrize(
    ("line", "message"),
    [
        ('{"state": {"(f)": 1e400}, "next_state": {}}', ":1:19: 1e400 is out of range"),
        ('{"state": {"(f)": 1' + "0" * 500 + '}, "next_state": {}}', ":1:19: 100000000000"),
        ('{"state": [], "state": [], "next_state": []}', ":1:15: the key 'state' appears twice"),
        ('{"state": {"(p)": true, "(p)": false}, "next_state": []}', ":1:25: the key '(p)'"),
        ('{"state": ' + "[" * 100_000 + "]" * 100_000 + ', "next_state": []}', "nested too deep"),
    ],
)
def test_hostile_numbers_keys_and_nesting_exit_2(tmp_path: Path, line: str, message: str) -> None:
    src = tmp_path / "h.jsonl"
    src.write_text(line + "\n")
    res = run(str(src))
    assert res.exit_code == 2 and res.stderr.count("\n") == 1, res.output
    assert res.stderr.startswith(f"cdi-learn-ops: {src}") and message in res.stderr


def test_a_byte_order_mark_is_skipped(tmp_path: Path) -> None:
    src = tmp_path / "bom.jsonl"
    src.write_bytes(b"\xef\xbb\xbf" + BW.encode())
    plain = run("-", stdin=BW)
    assert run(str(src)).stdout == plain.stdout
    assert (
        CliRunner().invoke(main, ["-"], input=b"\xef\xbb\xbf" + BW.encode()).stdout == plain.stdout
    )


def test_a_file_that_is_not_utf8_names_its_line(tmp_path: Path) -> None:
    src = tmp_path / "bin.jsonl"
    src.write_bytes(BW.encode() + b"\xff\xfe\x00garbage\n")
    res = run(str(src))
    assert res.exit_code == 2 and res.stderr.startswith(
        f"cdi-learn-ops: {src}:3:1: not UTF-8 text: byte 0xff (invalid start byte)"
    )


def test_ctrl_c_exits_130_with_one_line_and_keeps_the_old_output(tmp_path: Path) -> None:
    src, out = tmp_path / "big.jsonl", tmp_path / "d.pddl"
    line = '{"state": {"(c)": %d}, "next_state": {"(c)": %d}, "action": "(inc)"}\n'
    src.write_text("".join(line % (i, i + 1) for i in range(400_000)))
    out.write_text("old")
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[2])}
    proc = subprocess.Popen(
        [sys.executable, "-m", "cdi_plan.cli.learn_ops", str(src), "-o", str(out)],
        stderr=subprocess.PIPE,
        text=True,
        env=env,
    )
    wait_until(lambda: holds_open(proc, tmp_path, src.name), proc, "it read the transitions")
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=DEADLINE)  # unwinding on a loaded machine
    assert proc.returncode == 130 and err == "cdi-learn-ops: interrupted\n", err
    assert out.read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["big.jsonl", "d.pddl"]
