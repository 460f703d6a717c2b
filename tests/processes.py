"""Wait for a child process to be ready, never for a fixed time (a loaded machine is slow)."""

from __future__ import annotations

import os
import subprocess
import time
from collections.abc import Callable
from pathlib import Path

DEADLINE = 300.0
"""Seconds a child process may take to become ready (imports on a loaded 2-core machine)."""


def wait_until(
    ready: Callable[[], bool], proc: subprocess.Popen[str], what: str, deadline: float = DEADLINE
) -> None:
    """Poll ``ready()`` until it holds; fail if ``proc`` ends first or the deadline passes."""
    end = time.monotonic() + deadline
    while not ready():
        if proc.poll() is not None:
            raise AssertionError(f"the process ended before {what}: {proc.communicate()}")
        if time.monotonic() > end:
            raise AssertionError(f"{what}: not within {deadline:.0f} s")
        time.sleep(0.05)


def holds_open(proc: subprocess.Popen[str], folder: Path, name: str | None = None) -> bool:
    """Return whether ``proc`` has a file of ``folder`` open (named ``name``, if given).

    A temporary file without a name (``O_TMPFILE``) counts as one of its folder: Linux shows it
    as ``FOLDER/#INODE (deleted)``. A visible temporary file of ``folder`` (where there is no
    ``O_TMPFILE``) counts too, so this works wherever the writer does.
    """
    folder = folder.resolve()
    for link in _open_files(proc.pid):
        path = Path(link.removesuffix(" (deleted)"))
        if path.parent == folder and (name is None or path.name == name):
            return True
    return name is None and any(p.name.endswith(".tmp") for p in folder.glob(".*.cdi-*"))


def _open_files(pid: int) -> list[str]:
    """Return what the process's file descriptors point at (none without ``/proc``)."""
    try:
        fds = os.listdir(f"/proc/{pid}/fd")
    except OSError:
        return []
    links = []
    for fd in fds:
        try:
            links.append(os.readlink(f"/proc/{pid}/fd/{fd}"))
        except OSError:  # closed meanwhile
            continue
    return links
