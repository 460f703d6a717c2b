"""Start ENHSP on the user's own files before Python has read them (or imported much).

``cdi-plan`` spends a hundred milliseconds or more importing and parsing; the JVM spends a few
hundred starting. :class:`EarlyRun` starts the JVM first, so both happen at once; the answer is
then checked against the parsed domain like any other (and thrown away, for a normal run on the
printed files, if ENHSP could not read the originals or its plan does not replay). This module
imports only the standard library's process tools (:mod:`cdi_plan.planning.enhsp_launch`).
"""

from __future__ import annotations

import math
import os
import shutil
import subprocess
import tempfile
import time
from collections.abc import Sequence
from typing import TYPE_CHECKING

from cdi_plan.exceptions import PlanningError
from cdi_plan.planning.enhsp_launch import ENHSP_SEARCH, ClassArchive, enhsp_command, kill_group

if TYPE_CHECKING:
    from cdi_plan.planning.enhsp import RawAnswer

__all__ = ["EarlyRun", "start_early"]


class EarlyRun:
    """A direct ENHSP engine already running on two files.

    :ivar key: what it was started with: the engine, the files' absolute paths, the timeout and
        the JVM options; a caller whose parsed options differ cancels it.
    :raises PlanningError: Java or ENHSP is missing (the caller may ignore it and let the normal
        path report it).
    """

    def __init__(
        self,
        engine: str,
        domain_file: str,
        problem_file: str,
        timeout: float | None,
        jvm_options: Sequence[str] = (),
    ) -> None:
        self.key = run_key(engine, domain_file, problem_file, timeout, jvm_options)
        self._archive = ClassArchive.for_run(jvm_options, timeout)
        cmd = enhsp_command(engine, self.key[1], self.key[2], jvm_options, self._archive)
        self.timeout = timeout
        self._tmp = tempfile.mkdtemp(prefix="cdi-enhsp-")
        self._start = time.perf_counter()
        try:
            self._proc: subprocess.Popen[str] | None = subprocess.Popen(
                cmd,
                stdout=subprocess.PIPE,
                stderr=subprocess.PIPE,
                text=True,
                cwd=self._tmp,
                start_new_session=True,
            )
        except OSError:
            self._done(None)
            raise

    def cancel(self) -> None:
        """Stop the engine and remove its folder."""
        code = None
        if self._proc is not None:
            kill_group(self._proc)
            code, self._proc = self._proc.returncode, None
        self._done(code)

    def _done(self, returncode: int | None) -> None:
        if self._archive is not None:
            self._archive.finish(returncode)
        shutil.rmtree(self._tmp, ignore_errors=True)

    def answer(self) -> RawAnswer:
        """Wait for the engine (within the time left) and return what it said."""
        from cdi_plan.planning.enhsp import RawAnswer, parse_output
        from cdi_plan.planning.result import PlanStatus

        assert self._proc is not None, "answer() after cancel()"
        left = None if self.timeout is None else max(0.0, self.timeout - self.elapsed)
        try:
            stdout, stderr = self._proc.communicate(timeout=left)
        except subprocess.TimeoutExpired:
            self.cancel()
            return RawAnswer(
                PlanStatus.TIMEOUT, (), self.elapsed, f"no plan within {self.timeout:g} s"
            )
        except BaseException:
            self.cancel()
            raise
        code = self._proc.returncode
        self._proc = None
        self._done(code)
        status, actions, message = parse_output(stdout, stderr, code)
        return RawAnswer(status, actions, self.elapsed, message)

    @property
    def elapsed(self) -> float:
        """Return the seconds since the engine started."""
        return time.perf_counter() - self._start


def run_key(
    engine: str,
    domain_file: str,
    problem_file: str,
    timeout: float | None,
    jvm_options: Sequence[str],
) -> tuple[str, str, str, float | None, tuple[str, ...]]:
    """Return what identifies a run: two runs with equal keys give the same answer."""
    paths = os.path.abspath(domain_file), os.path.abspath(problem_file)
    return engine, *paths, timeout, tuple(jvm_options)


def start_early(
    engine: str, domain_file: str, problem_file: str, timeout: float, jvm: Sequence[str]
) -> EarlyRun | None:
    """Start a direct ENHSP engine on the files now; ``None`` if it cannot start."""
    if engine not in ENHSP_SEARCH:
        return None
    try:
        return EarlyRun(engine, domain_file, problem_file, timeout, jvm)
    except (PlanningError, OSError):
        return None  # the normal path reports a missing Java or ENHSP


def start_from_argv(args: Sequence[str]) -> EarlyRun | None:
    """Start ENHSP as ``cdi-plan ARGS`` would, before the command line is parsed for real.

    Only plain command lines are read here (two files; ``--json``, ``--no-progress``,
    ``--planner``, ``--timeout``, ``--jvm-option``); for anything else, ``None``. Whatever this
    returns is checked against the parsed options (:attr:`EarlyRun.key`), so a misreading costs
    time, never a wrong answer.
    """
    files: list[str] = []
    options = {"--planner": "enhsp", "--timeout": "60"}
    jvm: list[str] = []
    rest = list(args)
    while rest:
        arg = rest.pop(0)
        name, eq, value = arg.partition("=")
        if arg in ("--json", "--no-progress"):
            continue
        if name in (*options, "--jvm-option") and (eq or rest):
            value = value if eq else rest.pop(0)
            if name == "--jvm-option":
                jvm.append(value)
            else:
                options[name] = value
        elif arg.startswith("-") and arg != "-":
            return None  # --help, --, an unknown option: let click say what it means
        else:
            files.append(arg)
    try:
        timeout = float(options["--timeout"])
    except ValueError:
        return None
    if len(files) != 2 or not (math.isfinite(timeout) and 0 < timeout <= 1e7):
        return None  # a bad timeout: click says what is wrong, no JVM is started
    return start_early(options["--planner"], files[0], files[1], timeout, jvm)
