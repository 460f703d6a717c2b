"""What every cdi command shares: error reporting and exit codes.

Exit codes: 0 success, 1 no result (e.g. unsolvable), 2 bad input, 3 timeout.
"""

from __future__ import annotations

import sys
from collections.abc import Iterator
from contextlib import contextmanager
from typing import IO

import click

from cdi_plan.exceptions import CdiError, InputError

__all__ = ["BAD_INPUT", "NO_RESULT", "TIMEOUT", "fail", "open_input", "reporting_errors"]

NO_RESULT = 1
BAD_INPUT = 2
TIMEOUT = 3


def fail(message: str, code: int = BAD_INPUT) -> None:
    """Print ``message`` as one line on standard error and exit with ``code``."""
    click.echo(message.replace("\n", " "), err=True)
    sys.exit(code)


@contextmanager
def reporting_errors() -> Iterator[None]:
    """Turn cdi errors into one line on standard error and exit code 2 (never a traceback)."""
    try:
        yield
    except InputError as e:
        fail(str(e), BAD_INPUT)
    except CdiError as e:
        fail(f"error: {e}", BAD_INPUT)
    except KeyboardInterrupt:
        fail("interrupted", 130)


@contextmanager
def open_input(path: str) -> Iterator[IO[str]]:
    """Open a text input file, ``-`` meaning standard input.

    :raises InputError: the file cannot be read.
    """
    if path == "-":
        yield click.get_text_stream("stdin")
        return
    try:
        stream = open(path, encoding="utf-8")
    except OSError as e:
        raise InputError(f"cannot read the file: {e.strerror}", path) from None
    try:
        yield stream
    except UnicodeDecodeError:
        raise InputError("not a UTF-8 text file", path) from None
    finally:
        stream.close()
