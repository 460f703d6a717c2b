"""The README's examples of the planning commands run as written, in a copy of the files."""

from __future__ import annotations

import os
import re
import shutil
import stat
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
README = (ROOT / "README.md").read_text(encoding="utf-8")
COMMANDS = {
    "cdi-learn-ops": "cdi_plan.cli.learn_ops",
    "cdi-walk": "cdi_plan.cli.walk",
    "cdi-eval": "cdi_plan.cli.evaluate",
    "cdi-plan": "cdi_plan.cli.plan",
}
ISSUE_22_EXAMPLE = (
    "cdi-learn-ops data/blocksworld.jsonl -o learned.pddl && "
    "cdi-plan learned.pddl problems/blocksworld-p01.pddl"
)


def _examples() -> list[str]:
    """Return every line of the README's bash blocks that runs one of the planning commands."""
    blocks = re.findall(r"```bash\n(.*?)```", README, re.DOTALL)
    lines = [line.strip() for block in blocks for line in block.splitlines()]
    return [line for line in lines if line.split(" ", 1)[0] in COMMANDS]


def _workspace(tmp_path: Path) -> dict[str, str]:
    """Copy the shipped files; put scripts named as the commands, running this checkout, first."""
    for folder in ("data", "domains", "problems"):
        shutil.copytree(ROOT / folder, tmp_path / folder)
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    for name, module in COMMANDS.items():
        script = bin_dir / name
        script.write_text(f'#!/bin/sh\nexec "{sys.executable}" -m {module} "$@"\n')
        script.chmod(script.stat().st_mode | stat.S_IXUSR)
    path = f"{bin_dir}{os.pathsep}{os.environ.get('PATH', '')}"
    return {**os.environ, "PATH": path, "PYTHONPATH": str(ROOT)}


def test_the_readme_shows_every_planning_command() -> None:
    assert {line.split(" ", 1)[0] for line in _examples()} == set(COMMANDS)


@pytest.mark.java
def test_readme_examples_run_as_written(tmp_path: Path) -> None:
    env = _workspace(tmp_path)
    for line in [*_examples(), ISSUE_22_EXAMPLE]:
        proc = subprocess.run(
            ["bash", "-c", line], cwd=tmp_path, env=env, capture_output=True, text=True
        )
        assert proc.returncode == 0, (line, proc.stdout[-500:], proc.stderr[-500:])
        assert "Traceback" not in proc.stderr, line
    assert (tmp_path / "learned.pddl").read_text().startswith("(define (domain learned)")
    assert len((tmp_path / "walk.jsonl").read_text().splitlines()) == 400


def test_readme_python_example_runs(tmp_path: Path) -> None:
    (code,) = re.findall(r"```python\n(.*?)```", README, re.DOTALL)
    env = _workspace(tmp_path)
    proc = subprocess.run(
        [sys.executable, "-c", code], cwd=tmp_path, env=env, capture_output=True, text=True
    )
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.startswith("(define (domain learned)")
