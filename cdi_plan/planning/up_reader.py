"""Read PDDL files with unified-planning, turning its many exception types into :class:`InputError`.

unified-planning 1.3's reader raises ``FileNotFoundError``, pyparsing exceptions (with a line and
column, but without saying which file), ``SyntaxError`` with the position inside the message, and
``UP*Error`` types. This module is the one place that converts them: when reading fails, the
domain is parsed on its own to attribute the error to the right file.
"""

from __future__ import annotations

import os
import re
import warnings
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import pyparsing
import unified_planning.model as up_model
from unified_planning.environment import Environment, get_environment
from unified_planning.exceptions import UPException
from unified_planning.io import PDDLReader

from cdi_plan.exceptions import InputError

__all__ = ["check_readable", "convert_error", "quiet_environment", "read_problem"]

_POSITION_RE = re.compile(r"\s*found at line:\s*(\d+),\s*col\s*(\d+).*$", re.DOTALL)


def quiet_environment() -> Environment:
    """Return unified-planning's global environment, set to print no engine credits.

    The global one, not a fresh one: in 1.3 the simulator's grounder builds actions in the global
    environment, and mixing environments fails an assertion. Credits are silenced because they go to
    standard output, where ``cdi-walk`` writes its transitions. An object may have the name of a
    type (tidybot's ``cart - cart``: PDDL keeps types and objects apart), which unified-planning
    refuses unless ``error_used_name`` is off.
    """
    env = get_environment()
    env.credits_stream = None
    env.error_used_name = False
    return env


def check_readable(path: str | os.PathLike[str]) -> Path:
    """Return ``path`` as a :class:`Path` if it is a readable file.

    :raises InputError: the file does not exist, is a directory or cannot be read.
    """
    p = Path(path)
    if not p.exists():
        raise InputError("no such file", str(p))
    if p.is_dir():
        raise InputError("is a directory, not a PDDL file", str(p))
    if not os.access(p, os.R_OK):
        raise InputError("permission denied", str(p))
    return p


def read_problem(
    domain: str | os.PathLike[str],
    problem: str | os.PathLike[str],
    env: Environment | None = None,
) -> up_model.Problem:
    """Parse a PDDL domain and problem into a unified-planning problem.

    :param domain: the domain file.
    :param problem: the problem file.
    :param env: the environment to create the problem in (:func:`quiet_environment` if ``None``).
    :raises InputError: a file is missing or unreadable, or has a syntax or semantic error.
    """
    dom, prob = check_readable(domain), check_readable(problem)
    env = env if env is not None else quiet_environment()
    try:
        with warnings.catch_warnings():  # an object named like a type (quiet_environment)
            warnings.filterwarnings("ignore", "Name .* already defined", UserWarning)
            return PDDLReader(env).parse_problem(str(dom), str(prob))
    except Exception as exc:  # find out which file is wrong: parse the domain on its own
        with _errors_located(dom):
            PDDLReader(env).parse_problem(str(dom))
        raise convert_error(exc, str(prob)) from exc


@contextmanager
def _errors_located(path: Path) -> Iterator[None]:
    """Convert an exception raised by the reader into an :class:`InputError` on ``path``."""
    try:
        yield
    except InputError:
        raise
    except Exception as exc:
        raise convert_error(exc, str(path)) from exc


def convert_error(exc: Exception, path: str) -> InputError:
    """Return an :class:`InputError` on ``path`` saying what the reader's ``exc`` means."""
    if isinstance(exc, pyparsing.ParseBaseException):
        return InputError(f"PDDL syntax error: {exc.msg}", path, exc.lineno, exc.column)
    if isinstance(exc, UnicodeDecodeError):
        return InputError("not a text file (cannot decode as UTF-8)", path)
    if isinstance(exc, OSError):
        return InputError(exc.strerror or type(exc).__name__, path)
    text = _first_line(str(exc)) or type(exc).__name__
    if isinstance(exc, SyntaxError):
        m = _POSITION_RE.search(text)
        if m:
            what = text[: m.start()].replace("Not able to handle:", "").strip()
            what = f"cannot interpret {what}: unknown name or unsupported construct"
            return InputError(what, path, int(m.group(1)), int(m.group(2)))
        return InputError(text, path)
    if isinstance(exc, (UPException, ValueError, TypeError, KeyError, AttributeError)):
        return InputError(f"cannot read PDDL: {text}", path)
    return InputError(f"cannot read PDDL: {type(exc).__name__}: {text}", path)


def _first_line(text: str) -> str:
    return text.strip().split("\n", 1)[0].strip()
