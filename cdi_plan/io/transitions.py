"""The transitions JSONL format (see ``docs/transitions.md``): reading and writing.

One JSON object per line with ``state`` and ``next_state`` (required) and ``action``,
``objects``, ``cost``, ``episode``, ``success`` (optional). Errors name the file and line: no
input, however malformed (bad JSON, a key given twice, numbers beyond a double's range, nesting
deeper than Python's stack, bytes that are not UTF-8), raises anything but
:class:`~cdi_plan.exceptions.InputError`. A byte-order mark before the first line is skipped.
"""

from __future__ import annotations

import json
import sys
from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass
from fractions import Fraction
from typing import IO, TypeVar

from cdi_plan.exceptions import InputError
from cdi_plan.io.json_strict import decoder as strict_decoder
from cdi_plan.io.json_strict import loads
from cdi_plan.model import EMPTY_FLUENTS, Atom, FluentMap, Number, State, Transition, parse_atom
from cdi_plan.model import PARSED_ATOMS as _ATOMS

__all__ = ["Record", "iter_records", "number_text", "state_to_json", "transition_to_json"]

T = TypeVar("T", int, Fraction)

KEYS = ("state", "next_state", "action", "objects", "cost", "episode", "success")
_STATE_CACHE_LIMIT = 20_000
_LARGEST = Fraction(sys.float_info.max)
_MAX_DIGITS = 400


@dataclass(frozen=True, slots=True)
class Record:
    """One line of a transitions file.

    :ivar line: the 1-based line number.
    :ivar transition: the transition it holds.
    :ivar objects: the object types it declares (empty when none).
    """

    line: int
    transition: Transition
    objects: Mapping[str, str]


def _float(text: str) -> Fraction:
    """Read a JSON number with a fraction or exponent exactly (``0.1`` is ``1/10``)."""
    mantissa, _, exponent = text.lower().partition("e")
    if len(mantissa) > _MAX_DIGITS or (exponent and abs(int(exponent)) > _MAX_DIGITS):
        raise InputError(f"{_short(text)} is out of range: cdi accepts numbers up to 1.8e308")
    return _bounded(Fraction(text), text)


def _int(text: str) -> int:
    if len(text) > _MAX_DIGITS:
        raise InputError(f"{_short(text)} is out of range: cdi accepts numbers up to 1.8e308")
    return _bounded(int(text), text)


def _bounded(value: T, text: str) -> T:
    if abs(value) > _LARGEST:
        raise InputError(f"{_short(text)} is out of range: cdi accepts numbers up to 1.8e308")
    return value


def _short(text: str) -> str:
    return text if len(text) <= 24 else f"{text[:12]}...{text[-6:]}"


class _Parser:
    """Parse lines, interning states so that equal states share one object."""

    def __init__(self) -> None:
        self._states: dict[tuple[frozenset[Atom], FluentMap], State] = {}
        self._decoder = strict_decoder(parse_float=_float, parse_int=_int)

    def line(self, text: str) -> tuple[Transition, Mapping[str, str]]:
        try:
            data = loads(text.rstrip(), self._decoder)
        except InputError as e:  # a line of its own: its line is the file's, kept by the caller
            raise InputError(e.message, column=e.column) from None
        if not isinstance(data, dict):
            raise InputError("each line must be a JSON object with 'state' and 'next_state'")
        unknown = sorted(set(data) - set(KEYS))
        if unknown:
            raise InputError(
                f"unknown key {unknown[0]!r}: the keys are {', '.join(repr(k) for k in KEYS)}"
            )
        for key in ("state", "next_state"):
            if key not in data:
                raise InputError(f"{key!r} is missing")
        transition = Transition(
            self.state(data["state"], "state"),
            self.state(data["next_state"], "next_state"),
            _action(data.get("action")),
            _cost(data.get("cost")),
            _episode(data.get("episode")),
            _success(data.get("success", True)),
        )
        return transition, _objects(data.get("objects"))

    def state(self, value: object, key: str) -> State:
        facts: list[Atom] = []
        fluents: dict[Atom, Number] = {}
        if isinstance(value, list):
            for item in value:
                if not isinstance(item, str):
                    raise InputError(f"{key!r}: a list state holds atom strings, not {item!r}")
                facts.append(_atom(item, key))
        elif isinstance(value, dict):
            known = _ATOMS.get  # atoms read before: one look-up each (this loop is hot)
            for text, v in value.items():
                atom = known(text) or _atom(text, key)
                if v is True:
                    facts.append(atom)
                elif v is False or v is None:
                    continue
                elif type(v) is int or type(v) is Fraction or isinstance(v, int | Fraction):
                    fluents[atom] = v
                else:
                    raise InputError(
                        f"{key!r}: the value of {text!r} must be true, false or a number, "
                        f"not {_shown(v)}"
                    )
        else:
            raise InputError(f"{key!r} must be an object mapping atoms to values, or a list")
        return self._interned(frozenset(facts), FluentMap(fluents) if fluents else EMPTY_FLUENTS)

    def _interned(self, facts: frozenset[Atom], fluents: FluentMap) -> State:
        cache_key = (facts, fluents)
        state = self._states.get(cache_key)
        if state is None:
            state = State(*cache_key)
            if len(self._states) >= _STATE_CACHE_LIMIT:
                self._states.clear()  # recent states only: memory stays bounded
            self._states[cache_key] = state
        return state


