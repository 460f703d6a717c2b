"""What every cdi command shares: exit codes, one error format, Ctrl-C, outputs, progress.

Any click command of cdi (``cdi_rl``'s too) gets the convention by declaring
``@command("cdi-NAME", exit_status="0 ...; 2 bad input; 130 interrupted.")`` (or
``@click.command(name="cdi-NAME", cls=CdiCommand)``):

- **exit status** 0 success, 1 no result (:data:`NO_RESULT`, e.g. unsolvable), 2 bad input
  (:data:`BAD_INPUT`: a file, an option, a missing planner), 3 timeout (:data:`TIMEOUT`), 130
  interrupted (Ctrl-C), 143 terminated (``SIGTERM``); the callback returns its code (``None``:
  0) or raises :class:`Failure`;
- **one error format**, one line on standard error: ``cdi-NAME: FILE:LINE:COL: message`` for an
  :class:`~cdi_plan.exceptions.InputError` with a location, ``cdi-NAME: message`` otherwise, also
  for click's usage errors, a :class:`~cdi_plan.exceptions.CdiError` and an unexpected
  ``OSError`` (never a traceback);
- ``--help`` (or ``-h``) shows every option's default;
- Ctrl-C and ``SIGTERM`` unwind the stack, so atomic outputs (:mod:`cdi_plan.io.files`) remove
  their temporary files and keep the old output, then print one line;
- outputs are checked before any work (:func:`check_outputs`), ``-`` meaning standard output;
- a progress bar (tqdm) on standard error for long commands, off when standard error is not a
  terminal or with ``--no-progress`` (:func:`progress_option`, :func:`progress`).

Commands validate their options (click types such as :class:`Seconds`) before importing what is
heavy (unified-planning, the learner), so a bad option is answered at once.
"""

from __future__ import annotations

import contextlib
import math
import os
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from types import FrameType
from typing import IO, TYPE_CHECKING, Any, NoReturn, TypeVar

import click

from cdi_plan.exceptions import CdiError, InputError
from cdi_plan.io.files import output_target, write_text_atomic

__all__ = [
    "BAD_INPUT",
    "INTERRUPTED",
    "NO_RESULT",
    "OK",
    "TERMINATED",
    "TIMEOUT",
    "CdiCommand",
    "Failure",
    "FiniteFloat",
    "Seconds",
    "check_outputs",
    "command",
    "elapsed",
    "on_interrupt",
    "open_input",
    "progress",
    "progress_bar",
    "progress_option",
    "write_output",
]

OK = 0
NO_RESULT = 1
BAD_INPUT = 2
TIMEOUT = 3
INTERRUPTED = 130
TERMINATED = 143

F = TypeVar("F", bound=Callable[..., Any])
T = TypeVar("T")


class Failure(Exception):
    """Stop a command with one line on standard error and an exit status.

    :param message: what went wrong (printed after ``cdi-NAME: ``).
    :param code: the exit status.
    """

    def __init__(self, message: str, code: int = BAD_INPUT) -> None:
        super().__init__(message)
        self.message = message
        self.code = code


class _Terminated(BaseException):
    """Raised by the ``SIGTERM`` handler, so that the stack unwinds as for Ctrl-C."""


class CdiCommand(click.Command):
    """A click command that follows cdi's CLI convention (see the module documentation)."""

    def __init__(
        self, name: str | None, context_settings: dict[str, Any] | None = None, **kwargs: Any
    ) -> None:
        settings: dict[str, Any] = {"help_option_names": ["-h", "--help"], "show_default": True}
        settings.update(context_settings or {})
        super().__init__(name, context_settings=settings, **kwargs)

    def invoke(self, ctx: click.Context) -> Any:
        """Run the callback; turn what it raises into a :class:`Failure` (see :meth:`main`)."""
        try:
            return super().invoke(ctx)
        except (Failure, click.exceptions.Exit, click.ClickException):
            raise
        except KeyboardInterrupt:
            raise Failure("interrupted", INTERRUPTED) from None
        except InputError as e:
            raise Failure(str(e), BAD_INPUT) from None
        except CdiError as e:
            raise Failure(str(e), BAD_INPUT) from None
        except BrokenPipeError:
            raise _BrokenPipe() from None
        except OSError as e:
            where = f"{e.filename}: " if e.filename else ""
            raise Failure(f"{where}{e.strerror or e}", BAD_INPUT) from None

    def main(  # type: ignore[override]
        self,
        args: Sequence[str] | None = None,
        prog_name: str | None = None,
        **extra: Any,
    ) -> NoReturn:
        """Parse ``args``, run the command and exit with its status; errors print one line."""
        name = self.name or prog_name or "cdi"
        with _terminate_as_exception():
            try:
                rv = super().main(args, prog_name, standalone_mode=False, **extra)
                code = rv if isinstance(rv, int) else OK
            except Failure as e:
                code = _report(name, e.message, e.code)
            except click.UsageError as e:
                code = _report(name, f"{_sentence(e.format_message())} (see {name} --help)", 2)
            except click.ClickException as e:
                code = _report(name, e.format_message(), e.exit_code)
            except (click.exceptions.Abort, KeyboardInterrupt):
                code = _report(name, "interrupted", INTERRUPTED)
            except _Terminated:
                code = _report(name, "terminated", TERMINATED)
            except _BrokenPipe:
                code = _quiet_broken_pipe()
        sys.exit(code)


