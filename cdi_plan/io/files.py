"""Atomic file output, and the folder where cdi keeps what it can rebuild.

An output is written to a temporary file in the target's own folder, flushed to disk, then renamed
over the target: a reader sees the old file or the new one, never half of one, and a failure
(an error, Ctrl-C, ``SIGTERM``) leaves the old file as it was and no temporary file. Where Linux
allows it the temporary file has no name until it is complete (``O_TMPFILE``), so not even a
``SIGKILL`` leaves one behind; elsewhere its name is ``.NAME.cdi-PID.tmp`` and the next write to
the same target removes those of processes that are gone.

What is replaced is respected: a symbolic link is followed (its target is written, the link
stays); the new file gets the old one's permission bits, or for a new file those the umask gives
(``0666 & ~umask``, as ``open`` would); a folder, FIFO, device or socket is refused
(:class:`~cdi_plan.exceptions.InputError`), never replaced. (A rename cannot keep the owner, nor
other hard links to the old file.)
"""

from __future__ import annotations

import contextlib
import os
import re
import secrets
import stat
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import TextIO

from cdi_plan.exceptions import InputError

__all__ = [
    "atomic_output",
    "cache_dir",
    "output_target",
    "read_utf8",
    "sync",
    "write_text_atomic",
]

_KINDS = (
    (stat.S_ISDIR, "is a folder"),
    (stat.S_ISFIFO, "is a FIFO"),
    (stat.S_ISCHR, "is a character device"),
    (stat.S_ISBLK, "is a block device"),
    (stat.S_ISSOCK, "is a socket"),
)


def output_target(path: str | os.PathLike[str]) -> Path:
    """Return the file an output to ``path`` writes: ``path`` with symbolic links followed.

    :raises InputError: the name is empty or ends in ``/``; the target is a folder, FIFO,
        device or socket, or its folder does not exist or is not a folder.
    """
    name = os.fspath(path)
    if not name:
        raise InputError("an empty name is not a file cdi can write")
    if name.endswith(("/", os.sep)):
        raise InputError("names a folder (it ends in '/'): cdi writes regular files", name)
    target = Path(os.path.realpath(path))
    try:
        mode = target.stat().st_mode
    except FileNotFoundError:
        mode = None
    except OSError as e:
        raise InputError(f"cannot write the file: {e.strerror or e}", str(path)) from None
    if mode is not None:
        refusal = _refusal(mode)
        if refusal is not None:
            raise InputError(f"{refusal}, not a regular file: cdi writes regular files", str(path))
    folder = target.parent
    if not folder.is_dir():
        where = Path(path).parent
        if os.path.islink(path):  # a dangling link: the folder missing is that of its target
            where = Path(os.path.join(where, os.readlink(path))).parent
        raise InputError(f"the folder {str(where)!r} does not exist", str(path))
    return target


def _refusal(mode: int) -> str | None:
    """Return why a file of ``mode`` cannot be an output, or ``None`` for a regular file."""
    for test, why in _KINDS:
        if test(mode):
            return why
    return None if stat.S_ISREG(mode) else "is not a regular file"


def write_text_atomic(path: str | os.PathLike[str], text: str) -> None:
    """Write ``text`` (UTF-8, Unix line ends) to ``path`` atomically (see the module).

    :raises InputError: the target cannot be an output (:func:`output_target`) or cannot be
        written (the old file is then kept).
    """
    with atomic_output(path) as f:
        f.write(text)


@contextlib.contextmanager
def atomic_output(path: str | os.PathLike[str]) -> Iterator[TextIO]:
    """Yield a text stream whose content replaces ``path`` when the block ends without error.

    On an exception (``KeyboardInterrupt`` and ``SystemExit`` included) the target is left as
    it was and the temporary file is removed; the exception goes on (an ``OSError`` of a write
    in the block as it is).

    :raises InputError: the target cannot be an output, or the file cannot be created, flushed
        or moved into place (no permission, disk full).
    """
    target = output_target(path)
    mode = _mode_for(target)
    _remove_stale(target)
    try:
        temp = _Temporary(target, mode)
    except OSError as e:
        raise InputError(f"cannot write in its folder: {e.strerror or e}", str(path)) from None
    try:
        stream = os.fdopen(temp.fd, "w", encoding="utf-8", newline="\n", closefd=False)
        with stream:
            yield stream
            _finish(stream, temp, str(path))
    finally:
        temp.discard()
    sync(target.parent)


def _finish(stream: TextIO, temp: _Temporary, path: str) -> None:
    try:
        stream.flush()
        os.fsync(temp.fd)
        temp.commit()
    except OSError as e:
        raise InputError(f"cannot write the file: {e.strerror or e}", path) from None


