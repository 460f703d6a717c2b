"""Find Java and the ENHSP jar, build the command line, stop a run: only the standard library.

Kept apart from :mod:`cdi_plan.planning.enhsp` (which reads the answer into our values) so that
``cdi-plan`` can start the JVM before importing anything else: the JVM's start-up then overlaps
with Python's imports and parsing.

Most of a small solve is the JVM starting: loading and verifying ENHSP's classes. A
:class:`ClassArchive` keeps them, once loaded, in a class-data archive (Java's AppCDS) in cdi's
cache folder; later JVMs map it and start about a third faster. It changes how classes are
loaded, not what ENHSP computes: the plans are the same.
"""

from __future__ import annotations

import importlib.util
import os
import shutil
import signal
import subprocess
import zlib
from collections.abc import Sequence

from cdi_plan.exceptions import PlanningError
from cdi_plan.io.files import cache_dir

__all__ = [
    "ENHSP_SEARCH",
    "ClassArchive",
    "enhsp_command",
    "find_jar",
    "find_java",
    "kill_group",
]

ENHSP_SEARCH: dict[str, tuple[str, ...]] = {
    "enhsp": ("-h", "hadd", "-s", "gbfs"),
    "enhsp-opt": ("-s", "WAStar", "-h", "hrmax"),
    "enhsp-blind": ("-s", "WAStar", "-h", "blind", "-ties", "larger_g"),
}
"""The ENHSP search options of each engine name run directly (as in ``up-enhsp``)."""

_INSTALL = (
    "install it with: pip install up-enhsp (or the 'planner' extra: pip install cdi[planner])"
)


def find_jar() -> str:
    """Return the path of ``enhsp.jar`` inside the installed ``up-enhsp`` package.

    :raises PlanningError: ``up-enhsp`` is not installed, or its jar is missing.
    """
    spec = importlib.util.find_spec("up_enhsp")
    if spec is None or not spec.submodule_search_locations:
        raise PlanningError(f"the ENHSP planner (package up-enhsp) is not installed: {_INSTALL}")
    jar = os.path.join(next(iter(spec.submodule_search_locations)), "ENHSP", "enhsp.jar")
    if not os.path.isfile(jar):
        raise PlanningError(f"up-enhsp is installed but {jar} is missing: reinstall up-enhsp")
    return jar


def find_java() -> str:
    """Return the ``java`` executable on ``PATH``.

    :raises PlanningError: there is none.
    """
    java = shutil.which("java")
    if java is None:
        raise PlanningError(
            "Java is not on PATH: ENHSP needs Java 17 or later "
            "(e.g. apt-get install openjdk-17-jre-headless)"
        )
    return java


def enhsp_command(
    engine: str,
    domain_file: str,
    problem_file: str,
    jvm_options: Sequence[str] = (),
    archive: ClassArchive | None = None,
) -> list[str]:
    """Return the command line that runs ``engine`` on two files.

    :param jvm_options: options for ``java`` itself, before ``-jar`` (e.g.
        ``-XX:TieredStopAtLevel=1``, which starts small solves faster).
    :param archive: the class archive whose options to add (see :meth:`ClassArchive.for_run`).

    :raises PlanningError: the engine is not a direct ENHSP engine, or Java or the jar is missing.
    """
    search = ENHSP_SEARCH.get(engine)
    if search is None:
        raise PlanningError(
            f"{engine!r} is not an ENHSP engine: choose from {sorted(ENHSP_SEARCH)}"
        )
    jar = find_jar()
    java = find_java()
    cds = archive.options if archive is not None else ()
    return [
        java,
        *cds,
        *jvm_options,
        "-jar",
        jar,
        "-o",
        domain_file,
        "-f",
        problem_file,
        "-npm",
        *search,
    ]


_CDS_FLAGS = (
    "-Xshare",
    "-XX:SharedArchiveFile",
    "-XX:ArchiveClassesAtExit",
    "-XX:+AutoCreateSharedArchive",
    "-XX:SharedClassListFile",
    "-XX:DumpLoadedClassList",
)

WRITE_MIN_TIMEOUT = 10.0
"""Seconds of timeout a run needs to write a missing archive (writing it at exit takes a few
hundred milliseconds, which must not turn a found plan into a timeout)."""


class ClassArchive:
    """ENHSP's classes kept by the JVM in cdi's cache folder (a dynamic AppCDS archive).

    When the archive is there, :attr:`options` map it; when it is not, they make the JVM write
    it at exit to a private temporary file, which :meth:`finish` moves into place only after a
    clean exit, so concurrent runs never see half an archive. The JVM checks an archive against
    itself and the jar and quietly ignores one that does not match (``-Xshare:auto``); the file
    name also changes with Java, the jar and the JVM options.

    :ivar options: the options to give ``java`` (empty: no archive).
    """

    def __init__(self, options: Sequence[str] = (), new: str | None = None, path: str = "") -> None:
        self.options = tuple(options)
        self._new = new
        self._path = path

    @classmethod
    def for_run(
        cls, jvm_options: Sequence[str] = (), timeout: float | None = None
    ) -> ClassArchive | None:
        """Return the archive for a run of the installed Java and jar; ``None``: none for it.

        None when there is no cache folder (``CDI_CACHE_DIR=''``), when ``jvm_options`` already
        say something about class sharing, or when Java or the jar is missing (the command line
        reports that).
        """
        if any(o.startswith(_CDS_FLAGS) for o in jvm_options):
            return None
        root = cache_dir()
        try:
            java, jar = os.path.realpath(find_java()), find_jar()
            stats = [os.stat(java), os.stat(jar)]
        except (PlanningError, OSError):
            return None
        if root is None:
            return None
        key = repr([java, jar, *((s.st_size, s.st_mtime_ns) for s in stats), *jvm_options])
        path = os.path.join(root, f"enhsp-{zlib.crc32(key.encode()):08x}.jsa")
        if os.path.isfile(path):
            return cls(_quiet(f"-XX:SharedArchiveFile={path}"), None, path)
        if timeout is not None and timeout < WRITE_MIN_TIMEOUT:
            return None
        new = f"{path}.{os.getpid()}.{os.urandom(4).hex()}.tmp"
        return cls(_quiet(f"-XX:ArchiveClassesAtExit={new}"), new, path)

    @property
    def writing(self) -> bool:
        """Return whether the run writes the archive (there is none yet)."""
        return self._new is not None

    def finish(self, returncode: int | None) -> None:
        """Publish the archive a run wrote if it exited cleanly; remove a partial one."""
        new, self._new = self._new, None
        if new is None:
            return
        try:
            if returncode == 0 and os.path.isfile(new):
                os.replace(new, self._path)
            else:
                os.remove(new)
        except OSError:
            pass  # a missing archive only costs start-up time


def _quiet(option: str) -> tuple[str, ...]:
    """Return ``option`` with the sharing mode and the JVM's class-sharing messages off."""
    return option, "-Xshare:auto", "-Xlog:cds*=off"


def kill_group(proc: subprocess.Popen[str]) -> None:
    """Kill a process started with ``start_new_session=True`` and all of its group; reap it."""
    try:
        os.killpg(proc.pid, signal.SIGKILL)
    except (ProcessLookupError, PermissionError):
        proc.kill()
    proc.communicate()