@contextlib.contextmanager
def on_interrupt(note: Callable[[], str]) -> Iterator[None]:
    """Say, when Ctrl-C or ``SIGTERM`` stops the block, what was kept and how to go on.

    The line becomes ``cdi-NAME: interrupted: NOTE`` (``terminated: NOTE``), the exit status
    130 (143) as ever; ``note()`` is called once the stack has unwound (so it sees what the
    interrupted code left on disk).
    """
    try:
        yield
    except KeyboardInterrupt:
        raise Failure(f"interrupted: {note()}", INTERRUPTED) from None
    except _Terminated:
        raise Failure(f"terminated: {note()}", TERMINATED) from None


def command(name: str, exit_status: str) -> Callable[[Callable[..., Any]], CdiCommand]:
    """Return a decorator making a :class:`CdiCommand` called ``name``.

    :param exit_status: what each exit status means for this command, shown by ``--help``
        after ``Exit status:``.
    """
    return click.command(name=name, cls=CdiCommand, epilog=f"Exit status: {exit_status}")


class _BrokenPipe(Exception):
    """Standard output was closed by its reader (``cdi-walk ... | head``)."""


def _sentence(message: str) -> str:
    """Return click's message as a clause: no final full stop, lower-case first letter."""
    text = message.rstrip(".")
    return text[:1].lower() + text[1:]


def _report(name: str, message: str, code: int) -> int:
    click.echo(f"{name}: {' '.join(message.split())}", err=True)
    return code


def _quiet_broken_pipe() -> int:
    """Exit quietly when the reader of standard output has gone (as ``head`` makes it go)."""
    with contextlib.suppress(OSError, ValueError):
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    return 128 + signal.SIGPIPE


@contextlib.contextmanager
def _terminate_as_exception() -> Iterator[None]:
    """Make ``SIGTERM`` raise, so ``finally`` blocks run (the main thread only)."""

    def handler(signum: int, frame: FrameType | None) -> None:
        raise _Terminated()

    try:
        previous = signal.signal(signal.SIGTERM, handler)
    except ValueError:  # not the main thread: leave signals alone
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


if TYPE_CHECKING:
    _FloatParam = click.ParamType[float]
else:  # click < 8.2 has no generic ParamType
    _FloatParam = click.ParamType


class FiniteFloat(_FloatParam):
    """A finite number within ``[low, high]`` (``(low, high]`` with ``low_open``).

    ``inf``, ``nan`` and ``1e30`` are refused as the option's usage error, not later as a crash.
    """

    name = "number"

    def __init__(self, low: float, high: float, *, low_open: bool = False) -> None:
        self.low, self.high, self.low_open = low, high, low_open

    def convert(
        self, value: Any, param: click.Parameter | None, ctx: click.Context | None
    ) -> float:
        """Return ``value`` as a float, or fail with the option's usage error."""
        try:
            number = float(value)
        except (TypeError, ValueError):
            number = math.nan
        above = number > self.low if self.low_open else number >= self.low
        if not (math.isfinite(number) and above and number <= self.high):
            bounds = f"{'(' if self.low_open else '['}{self.low:g}, {self.high:g}]"
            self.fail(f"{value!r} is not {self.what} in {bounds}", param, ctx)
        return number

    @property
    def what(self) -> str:
        """Return what the option takes, for messages."""
        return "a number"


class Seconds(FiniteFloat):
    """A number of seconds: finite, positive and at most :attr:`LIMIT`."""

    name = "seconds"
    LIMIT = 10_000_000.0
    """The largest duration accepted (about 115 days)."""

    def __init__(self) -> None:
        super().__init__(0.0, self.LIMIT, low_open=True)

    @property
    def what(self) -> str:
        """Return what the option takes, for messages."""
        return "a number of seconds"


