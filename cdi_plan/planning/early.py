"""Start ENHSP on the user's own files before Python has read them.

``cdi-plan`` spends a few hundred milliseconds importing and parsing; the JVM spends as much
starting. :class:`EarlyRun` starts the JVM first, so both happen at once; the answer is then
checked against the parsed domain like any other (and thrown away, for a normal run on the
printed files, if ENHSP could not read the originals or its plan does not replay).
"""

from __future__ import annotations

import os
import shutil
import subprocess
import tempfile
import time
from collections.abc import Sequence

from cdi_plan.planning.enhsp import RawAnswer, _kill, enhsp_command, parse_output
from cdi_plan.planning.result import PlanStatus

__all__ = ["EarlyRun"]


class EarlyRun:
    """A direct ENHSP engine already running on two files.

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
        cmd = enhsp_command(
            engine, os.path.abspath(domain_file), os.path.abspath(problem_file), jvm_options
        )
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
            shutil.rmtree(self._tmp, ignore_errors=True)
            raise

    def cancel(self) -> None:
        """Stop the engine and remove its folder."""
        if self._proc is not None:
            _kill(self._proc)
            self._proc = None
        shutil.rmtree(self._tmp, ignore_errors=True)

    def answer(self) -> RawAnswer:
        """Wait for the engine (within the time left) and return what it said."""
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
        shutil.rmtree(self._tmp, ignore_errors=True)
        status, actions, message = parse_output(stdout, stderr, code)
        return RawAnswer(status, actions, self.elapsed, message)

    @property
    def elapsed(self) -> float:
        """Return the seconds since the engine started."""
        return time.perf_counter() - self._start
