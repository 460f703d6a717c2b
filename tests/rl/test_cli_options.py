"""What the learning commands share: config precedence, progress only where it can be seen."""

from __future__ import annotations

import io
import os
import sys
from pathlib import Path

import pytest
from click.testing import CliRunner

from cdi_rl.cli.options import progress_stream, read_config
from cdi_rl.learning import progress
from cdi_rl.learning.progress import StepBar


def test_options_win_over_the_file_which_wins_over_the_fallback(tmp_path: Path) -> None:
    cfg = tmp_path / "c.toml"
    cfg.write_text("steps = 500\nseed = 4\n", encoding="utf-8")
    assert read_config(None, {}, {"steps": 100_000}).steps == 100_000
    assert read_config(str(cfg), {}, {"steps": 100_000}).steps == 500
    assert read_config(str(cfg), {"steps": 7}, {"steps": 100_000}).steps == 7
    assert read_config(str(cfg), {"novelty": "hole"}).task.novelty == "hole"
    assert read_config(str(cfg), {}).seed == 4


def test_progress_goes_to_a_terminal_only_and_never_with_no_progress(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    assert progress_stream(False) is None  # standard error is not a terminal here
    monkeypatch.setattr(sys.stderr, "isatty", lambda: True, raising=False)
    assert progress_stream(False) is sys.stderr
    assert progress_stream(True) is None


class _Terminal(io.StringIO):
    def fileno(self) -> int:
        return 2


def test_the_progress_line_fits_the_terminal(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(progress.os, "get_terminal_size", lambda fd: os.terminal_size((60, 24)))
    stream = _Terminal()
    StepBar(stream, 1000).draw(500, 85.0, 0.4, "plan " + "x" * 200)
    line = stream.getvalue()
    assert line.startswith("\r[###############") and len(line) == 1 + 59
    plain = io.StringIO()  # not a terminal: the widest line
    StepBar(plain, 1000).draw(500, 85.0, None, "x" * 300)
    assert len(plain.getvalue()) == 1 + progress.WIDTH


@pytest.mark.parametrize("name", ["train", "adapt", "experiment"])
def test_an_empty_out_is_refused_not_taken_for_the_default(tmp_path: Path, name: str) -> None:
    import importlib

    command = importlib.import_module(f"cdi_rl.cli.{name}").main
    args = [str(tmp_path / "x.toml")] if name == "experiment" else []
    res = CliRunner().invoke(command, [*args, "--out", ""])
    assert res.exit_code == 2 and res.stderr == (
        f"cdi-{name}: invalid value for '--out': an empty name is not a folder (see cdi-{name} "
        "--help)\n"
    )
