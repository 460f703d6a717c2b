"""Run folders on disk: whether one holds a run, and checkpoints that are never lost.

No torch here, so that a command checks its folder before it imports the learning stack.

A checkpoint is a folder whose ``state.pt`` is written last. A new one is written beside the
old (into :func:`new_checkpoint`, ``checkpoint.tmp/``); :func:`replace_checkpoint` flushes it to
disk, moves the old one aside (``checkpoint.old/``), renames the new one into place, flushes the
run folder and only then removes the old one. At every moment a complete checkpoint is on disk:
:func:`find_checkpoint` finds it, even after a crash between the two renames (then the old one).
"""

from __future__ import annotations

import json
import shutil
import zipfile
from collections.abc import Iterable
from pathlib import Path

from cdi_plan.io.files import sync

__all__ = [
    "ADAPT_MARKS",
    "CHECKPOINT",
    "MARK",
    "TRAIN_MARKS",
    "checkpoint_step",
    "clear",
    "find_checkpoint",
    "holds_run",
    "is_empty",
    "new_checkpoint",
    "recover_checkpoint",
    "replace_checkpoint",
]

TRAIN_MARKS = ("config.toml", "eval.csv")
"""Files that mark a folder as holding a ``cdi-train`` run (a checkpoint does too)."""
ADAPT_MARKS = ("config.toml", "adapt.json")
"""Files that mark a folder as holding a ``cdi-adapt`` run."""
CHECKPOINT = "checkpoint"
"""The checkpoint folder of a run folder."""
MARK = "state.pt"
"""The file written last into a checkpoint: it marks the checkpoint complete."""
_NEW, _OLD = f"{CHECKPOINT}.tmp", f"{CHECKPOINT}.old"


def is_empty(out: Path) -> bool:
    """Return whether ``out`` is missing or an empty folder."""
    return not out.exists() or (out.is_dir() and not any(out.iterdir()))


def holds_run(out: Path, marks: Iterable[str] = ("config.toml",)) -> bool:
    """Return whether ``out`` holds a run: one of ``marks``, or a checkpoint, is there."""
    return any((out / m).exists() for m in marks) or find_checkpoint(out) is not None


def find_checkpoint(out: Path) -> Path | None:
    """Return the complete checkpoint of run folder ``out``, or ``None``.

    ``checkpoint/``, else ``checkpoint.old/`` (left by a crash between the renames of
    :func:`replace_checkpoint`); ``checkpoint.tmp/`` is never trusted: a crash may have cut
    it short. Nothing is changed (see :func:`recover_checkpoint`).
    """
    for name in (CHECKPOINT, _OLD):
        if (out / name / MARK).is_file():
            return out / name
    return None


def checkpoint_step(checkpoint: Path) -> int | None:
    """Return the env step a checkpoint was taken at, without torch; ``None``: unreadable.

    It is the ``num_timesteps`` SB3 saves in the ``data`` member of ``model.zip``.
    """
    try:
        with zipfile.ZipFile(checkpoint / "model.zip") as archive:
            step = json.loads(archive.read("data"))["num_timesteps"]
    except (OSError, KeyError, ValueError, TypeError, zipfile.BadZipFile):
        return None
    return step if isinstance(step, int) else None


def recover_checkpoint(out: Path) -> Path | None:
    """Put the complete checkpoint at ``out/checkpoint``, remove the leftovers; return it."""
    found = find_checkpoint(out)
    if found is not None and found.name != CHECKPOINT:
        shutil.rmtree(out / CHECKPOINT, ignore_errors=True)
        found.rename(out / CHECKPOINT)
        sync(out)
    for name in (_NEW, _OLD):
        shutil.rmtree(out / name, ignore_errors=True)
    return None if found is None else out / CHECKPOINT


def new_checkpoint(out: Path) -> Path:
    """Return an empty ``out/checkpoint.tmp/`` to write a checkpoint into."""
    shutil.rmtree(out / _NEW, ignore_errors=True)
    (out / _NEW).mkdir(parents=True)
    return out / _NEW


def replace_checkpoint(out: Path) -> Path:
    """Make the checkpoint written into :func:`new_checkpoint` ``out/checkpoint``; return it.

    Its files and its folder are flushed to disk before the renames, and the old checkpoint is
    removed only once the new one is in place.

    :raises FileNotFoundError: ``checkpoint.tmp/`` holds no ``state.pt``.
    """
    new, current, old = out / _NEW, out / CHECKPOINT, out / _OLD
    if not (new / MARK).is_file():
        raise FileNotFoundError(f"{new / MARK} is missing: the checkpoint is not complete")
    for f in new.iterdir():
        sync(f)
    sync(new)
    shutil.rmtree(old, ignore_errors=True)
    if current.exists():
        current.rename(old)
    new.rename(current)
    sync(out)
    shutil.rmtree(old, ignore_errors=True)
    return current


def clear(out: Path, names: Iterable[str]) -> None:
    """Remove the files and folders ``names`` of ``out`` that exist (and nothing else)."""
    for name in names:
        path = out / name
        if path.is_dir() and not path.is_symlink():
            shutil.rmtree(path)
        elif path.exists() or path.is_symlink():
            path.unlink()
