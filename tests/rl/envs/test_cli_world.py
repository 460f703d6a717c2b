"""``cdi-world``: traces, exit codes, pictures, recordings."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
from click.testing import CliRunner

from cdi_rl.cli.world import main


def _run(*args: str) -> tuple[int, str, str]:
    result = CliRunner().invoke(main, list(args))
    return result.exit_code, result.stdout, result.stderr


def test_oracle_on_locked_renders_and_succeeds(tmp_path: Path) -> None:
    pytest.importorskip("matplotlib")
    picture = tmp_path / "out.png"
    code, out, _ = _run("--novelty", "locked", "--oracle", "--render", str(picture))
    assert code == 0, out
    assert "unlock" in out and "-(locked door)" in out and "+(open door)" in out
    assert "success: 1/1 episodes" in out
    assert picture.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_base_plan_on_a_novelty_fails_with_exit_1() -> None:
    code, out, _ = _run("--novelty", "obstacle", "--episodes", "2")
    assert code == 1
    assert out.count("FAILED at reach_drop") == 2 and "success: 0/2 episodes" in out


def test_unknown_novelty_exits_2_with_the_valid_names() -> None:
    code, _, err = _run("--novelty", "moon")
    assert code == 2
    assert "unknown novelty 'moon'" in err and "lightoff" in err


def test_bad_grid_exits_2() -> None:
    code, _, err = _run("--grid", "-1")
    assert code == 2 and "--grid" in err


def test_record_labelled(tmp_path: Path) -> None:
    path = tmp_path / "t.jsonl"
    code, _, _ = _run("--record", str(path), "--labelled", "--episodes", "3", "--fluents")
    assert code == 0
    records = [json.loads(line) for line in path.read_text().splitlines()]
    assert len(records) == 12 and {r["episode"] for r in records} == {"0", "1", "2"}


def test_module_runs_as_a_script() -> None:
    proc = subprocess.run(
        [sys.executable, "-m", "cdi_rl.cli.world", "--novelty", "lightoff", "--oracle"],
        capture_output=True, text=True, timeout=60, check=False,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    assert "light_on" in proc.stdout