def _atom(text: str, key: str) -> Atom:
    try:
        return parse_atom(text)
    except InputError as e:
        raise InputError(f"{key!r}: {e.message}") from None


def _action(value: object) -> Atom | None:
    if value is None:
        return None
    if not isinstance(value, str):
        raise InputError("'action' must be a string such as \"(pick can table)\"")
    return _atom(value, "action")


def _cost(value: object) -> Number | None:
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, int | Fraction) or value <= 0:
        raise InputError(f"'cost' must be a number > 0, not {_shown(value)}")
    return value


def _episode(value: object) -> str | None:
    if value is None or isinstance(value, str):
        return value
    if isinstance(value, int) and not isinstance(value, bool):
        return str(value)
    raise InputError("'episode' must be a string or an integer")


def _success(value: object) -> bool:
    if not isinstance(value, bool):
        raise InputError("'success' must be true or false")
    return value


def _objects(value: object) -> Mapping[str, str]:
    if value is None:
        return {}
    if not isinstance(value, dict) or not all(
        isinstance(k, str) and isinstance(v, str) for k, v in value.items()
    ):
        raise InputError('\'objects\' must map object names to type names, e.g. {"can": "item"}')
    return value


def _shown(value: object) -> str:
    """Return a short JSON text of a value read from a line (its exact numbers as decimals)."""
    text = json.dumps(value, default=lambda x: float(x) if isinstance(x, Fraction) else str(x))
    return text if len(text) <= 40 else text[:30] + "..." + text[-6:]


def iter_records(
    stream: IO[str] | IO[bytes] | Iterable[str] | Iterable[bytes], path: str = "<input>"
) -> Iterator[Record]:
    """Yield the records of a transitions JSONL stream; blank lines are skipped.

    :param stream: text lines, or UTF-8 encoded lines (a binary file: then a byte that is not
        UTF-8 is reported on its own line).
    :raises InputError: a line is malformed (the error names ``path`` and the line).
    """
    parser = _Parser()
    lines: Iterator[str | bytes] = iter(stream)
    number = 0
    while True:
        try:
            raw = next(lines)
        except StopIteration:
            return
        except UnicodeDecodeError as e:
            raise InputError(f"not UTF-8 text ({e.reason})", path, number + 1) from None
        number += 1
        text = _decoded(raw, path, number)
        if number == 1:
            text = text.removeprefix("\ufeff")
        if not text.strip():
            continue
        try:
            transition, objects = parser.line(text)
        except InputError as e:
            raise e.located(path, number) from None
        yield Record(number, transition, objects)


def _decoded(raw: str | bytes, path: str, number: int) -> str:
    if isinstance(raw, str):
        return raw
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as e:  # the column counts bytes, as read_utf8's does
        byte = raw[e.start : e.start + 1].hex()
        raise InputError(
            f"not UTF-8 text: byte 0x{byte} ({e.reason}); save the file as UTF-8",
            path,
            number,
            e.start + 1,
        ) from None


def number_text(value: Number) -> str:
    """Return the JSON text of an exact number (see ``docs/transitions.md``).

    An integer as an integer; a fraction whose denominator has no prime factor but 2 and 5 as its
    exact decimal expansion (``3/8`` -> ``0.375``); any other fraction as the shortest
    round-tripping double (``1/3`` -> ``0.3333333333333333``: the one inexact case).
    """
    frac = Fraction(value)
    if frac.denominator == 1:
        return str(frac.numerator)
    den, twos, fives = frac.denominator, 0, 0
    while den % 2 == 0:
        den, twos = den // 2, twos + 1
    while den % 5 == 0:
        den, fives = den // 5, fives + 1
    if den != 1:
        return repr(float(frac))
    places = max(twos, fives)
    scaled = abs(frac.numerator) * 10**places // frac.denominator
    digits = str(scaled).rjust(places + 1, "0")
    sign = "-" if frac < 0 else ""
    return f"{sign}{digits[:-places]}.{digits[-places:]}"


def state_to_json(state: State) -> str:
    """Return the JSON text of a state: its true atoms, then its fluents, each sorted."""
    parts = [f"{json.dumps(str(a))}: true" for a in sorted(state.facts)]
    parts += [f"{json.dumps(str(f))}: {number_text(v)}" for f, v in sorted(state.fluents.items())]
    return "{" + ", ".join(parts) + "}"


def transition_to_json(t: Transition, objects: Mapping[str, str] | None = None) -> str:
    """Return the JSONL line (without newline) of ``t``; optional keys only when set."""
    parts = [f'"state": {state_to_json(t.state)}', f'"next_state": {state_to_json(t.next_state)}']
    if t.action is not None:
        parts.append(f'"action": {json.dumps(str(t.action))}')
    if objects:
        parts.append(f'"objects": {json.dumps(dict(sorted(objects.items())))}')
    if t.cost is not None:
        parts.append(f'"cost": {number_text(t.cost)}')
    if t.episode is not None:
        parts.append(f'"episode": {json.dumps(t.episode)}')
    if not t.success:
        parts.append('"success": false')
    return "{" + ", ".join(parts) + "}"
