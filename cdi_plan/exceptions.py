"""The one exception tree of cdi.

Every error raised on purpose by cdi derives from :class:`CdiError`. Errors about a user's input
carry where the problem is and print compiler-style::

    transitions.jsonl:3: 'next_state' is missing
"""

from __future__ import annotations

__all__ = ["CdiError", "InputError", "LearningError", "PlanningError"]


class CdiError(Exception):
    """Root of every error cdi raises on purpose."""


class InputError(CdiError):
    """Bad user input: a file, a line, an atom string, an option.

    :param message: what is wrong and, where it helps, how to fix it.
    :param path: the file the input came from (``"<stdin>"`` for standard input), if any.
    :param line: 1-based line number, if known.
    :param column: 1-based column number, if known.
    """

    def __init__(
        self,
        message: str,
        path: str | None = None,
        line: int | None = None,
        column: int | None = None,
    ) -> None:
        super().__init__(message)
        self.message = message
        self.path = path
        self.line = line
        self.column = column

    def located(
        self, path: str | None = None, line: int | None = None, column: int | None = None
    ) -> InputError:
        """Return a copy of this error with the missing location fields filled in."""
        return type(self)(
            self.message,
            self.path if self.path is not None else path,
            self.line if self.line is not None else line,
            self.column if self.column is not None else column,
        )

    def __str__(self) -> str:
        where = [str(p) for p in (self.path, self.line, self.column) if p is not None]
        return ":".join([*where, ""]) + " " + self.message if where else self.message


class LearningError(CdiError):
    """The learner was used wrongly (e.g. a failed transition without an action)."""


class PlanningError(CdiError):
    """A planner could not be run (missing engine, Java, or an engine crash)."""
