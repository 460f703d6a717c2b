from __future__ import annotations

import json
import os
import stat
from pathlib import Path

import pytest
from click.testing import CliRunner

from cdi_plan.model import FluentMap, State, parse_atom
from cdi_rl.cli.rm import main
from cdi_rl.rm.io import read_json

ROOT = Path(__file__).parent.parent.parent


def _plan_json(tmp_path: Path) -> Path:
    plan = {
        "status": "found",
        "initial_state": {"facts": ["(at can pick)"], "fluents": {"(d can)": "3/2"}},
        "steps": [
            {
                "action": "(grab can)",
                "state": {"facts": ["(grasped can)"], "fluents": {"(d can)": 0}},
            },
            {
                "action": "(put can)",
                "state": {"facts": ["(at can bin)"], "fluents": {"(d can)": 0}},
            },
        ],
    }
    path = tmp_path / "plan.json"
    path.write_text(json.dumps(plan))
    return path


def test_builds_a_machine_from_a_plan(tmp_path: Path) -> None:
    out = tmp_path / "rm.json"
    result = CliRunner().invoke(main, ["--from-plan", str(_plan_json(tmp_path)), "-o", str(out)])
    assert result.exit_code == 0, result.output
    rm = read_json(out)
    u = rm.initial
    for facts in (["(grasped can)"], ["(at can bin)"]):
        state = State(
            frozenset(parse_atom(a) for a in facts), FluentMap({parse_atom("(d can)"): 0})
        )
        u, reward = rm.step(u, state)
        assert reward > 0
    assert u in rm.accepting


@pytest.mark.parametrize(
    "text, message",
    [
        ('{"status": "timeout"}', "the plan's status is 'timeout', not 'found'"),
        ("{", "not valid JSON"),
        ('{"status": "found", "steps": []}', "not a plan written by 'cdi-plan --json'"),
    ],
)
def test_bad_plans_exit_2(tmp_path: Path, text: str, message: str) -> None:
    path = tmp_path / "plan.json"
    path.write_text(text)
    result = CliRunner().invoke(main, ["--from-plan", str(path)])
    assert result.exit_code == 2 and message in result.output


@pytest.mark.java
def test_cdi_plan_json_feeds_cdi_rm(tmp_path: Path) -> None:
    from cdi_plan.cli.plan import main as plan_main

    planned = CliRunner().invoke(
        plan_main,
        [str(ROOT / "domains/pickplace.pddl"), str(ROOT / "problems/pickplace.pddl"), "--json"],
    )
    assert planned.exit_code == 0, planned.output
    path = tmp_path / "plan.json"
    path.write_text(planned.output)
    result = CliRunner().invoke(main, ["--from-plan", str(path)])
    assert result.exit_code == 0, result.output
    assert len(json.loads(result.output)["states"]) >= 5


def _machine(tmp_path: Path) -> Path:
    out = tmp_path / "m.json"
    res = CliRunner().invoke(main, ["--from-plan", str(_plan_json(tmp_path)), "-o", str(out)])
    assert res.exit_code == 0, res.stderr
    return out


def _run(*args: str) -> tuple[int, str, str]:
    res = CliRunner().invoke(main, list(args))
    assert res.exception is None or isinstance(res.exception, SystemExit), res.exception
    return res.exit_code, res.stdout, res.stderr


def test_help_with_h_shows_defaults_and_exit_statuses() -> None:
    code, out, _ = _run("-h")
    text = " ".join(out.split())
    assert code == 0 and "[default: -]" in text and "Exit status: 0 done; 1 Graphviz" in text


def test_an_output_that_is_the_input_is_refused(tmp_path: Path) -> None:
    machine = _machine(tmp_path)
    before = machine.read_bytes()
    link = tmp_path / "link.json"
    link.symlink_to(machine)
    for out in (machine, link):
        code, stdout, stderr = _run(str(machine), "-o", str(out))
        assert (code, stdout) == (2, "")
        assert stderr == f"cdi-rm: {out}: -o is the input {machine}: writing it would destroy " \
            "the input\n"  # fmt: skip
    plan = str(tmp_path / "plan.json")
    code, _, stderr = _run("--from-plan", plan, "-o", plan)
    assert code == 2 and "-o is the input" in stderr
    assert machine.read_bytes() == before and link.is_symlink()


