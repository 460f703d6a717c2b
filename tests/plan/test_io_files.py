"""Atomic outputs: what they replace is respected, and nothing is left behind on any exit."""

from __future__ import annotations

import os
import signal
import stat
import subprocess
import sys
from pathlib import Path

import pytest

from cdi_plan.exceptions import InputError
from cdi_plan.io import files
from cdi_plan.io.files import atomic_output, output_target, write_text_atomic
from tests.processes import DEADLINE

ROOT = Path(__file__).resolve().parents[2]


def _hidden(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if p.name.startswith("."))


def test_writes_a_new_file_with_the_umask_mode(tmp_path: Path) -> None:
    old = os.umask(0o027)
    try:
        write_text_atomic(tmp_path / "a.txt", "one\n")
    finally:
        os.umask(old)
    assert (tmp_path / "a.txt").read_text() == "one\n"
    assert stat.S_IMODE((tmp_path / "a.txt").stat().st_mode) == 0o640
    assert _hidden(tmp_path) == []


def test_keeps_the_mode_of_the_file_it_replaces(tmp_path: Path) -> None:
    target = tmp_path / "a.txt"
    target.write_text("old")
    target.chmod(0o604)
    write_text_atomic(target, "new")
    assert target.read_text() == "new" and stat.S_IMODE(target.stat().st_mode) == 0o604


def test_follows_a_symlink_and_keeps_it(tmp_path: Path) -> None:
    (tmp_path / "sub").mkdir()
    real = tmp_path / "sub" / "t.pddl"
    real.write_text("old")
    link = tmp_path / "l.pddl"
    link.symlink_to(real)
    write_text_atomic(link, "new")
    assert link.is_symlink() and real.read_text() == "new"
    dangling = tmp_path / "d.pddl"
    dangling.symlink_to(tmp_path / "sub" / "later.pddl")
    write_text_atomic(dangling, "made")
    assert dangling.is_symlink() and (tmp_path / "sub" / "later.pddl").read_text() == "made"
    assert _hidden(tmp_path / "sub") == []


def test_refuses_a_fifo_and_a_folder(tmp_path: Path) -> None:
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    with pytest.raises(InputError, match=r"fifo: is a FIFO, not a regular file"):
        write_text_atomic(fifo, "x")
    assert stat.S_ISFIFO(fifo.stat().st_mode)
    with pytest.raises(InputError, match=r": is a folder, not a regular file"):
        write_text_atomic(tmp_path, "x")
    with pytest.raises(InputError, match=r"the folder '\S+nodir' does not exist"):
        write_text_atomic(tmp_path / "nodir" / "x", "x")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fifo"]


def test_names_that_cannot_be_a_file_are_refused(tmp_path: Path) -> None:
    with pytest.raises(InputError, match=r"^an empty name is not a file cdi can write$"):
        write_text_atomic("", "x")
    with pytest.raises(InputError, match=r"out/: names a folder \(it ends in '/'\)"):
        write_text_atomic(f"{tmp_path}/out/", "x")
    link = tmp_path / "link"
    link.symlink_to(tmp_path / "gone" / "t.txt")  # dangling, into a folder that is missing
    with pytest.raises(InputError) as info:
        write_text_atomic(link, "x")
    assert info.value.message == f"the folder {str(tmp_path / 'gone')!r} does not exist"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["link"]


def test_a_device_is_refused_from_its_mode_alone() -> None:
    # Only the stat of a character device is read: nothing is ever written to one.
    assert files._refusal(os.stat(os.devnull).st_mode) == "is a character device"
    assert files._refusal(stat.S_IFBLK | 0o600) == "is a block device"
    assert files._refusal(stat.S_IFSOCK | 0o600) == "is a socket"
    assert files._refusal(stat.S_IFREG | 0o600) is None


def test_output_target_resolves_links(tmp_path: Path) -> None:
    real = tmp_path / "t"
    (tmp_path / "l").symlink_to(real)
    assert output_target(tmp_path / "l") == real.resolve()


@pytest.mark.parametrize("error", [KeyboardInterrupt, SystemExit, ValueError])
def test_a_failure_keeps_the_old_file_and_leaves_no_temporary(
    tmp_path: Path, error: type[BaseException]
) -> None:
    target = tmp_path / "out.jsonl"
    target.write_text("precious\n")
    with pytest.raises(error), atomic_output(target) as f:
        f.write("half a line")
        raise error()
    assert target.read_text() == "precious\n"
    assert _hidden(tmp_path) == []


def test_named_temporary_files_are_cleaned_too(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(files, "_unnamed_file", lambda folder, mode: None)  # no O_TMPFILE
    target = tmp_path / "out"
    with pytest.raises(KeyboardInterrupt), atomic_output(target) as f:
        f.write("x")
        assert len(_hidden(tmp_path)) == 1  # the named fallback
        raise KeyboardInterrupt
    assert _hidden(tmp_path) == [] and not target.exists()
    write_text_atomic(target, "ok")
    assert target.read_text() == "ok" and _hidden(tmp_path) == []


def test_temporaries_of_dead_processes_are_removed(tmp_path: Path) -> None:
    proc = subprocess.run(
        [sys.executable, "-c", "import os; print(os.getpid())"],
        text=True,
        capture_output=True,
        check=True,
    )
    dead = int(proc.stdout)
    stale = tmp_path / f".out.cdi-{dead}-abcd1234.tmp"
    stale.write_text("left by a SIGKILL")
    alive = tmp_path / f".out.cdi-{os.getppid()}-abcd1234.tmp"  # a live writer's: kept
    alive.write_text("being written")
    other = tmp_path / f".other.cdi-{dead}-abcd1234.tmp"  # another target's: kept
    other.write_text("x")
    write_text_atomic(tmp_path / "out", "new")
    assert _hidden(tmp_path) == sorted([alive.name, other.name])


_SLOW_WRITER = """
import sys, time
from cdi_plan.io.files import atomic_output
with atomic_output(sys.argv[1]) as f:
    f.write("partial\\n"); f.flush()
    print("writing", flush=True)
    time.sleep(60)
"""


@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGTERM, signal.SIGINT])
def test_a_killed_writer_leaves_the_old_file_and_no_temporary(tmp_path: Path, sig: int) -> None:
    target = tmp_path / "out.jsonl"
    target.write_text("precious\n")
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.Popen(
        [sys.executable, "-c", _SLOW_WRITER, str(target)],
        stdout=subprocess.PIPE,
        text=True,
        env=env,
    )
    assert proc.stdout is not None and proc.stdout.readline() == "writing\n"
    proc.send_signal(sig)  # a plain script dies of SIGTERM at once, as of SIGKILL
    proc.wait(timeout=DEADLINE)
    assert target.read_text() == "precious\n"
    assert _hidden(tmp_path) == []  # an unnamed O_TMPFILE file dies with its process
