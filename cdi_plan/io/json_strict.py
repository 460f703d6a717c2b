"""Strict JSON: what Python's reader lets pass, refused with the line and column it is at.

Python's :mod:`json` keeps the last of a key given twice, reads ``NaN`` and ``Infinity``, turns
``1e400`` into ``inf`` and overflows the stack on deep nesting. :func:`loads` refuses each of
them with an :class:`~cdi_plan.exceptions.InputError` whose line and column are those of the
key or number at fault (``m.json:3:7: the key 'state' appears twice in one object``). The
reading itself is Python's C decoder; the position is found only once an error is raised, by a
scan of the text (:func:`_locate`), so a valid file costs nothing more.
"""

from __future__ import annotations

import json
import re
import sys
from collections.abc import Callable
from typing import Any

from cdi_plan.exceptions import InputError

__all__ = ["bounded_float", "bounded_int", "decoder", "loads"]

_LARGEST = sys.float_info.max
_MAX_DIGITS = 400
_RANGE = "is out of range: cdi accepts numbers up to 1.8e308"


def bounded_float(text: str) -> float:
    """Return a JSON number with a fraction or exponent as a finite float.

    :raises InputError: it is beyond a double's range (``1e400``).
    """
    value = float(text)
    if abs(value) > _LARGEST:
        raise InputError(f"{_short(text)} {_RANGE}")
    return value


def bounded_int(text: str) -> int:
    """Return a JSON integer, refused beyond a double's range (as :func:`bounded_float`)."""
    if len(text) > _MAX_DIGITS or abs(value := int(text)) > _LARGEST:
        raise InputError(f"{_short(text)} {_RANGE}")
    return value


def _short(text: str) -> str:
    return text if len(text) <= 24 else f"{text[:12]}...{text[-6:]}"


def _constant(name: str) -> Any:
    raise InputError(f"{name} is not a number cdi accepts: use finite numbers")


def _unique_keys(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    """Build a JSON object, refusing a key given twice (JSON would keep the last silently)."""
    out: dict[str, Any] = {}
    for key, value in pairs:
        if key in out:
            raise InputError(f"the key {key!r} appears twice in one object")
        out[key] = value
    return out


def decoder(
    parse_float: Callable[[str], Any] = bounded_float,
    parse_int: Callable[[str], Any] = bounded_int,
) -> json.JSONDecoder:
    """Return a strict decoder for :func:`loads` (numbers read by the two functions given).

    :param parse_float: reads a number with a fraction or exponent; raises
        :class:`~cdi_plan.exceptions.InputError` for one it refuses.
    :param parse_int: likewise for an integer.
    """
    return json.JSONDecoder(
        parse_float=parse_float,
        parse_int=parse_int,
        parse_constant=_constant,
        object_pairs_hook=_unique_keys,
    )


_DEFAULT = decoder()


def loads(text: str, strict: json.JSONDecoder | None = None) -> Any:
    """Return the JSON value of ``text``, strictly (see the module).

    :param strict: a decoder made by :func:`decoder` (the default reads floats and ints).
    :raises InputError: the text is not JSON, or holds a key given twice, ``NaN``,
        ``Infinity``, a number the decoder refuses, or nesting deeper than Python's stack; with
        the line and column in ``text`` where known (no path: the caller adds it).
    """
    dec = strict or _DEFAULT
    try:
        return dec.decode(text)
    except json.JSONDecodeError as e:
        raise InputError(f"not valid JSON: {e.msg}", None, e.lineno, e.colno) from None
    except RecursionError:
        raise InputError("not valid JSON: nested too deeply to read") from None
    except InputError as e:
        at = _locate(text, dec)
        raise (e if at is None else e.located(None, *at)) from None


_TOKEN = re.compile(
    r'\s+|"(?:[^"\\]|\\.)*"|-?(?:0|[1-9]\d*)(?P<real>\.\d+)?(?P<exp>[eE][-+]?\d+)?'
    r"|NaN|-?Infinity|true|false|null|[{}\[\]:,]",
    re.DOTALL,
)


def _locate(text: str, dec: json.JSONDecoder) -> tuple[int, int] | None:
    """Return the line and column of the first key given twice or number refused in ``text``.

    A scan by tokens, without recursion (so deep nesting is no problem); ``None`` when the scan
    meets no such thing before the text stops being JSON.
    """
    stack: list[set[str] | None] = []
    previous = ""
    pos = 0
    while pos < len(text):
        m = _TOKEN.match(text, pos)
        if m is None:
            return None
        token, pos = m.group(), m.end()
        if token.isspace():
            continue
        if token[0] in "{[":
            stack.append(set() if token == "{" else None)
        elif token[0] in "}]" and stack:
            stack.pop()
        elif token[0] == '"':
            keys = stack[-1] if stack else None
            if keys is not None and previous in ("{", ","):
                key = json.loads(token)
                if key in keys:
                    return _line_column(text, m.start())
                keys.add(key)
        elif _refused(token, m, dec):
            return _line_column(text, m.start())
        previous = token
    return None


def _refused(token: str, m: re.Match[str], dec: json.JSONDecoder) -> bool:
    """Return whether the decoder refuses the number or constant ``token``."""
    if token in ("true", "false", "null", ":", ","):
        return False
    if token in ("NaN", "Infinity", "-Infinity"):
        return True
    read = dec.parse_float if m.group("real") or m.group("exp") else dec.parse_int
    try:
        read(token)
    except InputError:
        return True
    except (ValueError, ArithmeticError):  # not ours to judge: the decoder let it pass
        return False
    return False


def _line_column(text: str, index: int) -> tuple[int, int]:
    line = text.count("\n", 0, index) + 1
    return line, index - (text.rfind("\n", 0, index) + 1) + 1