class _Temporary:
    """The temporary file of one output: unnamed (``O_TMPFILE``) until complete, where possible."""

    def __init__(self, target: Path, mode: int) -> None:
        self.target = target
        self.prefix = f".{target.name}.cdi-{os.getpid()}-"
        self.name: str | None = None
        fd = _unnamed_file(target.parent, mode)
        if fd is None:
            fd, self.name = tempfile.mkstemp(dir=target.parent, prefix=self.prefix, suffix=".tmp")
        self.fd = fd
        try:
            os.fchmod(self.fd, mode)
        except BaseException:
            self.discard()
            raise

    def commit(self) -> None:
        """Move the complete file into place: give it a name if it has none, then rename it."""
        name = self.name if self.name is not None else self._link()
        os.close(self.fd)
        self.fd = -1
        os.replace(name, self.target)
        self.name = None

    def _link(self) -> str:
        """Give the unnamed file a fresh temporary name in the target's folder."""
        folder = os.open(self.target.parent, os.O_RDONLY)
        try:
            for _ in range(100):
                entry = f"{self.prefix}{secrets.token_hex(4)}.tmp"
                try:  # linkat(..., AT_SYMLINK_FOLLOW): the way to name an O_TMPFILE file
                    os.link(f"/proc/self/fd/{self.fd}", entry, dst_dir_fd=folder)
                except FileExistsError:
                    continue
                self.name = os.path.join(self.target.parent, entry)
                return self.name
        finally:
            os.close(folder)
        raise FileExistsError(f"no free temporary name for {self.target}")

    def discard(self) -> None:
        """Close and remove the temporary file if it is still there."""
        if self.fd >= 0:
            with contextlib.suppress(OSError):
                os.close(self.fd)
            self.fd = -1
        if self.name is not None:
            with contextlib.suppress(OSError):
                os.unlink(self.name)
            self.name = None


def _unnamed_file(folder: Path, mode: int) -> int | None:
    """Open a file without a name in ``folder`` (``O_TMPFILE``); ``None`` where there is none.

    It can be named later through ``/proc/self/fd`` only, so ``/proc`` must be there too.
    """
    flag = getattr(os, "O_TMPFILE", None)
    if flag is None or not os.path.isdir("/proc/self/fd"):
        return None
    try:
        return os.open(folder, flag | os.O_WRONLY, mode)
    except OSError:  # a file system without it
        return None


def _mode_for(target: Path) -> int:
    """Return the permission bits of the existing target, else those the umask gives."""
    try:
        return stat.S_IMODE(target.stat().st_mode)
    except FileNotFoundError:
        return 0o666 & ~_umask()


def _umask() -> int:
    """Return the process's umask (read from ``/proc`` where possible: no race with threads)."""
    try:
        with open("/proc/self/status", encoding="ascii") as f:
            for line in f:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


_STALE = re.compile(r"^\.(?P<name>.+)\.cdi-(?P<pid>\d+)-[^.]*\.tmp$")


def _remove_stale(target: Path) -> None:
    """Remove the temporary files of earlier writes to ``target`` whose process is gone."""
    try:
        entries = os.listdir(target.parent)
    except OSError:
        return
    for entry in entries:
        m = _STALE.match(entry)
        if m is None or m.group("name") != target.name or _alive(int(m.group("pid"))):
            continue
        with contextlib.suppress(OSError):
            os.unlink(target.parent / entry)


def _alive(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:  # another user's process, or no permission to ask: assume it is alive
        return True
    return True


def sync(path: str | os.PathLike[str]) -> None:
    """Flush a file, or a folder's entries (a renamed file's), to disk where the system can."""
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def read_utf8(path: str | os.PathLike[str]) -> str:
    """Return the text of a UTF-8 file, a byte-order mark skipped (a reader's first step).

    :raises InputError: the file cannot be read (the system's reason), or holds a byte that is
        not UTF-8 (its line and column, counted in bytes, are those of the error).
    """
    try:
        data = Path(path).read_bytes()
    except OSError as e:
        raise InputError(f"cannot read the file: {e.strerror or e}", str(path)) from None
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        line = data.count(b"\n", 0, e.start) + 1
        column = e.start - (data.rfind(b"\n", 0, e.start) + 1) + 1
        byte = data[e.start : e.start + 1].hex()
        raise InputError(
            f"not UTF-8 text: byte 0x{byte} ({e.reason}); save the file as UTF-8",
            str(path),
            line,
            column,
        ) from None


def cache_dir() -> str | None:
    """Return cdi's cache folder, created if needed; ``None``: no cache.

    The folder is ``$CDI_CACHE_DIR``, else ``$XDG_CACHE_HOME/cdi`` or ``~/.cache/cdi``;
    ``CDI_CACHE_DIR=''`` disables the cache, as does a folder that cannot be created.
    """
    root = os.environ.get("CDI_CACHE_DIR")
    if root is None:
        base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
        root = os.path.join(base, "cdi")
    if not root:
        return None
    try:
        os.makedirs(root, exist_ok=True)
    except OSError:
        return None
    return root
