"""Run folders: a checkpoint is replaced without ever leaving none, flushed before renames."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from cdi_rl.learning import run_folder
from cdi_rl.learning.run_folder import (
    find_checkpoint,
    holds_run,
    is_empty,
    new_checkpoint,
    recover_checkpoint,
    replace_checkpoint,
)


def _write(out: Path, step: int) -> None:
    folder = new_checkpoint(out)
    (folder / "model.zip").write_text(f"model {step}")
    (folder / "state.pt").write_text(f"state {step}")


def _step(ckpt: Path | None) -> str:
    assert ckpt is not None
    return (ckpt / "state.pt").read_text()


def test_a_new_checkpoint_replaces_the_old_one(tmp_path: Path) -> None:
    _write(tmp_path, 1)
    assert replace_checkpoint(tmp_path) == tmp_path / "checkpoint"
    _write(tmp_path, 2)
    assert _step(find_checkpoint(tmp_path)) == "state 1"  # not in place yet
    replace_checkpoint(tmp_path)
    assert _step(find_checkpoint(tmp_path)) == "state 2"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["checkpoint"]


def test_an_incomplete_checkpoint_is_not_swapped_in(tmp_path: Path) -> None:
    _write(tmp_path, 1)
    replace_checkpoint(tmp_path)
    (new_checkpoint(tmp_path) / "model.zip").write_text("cut short")
    with pytest.raises(FileNotFoundError, match="not complete"):
        replace_checkpoint(tmp_path)
    assert _step(recover_checkpoint(tmp_path)) == "state 1"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["checkpoint"]


def test_a_crash_between_the_renames_leaves_a_checkpoint(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    _write(tmp_path, 1)
    replace_checkpoint(tmp_path)
    _write(tmp_path, 2)
    renames: list[str] = []
    real = Path.rename

    def crash_on_the_second(self: Path, target: str | os.PathLike[str]) -> Path:
        renames.append(self.name)
        if len(renames) == 2:
            raise KeyboardInterrupt  # the process dies here
        return real(self, target)

    monkeypatch.setattr(Path, "rename", crash_on_the_second)
    with pytest.raises(KeyboardInterrupt):
        replace_checkpoint(tmp_path)
    monkeypatch.undo()
    assert not (tmp_path / "checkpoint").exists()  # the old one is aside, the new one beside
    assert _step(find_checkpoint(tmp_path)) == "state 1"
    assert holds_run(tmp_path, ())
    assert _step(recover_checkpoint(tmp_path)) == "state 1"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["checkpoint"]


def test_files_and_folders_are_flushed_before_the_renames(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    _write(tmp_path, 1)
    replace_checkpoint(tmp_path)
    _write(tmp_path, 2)
    events: list[str] = []
    real_sync, real_rename = run_folder.sync, Path.rename

    def sync(path: Path) -> None:
        events.append(f"sync {path.relative_to(tmp_path)}")
        real_sync(path)

    def rename(self: Path, target: str | os.PathLike[str]) -> Path:
        events.append(f"rename {self.name}")
        return real_rename(self, target)

    monkeypatch.setattr(run_folder, "sync", sync)
    monkeypatch.setattr(Path, "rename", rename)
    replace_checkpoint(tmp_path)
    first_rename = next(i for i, e in enumerate(events) if e.startswith("rename"))
    synced = set(events[:first_rename])
    assert {"sync checkpoint.tmp/model.zip", "sync checkpoint.tmp/state.pt",
            "sync checkpoint.tmp"} <= synced  # fmt: skip
    assert events[first_rename:] == ["rename checkpoint", "rename checkpoint.tmp", "sync ."]


def test_what_holds_a_run(tmp_path: Path) -> None:
    assert is_empty(tmp_path / "missing") and is_empty(tmp_path)
    (tmp_path / "notes.txt").write_text("x")
    assert not is_empty(tmp_path) and not holds_run(tmp_path)
    (tmp_path / "config.toml").write_text("")
    assert holds_run(tmp_path) and not holds_run(tmp_path, ("eval.csv",))


def test_the_checkpoint_step_is_read_without_torch(tmp_path: Path) -> None:
    import json
    import zipfile

    ckpt = tmp_path / "checkpoint"
    ckpt.mkdir()
    assert run_folder.checkpoint_step(ckpt) is None  # no model.zip
    with zipfile.ZipFile(ckpt / "model.zip", "w") as z:
        z.writestr("data", json.dumps({"num_timesteps": 1234}))
    assert run_folder.checkpoint_step(ckpt) == 1234
    (ckpt / "model.zip").write_bytes(b"not a zip")
    assert run_folder.checkpoint_step(ckpt) is None
