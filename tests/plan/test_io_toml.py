"""TOML files: errors name the file, line and column; a key's line is found for later errors."""

from __future__ import annotations

from pathlib import Path

import pytest

from cdi_plan.exceptions import InputError
from cdi_plan.io.files import read_utf8
from cdi_plan.io.toml import key_line, read_toml


def _toml(tmp_path: Path, data: bytes) -> Path:
    path = tmp_path / "c.toml"
    path.write_bytes(data)
    return path


def test_reads_tables_and_text_and_skips_a_bom(tmp_path: Path) -> None:
    path = _toml(tmp_path, b"\xef\xbb\xbfsteps = 3\n[sac]\ntau = 0.5\n")
    data, text = read_toml(path)
    assert data == {"steps": 3, "sac": {"tau": 0.5}} and text.startswith("steps")


@pytest.mark.parametrize(
    ("data", "where", "message"),
    [
        (b"a = 1\nb = \xe9t\xe9\n", ":2:5:", "not UTF-8 text: byte 0xe9 (invalid continuation"),
        (b"a = 1\n[x]\n[x]\n", ":3:3:", "not valid TOML: Cannot declare ('x',) twice"),
        (b"a = 1\nb = [1,\n", ":3:1:", "not valid TOML: Invalid value at the end of the file"),
        (b"a = " + b"[" * 100_000, ":", "not valid TOML: nested too deeply to read"),
    ],
)
def test_errors_are_located(tmp_path: Path, data: bytes, where: str, message: str) -> None:
    path = _toml(tmp_path, data)
    with pytest.raises(InputError) as info:
        read_toml(path)
    assert str(info.value).startswith(f"{path}{where} {message}"), str(info.value)


def test_a_missing_file(tmp_path: Path) -> None:
    with pytest.raises(InputError, match=r"none\.toml: cannot read the file: No such file"):
        read_toml(tmp_path / "none.toml")
    with pytest.raises(InputError, match="cannot read the file: Is a directory"):
        read_utf8(tmp_path)


TEXT = """steps = 10
[icm]
learning_rate = 1
[sac]   # SAC
batch_size = 3
learning_rate = -1
rewards.shaping = "x"
task = { horizon = 0 }
"""


@pytest.mark.parametrize(
    ("message", "line"),
    [
        ("sac.learning_rate must be positive", 6),
        ("'icm.learning_rate' must be a finite number", 3),
        ("unknown key 'sac.batch_size'", 5),
        ("'sac' must be a table", 4),
        ("'sac.rewards.shaping' must be one of", 7),
        ("'sac.task.horizon' must be positive", 8),
        ("unknown key 'stepz'", None),
        ("steps must be positive", None),
    ],
)
def test_key_line(message: str, line: int | None) -> None:
    assert key_line(TEXT, message) == line