@pytest.mark.parametrize(
    ("content", "message"),
    [
        (b"\x89PNG\r\n\x1a\n\x00\x00", ":1:1: not UTF-8 text: byte 0x89"),
        (b'{"format": 1e400}', ":1:12: 1e400 is out of range"),
        (b'{"a": 1,\n "a": 2}', ":2:2: the key 'a' appears twice in one object"),
        (b'{"format": "cdi-reward-machine/1", "atom": []}', ": reward machine: unknown key 'atom'"),
        (b"[" * 100_000, ": not valid JSON: nested too deeply to read"),
        (
            b'{"format": "cdi-reward-machine/1", "atoms": "x"}',
            ": reward machine: 'atoms' must be a list",
        ),
        (b"", ":1:1: not valid JSON: Expecting value"),
    ],
)
def test_a_bad_machine_file_is_one_line_exit_2(
    tmp_path: Path, content: bytes, message: str
) -> None:
    path = tmp_path / "bad.json"
    path.write_bytes(content)
    code, stdout, stderr = _run(str(path))
    assert (code, stdout) == (2, "")
    assert stderr.startswith(f"cdi-rm: {path}{message}") and stderr.count("\n") == 1, stderr


@pytest.mark.parametrize("where", ["nodir/m.dot", "", "fifo"])
def test_an_output_that_cannot_be_written_is_one_line_exit_2(tmp_path: Path, where: str) -> None:
    machine = _machine(tmp_path)
    if where == "fifo":
        os.mkfifo(tmp_path / "fifo")
    target = tmp_path / where
    code, _, stderr = _run(str(machine), "-o", str(target))
    why = {"nodir/m.dot": "the folder", "": "is a folder", "fifo": "is a FIFO"}[where]
    assert code == 2 and stderr.startswith(f"cdi-rm: {target}") and why in stderr, stderr
    assert stderr.count("\n") == 1


def test_outputs_are_atomic_keep_the_mode_and_follow_links(tmp_path: Path) -> None:
    machine = _machine(tmp_path)
    real = tmp_path / "real.dot"
    real.write_text("old")
    real.chmod(0o640)
    link = tmp_path / "m.dot"
    link.symlink_to(real)
    code, stdout, _ = _run(str(machine), "-o", str(link))
    assert (code, stdout) == (0, "")
    assert link.is_symlink() and real.read_text().startswith('digraph "m" {')
    assert stat.S_IMODE(real.stat().st_mode) == 0o640
    assert sorted(p.name for p in tmp_path.iterdir() if p.name.startswith(".")) == []


def test_dot_of_a_plan_machine(tmp_path: Path) -> None:
    code, stdout, _ = _run("--from-plan", str(_plan_json(tmp_path)), "--dot")
    assert code == 0 and stdout.startswith('digraph "plan" {') and "doublecircle" in stdout


def _fake_dot(tmp_path: Path, monkeypatch: pytest.MonkeyPatch, script: str) -> None:
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    dot = bin_dir / "dot"
    dot.write_text(f"#!/bin/sh\n{script}\n")
    dot.chmod(0o755)
    monkeypatch.setenv("PATH", f"{bin_dir}{os.pathsep}{os.environ['PATH']}")


def test_png_is_drawn_by_graphviz_and_dot_goes_with_it(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    machine = _machine(tmp_path)
    _fake_dot(tmp_path, monkeypatch, 'cat > /dev/null; printf "\\211PNG-$1"')  # reads stdin only
    png = tmp_path / "m.png"
    code, stdout, _ = _run(str(machine), "--png", str(png))
    assert (code, stdout) == (0, "") and png.read_bytes() == b"\x89PNG--Tpng"
    code, stdout, _ = _run(str(machine), "--png", str(png), "--dot")
    assert code == 0 and stdout.startswith('digraph "m" {')


def test_png_without_graphviz_or_when_it_fails_exits_1(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    machine = _machine(tmp_path)
    monkeypatch.setenv("PATH", str(tmp_path / "nothing"))
    png = tmp_path / "m.png"
    png.write_bytes(b"old picture")
    code, _, stderr = _run(str(machine), "--png", str(png))
    assert code == 1 and stderr == "cdi-rm: --png needs Graphviz's 'dot' program (apt install " \
        "graphviz)\n"  # fmt: skip
    _fake_dot(tmp_path, monkeypatch, "echo 'syntax error in line 1' >&2; exit 1")
    code, _, stderr = _run(str(machine), "--png", str(png))
    assert code == 1 and stderr == "cdi-rm: Graphviz's dot failed: syntax error in line 1\n"
    assert png.read_bytes() == b"old picture"
