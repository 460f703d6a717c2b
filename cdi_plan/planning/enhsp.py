"""Run the ENHSP jar shipped in ``up-enhsp`` directly on Java, without importing unified-planning.

The command lines are those of ``up-enhsp`` 0.1.1 (``enhsp``: ``-h hadd -s gbfs``; ``enhsp-opt``:
``-s WAStar -h hrmax``), so results match the unified-planning engines of the same name; only
the 1.3 s unified-planning import and its PDDL writer are skipped. The domain and problem texts
go to a private temporary folder that is removed when the call returns, also on a timeout (the
JVM's process group is killed). The JVM maps ENHSP's classes from a class-data archive in cdi's
cache folder, written by the first run (:class:`~cdi_plan.planning.enhsp_launch.ClassArchive`).
"""

from __future__ import annotations

import os
import re
import subprocess
import tempfile
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from cdi_plan.exceptions import PlanningError
from cdi_plan.model import Atom
from cdi_plan.planning.enhsp_launch import (
    ENHSP_SEARCH,
    ClassArchive,
    enhsp_command,
    find_jar,
    find_java,
    kill_group,
)
from cdi_plan.planning.result import PlanStatus

__all__ = ["ENHSP_SEARCH", "RawAnswer", "enhsp_command", "find_jar", "find_java", "run_enhsp"]

_STEP_RE = re.compile(r"^\s*\d+(?:\.\d+)?:\s*\(([^()]*)\)\s*$")
_UNSOLVABLE_RE = re.compile(
    r"^(Problem unsolvable|Unsolvable Problem|.*Detected as Unsolvable)", re.M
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
        archive = ClassArchive.for_run(jvm_options, timeout)
        cmd = enhsp_command(engine, domain_file, problem_file, jvm_options, archive)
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
            if archive is not None:
                archive.finish(None)
            raise PlanningError(f"cannot start Java ({cmd[0]}): {e.strerror or e}") from e
        try:
            stdout, stderr = proc.communicate(timeout=timeout)
        except subprocess.TimeoutExpired:
            kill_group(proc)
            seconds = time.perf_counter() - start
            return RawAnswer(PlanStatus.TIMEOUT, (), seconds, f"no plan within {timeout:g} s")
        except BaseException:  # KeyboardInterrupt: the JVM is in its own session, stop it
            kill_group(proc)
            raise
        finally:
            if archive is not None:
                archive.finish(proc.returncode)
        seconds = time.perf_counter() - start
    status, actions, message = parse_output(stdout, stderr, proc.returncode)
    return RawAnswer(status, actions, seconds, message)
