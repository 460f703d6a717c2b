"""Run the ENHSP jar shipped in ``up-enhsp`` directly on Java, without importing unified-planning.

The command lines are those of ``up-enhsp`` 0.1.1 (``enhsp``: ``-h hadd -s gbfs``; ``enhsp-opt``:
``-s WAStar -h hrmax``), so results match the unified-planning engines of the same name; only
the 1.3 s unified-planning import and its PDDL writer are skipped. The domain and problem texts
go to a private temporary folder that is removed when the call returns, also on a timeout (the
JVM's process group is killed).
"""

from __future__ import annotations

import importlib.util
import os
import re
import shutil
import signal
import subprocess
import tempfile
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from cdi_plan.exceptions import PlanningError
from cdi_plan.model import Atom
from cdi_plan.planning.result import PlanStatus

__all__ = ["ENHSP_SEARCH", "RawAnswer", "enhsp_command", "find_jar", "find_java", "run_enhsp"]

ENHSP_SEARCH: dict[str, tuple[str, ...]] = {
    "enhsp": ("-h", "hadd", "-s", "gbfs"),
    "enhsp-opt": ("-s", "WAStar", "-h", "hrmax"),
    "enhsp-blind": ("-s", "WAStar", "-h", "blind", "-ties", "larger_g"),
}
"""The ENHSP search options of each engine name run directly (as in ``up-enhsp``)."""

_STEP_RE = re.compile(r"^\s*\d+(?:\.\d+)?:\s*\(([^()]*)\)\s*$")
_UNSOLVABLE_RE = re.compile(
    r"^(Problem unsolvable|Unsolvable Problem|.*Detected as Unsolvable)", re.M
)
_INSTALL = (
    "install it with: pip install up-enhsp (or the 'planner' extra: pip install cdi[planner])"
)


@dataclass(frozen=True, slots=True)
class RawAnswer:
    """An engine's answer before validation: actions use the printed (PDDL) names.

    :ivar status: how the engine ended.
    :ivar actions: the plan's actions as printed by the engine, lower case.
    :ivar seconds: wall-clock time of the engine run.
    :ivar message: the reason when there is no plan.
    """

    status: PlanStatus
    actions: tuple[Atom, ...] = ()
    seconds: float = 0.0
    message: str = ""


def find_jar() -> Path:
    """Return the path of ``enhsp.jar`` inside the installed ``up-enhsp`` package.

    :raises PlanningError: ``up-enhsp`` is not installed, or its jar is missing.
    """
    spec = importlib.util.find_spec("up_enhsp")
    if spec is None or not spec.submodule_search_locations:
        raise PlanningError(f"the ENHSP planner (package up-enhsp) is not installed: {_INSTALL}")
    jar = Path(next(iter(spec.submodule_search_locations))) / "ENHSP" / "enhsp.jar"
    if not jar.is_file():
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
    engine: str, domain_file: str, problem_file: str, jvm_options: Sequence[str] = ()
) -> list[str]:
    """Return the command line that runs ``engine`` on two files.

    :param jvm_options: options for ``java`` itself, before ``-jar`` (e.g.
        ``-XX:TieredStopAtLevel=1``, which starts small solves faster).

    :raises PlanningError: the engine is not a direct ENHSP engine, or Java or the jar is missing.
    """
    search = ENHSP_SEARCH.get(engine)
    if search is None:
        raise PlanningError(
            f"{engine!r} is not an ENHSP engine: choose from {sorted(ENHSP_SEARCH)}"
        )
    jar = find_jar()
    java = find_java()
    return [
        java,
        *jvm_options,
        "-jar",
        str(jar),
        "-o",
        domain_file,
        "-f",
        problem_file,
        "-npm",
        *search,
    ]


def _kill(proc: subprocess.Popen[str]) -> None:
    try:
        os.killpg(proc.pid, signal.SIGKILL)
    except (ProcessLookupError, PermissionError):
        proc.kill()
    proc.communicate()


def parse_output(
    stdout: str, stderr: str, returncode: int
) -> tuple[PlanStatus, tuple[Atom, ...], str]:
    """Read ENHSP's console output: the status, the plan's actions and a one-line reason."""
    lines = stdout.splitlines()
    if returncode == 0 and "Found Plan:" not in lines and _UNSOLVABLE_RE.search(stdout):
        return PlanStatus.UNSOLVABLE, (), "ENHSP proved the problem unsolvable"
    if "Found Plan:" in lines and returncode == 0:
        start = lines.index("Found Plan:") + 1
        actions = []
        for line in lines[start:]:
            m = _STEP_RE.match(line)
            if m is None:
                break
            name, *args = m.group(1).lower().split()
            actions.append(Atom(name, tuple(args)))
        return PlanStatus.FOUND, tuple(actions), ""
    return PlanStatus.ERROR, (), _crash_reason(stdout, stderr, returncode)


def _crash_reason(stdout: str, stderr: str, returncode: int) -> str:
    text = [ln.strip() for ln in (stderr + "\n" + stdout).splitlines() if ln.strip()]
    key = [ln for ln in text if "Exception" in ln or "Error" in ln or "error" in ln]
    detail = (key or text or ["no output"])[0]
    if "UnsupportedClassVersionError" in detail:
        detail = "Java is too old for ENHSP (it needs Java 17 or later)"
    return f"ENHSP ended without a plan (exit status {returncode}): {detail[:300]}"


def run_enhsp(
    engine: str,
    domain_text: str,
    problem_text: str,
    timeout: float | None = None,
    jvm_options: Sequence[str] = (),
) -> RawAnswer:
    """Run a direct ENHSP engine on PDDL texts; leave no file behind.

    :param timeout: seconds of wall-clock time (JVM start included); ``None`` for no limit.
    :param jvm_options: options for ``java`` itself (see :func:`enhsp_command`).
    :raises PlanningError: Java or ENHSP is missing, or Java cannot be started.
    """
    with tempfile.TemporaryDirectory(prefix="cdi-enhsp-") as tmp:
        domain_file = os.path.join(tmp, "domain.pddl")
        problem_file = os.path.join(tmp, "problem.pddl")
        Path(domain_file).write_text(domain_text, encoding="utf-8")
        Path(problem_file).write_text(problem_text, encoding="utf-8")
        cmd = enhsp_command(engine, domain_file, problem_file, jvm_options)
        start = time.perf_counter()
        try:
            proc = subprocess.Popen(
                cmd,
                stdout=subprocess.PIPE,
                stderr=subprocess.PIPE,
                text=True,
                cwd=tmp,
                start_new_session=True,
            )
        except OSError as e:
            raise PlanningError(f"cannot start Java ({cmd[0]}): {e.strerror or e}") from e
        try:
            stdout, stderr = proc.communicate(timeout=timeout)
        except subprocess.TimeoutExpired:
            _kill(proc)
            seconds = time.perf_counter() - start
            return RawAnswer(PlanStatus.TIMEOUT, (), seconds, f"no plan within {timeout:g} s")
        except BaseException:  # KeyboardInterrupt: the JVM is in its own session, stop it
            _kill(proc)
            raise
        seconds = time.perf_counter() - start
    status, actions, message = parse_output(stdout, stderr, proc.returncode)
    return RawAnswer(status, actions, seconds, message)
