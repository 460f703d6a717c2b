"""TOML files: read with errors that name the file, line and column, and find a key's line.

:func:`read_toml` never raises anything but :class:`~cdi_plan.exceptions.InputError`: a file
that cannot be read, bytes that are not UTF-8, TOML syntax (with the line and column tomllib
reports), nesting deeper than Python's stack. :func:`key_line` finds the line that sets the key
an error message names, for errors found after parsing (an unknown key, a bad value).
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

from cdi_plan.exceptions import InputError
from cdi_plan.io.files import read_utf8

__all__ = ["key_line", "read_toml"]


def read_toml(path: str | Path) -> tuple[dict[str, Any], str]:
    """Read a TOML file: its tables and its text.

    :raises InputError: the file cannot be read, is not UTF-8 or is not TOML (with the line and
        column TOML reports), never another exception.
    """
    tomllib = _tomllib()
    name = str(path)
    text = read_utf8(path)
    try:
        return tomllib.loads(text), text
    except tomllib.TOMLDecodeError as e:
        message, line, column = _toml_location(str(e), text)
        raise InputError(f"not valid TOML: {message}", name, line, column) from None
    except RecursionError:
        raise InputError("not valid TOML: nested too deeply to read", name) from None


_AT = re.compile(r"\s*\((?:at line (\d+), column (\d+)|at end of document)\)$")


def _toml_location(message: str, text: str) -> tuple[str, int | None, int | None]:
    """Split tomllib's ``"... (at line L, column C)"`` into the message, line and column."""
    m = _AT.search(message)
    if m is None:
        return message, None, None
    if m.group(1) is not None:
        return message[: m.start()], int(m.group(1)), int(m.group(2))
    lines = text.split("\n")
    return message[: m.start()] + " at the end of the file", len(lines), len(lines[-1]) + 1


_KEY = re.compile(r"'([A-Za-z_][\w.]*)(?:\[\])?'|\b([A-Za-z_]\w*(?:\.[A-Za-z_]\w*)+)\b")
_HEADER = re.compile(r"\[\s*([\w.\s]+?)\s*\]")
_ASSIGN = re.compile(r"([\w.\s]+?)\s*=")


def key_line(text: str, message: str) -> int | None:
    """Return the line of ``text`` (TOML) that sets the key an error ``message`` names.

    The key is the first quoted one (``'sac.lerning_rate'``), else the first dotted word
    (``sac.learning_rate must be positive``); it is found under its table header
    (``[sac]`` then ``learning_rate =``), as a dotted key or in an inline table.
    """
    m = _KEY.search(message)
    if m is None:
        return None
    dotted = (m.group(1) or m.group(2)).split(".")
    table: list[str] = []
    for number, line in enumerate(text.splitlines(), 1):
        code = line.split("#", 1)[0].strip()
        header = _HEADER.fullmatch(code)
        if header is not None:
            table = header.group(1).replace(" ", "").split(".")
            if table == dotted:
                return number
            continue
        assign = _ASSIGN.match(code)
        if assign is None:
            continue
        key = table + assign.group(1).replace(" ", "").split(".")
        inline = re.search(rf"[{{,]\s*{re.escape(dotted[-1])}\s*=", code)
        if key == dotted or (key == dotted[: len(key)] and inline is not None):
            return number
    return None


def _tomllib() -> Any:
    """Return the TOML reader: ``tomllib``, or ``tomli`` on Python 3.10."""
    try:
        import tomllib
    except ImportError:  # Python 3.10
        try:
            import tomli as tomllib  # type: ignore[no-redef,unused-ignore]
        except ImportError as e:
            raise ImportError("reading TOML on Python 3.10 needs tomli: pip install tomli") from e
    return tomllib