def check_outputs(outputs: Mapping[str, str | None], inputs: Iterable[str] = ()) -> None:
    """Check, before any work, that every output can be written and destroys no input.

    :param outputs: option name (for messages) to path; ``None``: not given, ``-``: standard
        output.
    :param inputs: the input paths (``-``, standard input, is skipped).
    :raises Failure: an output is a folder, FIFO, device or socket, its folder is missing, it
        is one of the inputs (the same file, by inode: through a link too), two outputs are one
        file, or two outputs are standard output.
    """
    seen: dict[tuple[int, int] | str, str] = {}
    for option, path in outputs.items():
        if path is None:
            continue
        if path == "-":
            if "-" in seen:
                raise Failure(f"{seen['-']} and {option} cannot both be standard output ('-')")
            seen["-"] = option
            continue
        if not path:
            raise Failure(f"{option} '': an empty name is not a file cdi can write")
        target = output_target(path)
        key: tuple[int, int] | str = _identity(str(target)) or str(target)
        if key in seen:
            raise Failure(f"{path}: {seen[key]} and {option} name the same file")
        seen[key] = option
        for source in inputs:
            if source != "-" and _identity(source) == key:
                raise Failure(
                    f"{path}: {option} is the input {source}: writing it would destroy the input"
                )


def write_output(path: str, text: str) -> None:
    """Write ``text`` to the output ``path`` atomically, ``-`` meaning standard output."""
    if path == "-":
        click.echo(text, nl=False)
    else:
        write_text_atomic(path, text)


def _identity(path: str) -> tuple[int, int] | None:
    try:
        st = os.stat(path)
    except OSError:
        return None
    return st.st_dev, st.st_ino


@contextlib.contextmanager
def open_input(path: str) -> Iterator[IO[bytes]]:
    """Open an input file in binary mode, ``-`` meaning standard input.

    Readers decode what they read themselves, so that a byte that is not UTF-8 is reported
    where it is (a text stream decodes ahead, by blocks).

    :raises InputError: the file cannot be opened.
    """
    if path == "-":
        yield click.get_binary_stream("stdin")
        return
    try:
        f = open(path, "rb")
    except OSError as e:
        raise InputError(f"cannot read the file: {e.strerror or e}", path) from None
    with f:
        yield f


def progress_option(f: F) -> F:
    """Add ``--no-progress`` to a command."""
    option = click.option(
        "--no-progress",
        is_flag=True,
        help="Show no progress bar (none is shown when standard error is not a terminal).",
    )
    return option(f)


def progress(
    items: Iterable[T],
    *,
    enabled: bool,
    total: float | None = None,
    unit: str = "it",
    desc: str | None = None,
) -> Iterator[T]:
    """Yield ``items``, counting them on a progress bar (see :func:`progress_bar`)."""
    with progress_bar(enabled=enabled, total=total, unit=unit, desc=desc) as update:
        for item in items:
            yield item
            update(1)


@contextlib.contextmanager
def progress_bar(
    *,
    enabled: bool,
    total: float | None = None,
    unit: str = "it",
    desc: str | None = None,
    unit_scale: bool = False,
) -> Iterator[Callable[[float], object]]:
    """Yield ``update(n)`` of a tqdm bar on standard error, or a no-op.

    The bar is shown when ``enabled`` and standard error is a terminal, after a second (a quick
    command shows none), and is erased at the end.
    """
    if not enabled or not sys.stderr.isatty():
        yield lambda n: None
        return
    from tqdm import tqdm

    bar = tqdm(
        total=total,
        unit=unit,
        desc=desc,
        unit_scale=unit_scale,
        file=sys.stderr,
        leave=False,
        delay=1.0,
        dynamic_ncols=True,
    )
    try:
        yield bar.update
    finally:
        bar.close()


@contextlib.contextmanager
def elapsed(*, enabled: bool, limit: float, desc: str) -> Iterator[None]:
    """Show the seconds spent in the block against ``limit`` (a planner has no other measure)."""
    with progress_bar(enabled=enabled, total=limit, unit="s", desc=desc) as update:
        stop = threading.Event()

        def tick() -> None:
            start = last = time.monotonic()
            while not stop.wait(0.5):
                now = time.monotonic()
                update(min(now, start + limit) - last)
                last = min(now, start + limit)

        thread = threading.Thread(target=tick, daemon=True)
        thread.start()
        try:
            yield
        finally:
            stop.set()
            thread.join()
