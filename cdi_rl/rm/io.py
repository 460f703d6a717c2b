"""Write reward machines for people to look at: JSON (read back exactly) and Graphviz DOT.

The JSON form (``"format": "cdi-reward-machine/1"``) holds formulas as text in the grammar of
:mod:`cdi_rl.ltl.syntax`::

    {"format": "cdi-reward-machine/1", "atoms": ["(at can table)", ...],
     "initial": 0, "accepting": [3],
     "states": ["F((holding can) & X F (at can drop))", ...],
     "edges": [{"source": 0, "target": 1, "guard": "(holding can)", "reward": 1.0}, ...]}
"""

from __future__ import annotations

import json
import math
from fractions import Fraction
from pathlib import Path
from typing import Any, TypeVar

from cdi_plan.exceptions import InputError
from cdi_plan.io.files import read_utf8, write_text_atomic
from cdi_plan.io.json_strict import loads
from cdi_plan.model import Atom, FluentMap, State, parse_atom
from cdi_rl.ltl import Compare, Prop, parse, to_str
from cdi_rl.rm.machine import RewardMachine, RMEdge

__all__ = ["FORMAT", "from_dict", "read_json", "read_plan_json", "to_dict", "to_dot", "write_json"]

FORMAT = "cdi-reward-machine/1"
"""The value of the ``format`` key of a machine's JSON file."""


def to_dict(rm: RewardMachine) -> dict[str, Any]:
    """Return the JSON-ready form of a machine."""
    return {
        "format": FORMAT,
        "atoms": [to_str(a) for a in rm.atoms],
        "initial": rm.initial,
        "accepting": sorted(rm.accepting),
        "states": [to_str(s) for s in rm.states],
        "edges": [
            {"source": e.source, "target": e.target, "guard": to_str(e.guard), "reward": e.reward}
            for e in rm.edges
        ],
    }


def from_dict(data: Any, path: str | None = None) -> RewardMachine:
    """Rebuild a machine from :func:`to_dict`'s form.

    :raises InputError: a key is missing or of the wrong type, a formula does not parse, or
        the machine is invalid (a state index out of range).
    """
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise InputError(f"not a reward machine: 'format' must be {FORMAT!r}", path)
    _known_keys(data, _KEYS, "", path)
    atoms = []
    for text in _list(data, "atoms", str, path):
        atom = parse(text, path)
        if not isinstance(atom, Prop | Compare):
            raise InputError(f"atom {text!r} is not an atomic formula", path)
        atoms.append(atom)
    edges = tuple(_edge(e, path) for e in _list(data, "edges", dict, path))
    states = tuple(parse(s, path) for s in _list(data, "states", str, path))
    accepting = frozenset(_list(data, "accepting", int, path))
    try:
        return RewardMachine(tuple(atoms), states, _field(data, "initial", int, path), accepting,
                             edges)  # fmt: skip
    except ValueError as e:
        raise InputError(f"reward machine: {e}", path) from None


_KEYS = ("format", "atoms", "initial", "accepting", "states", "edges")
_EDGE_KEYS = ("source", "target", "guard", "reward")


def _known_keys(data: dict[str, Any], keys: tuple[str, ...], at: str, path: str | None) -> None:
    """Refuse a key :func:`to_dict` does not write (a typo would be ignored otherwise)."""
    unknown = sorted(set(data) - set(keys))
    if unknown:
        raise InputError(
            f"reward machine: unknown key '{at}{unknown[0]}'; the keys are {', '.join(keys)}",
            path,
        )


def _edge(data: dict[str, Any], path: str | None) -> RMEdge:
    _known_keys(data, _EDGE_KEYS, "edges[].", path)
    reward = _field(data, "reward", float, path, "edges[].")
    if not math.isfinite(reward):
        raise InputError(f"reward machine: an edge's reward must be finite, not {reward}", path)
    guard = parse(_field(data, "guard", str, path, "edges[]."), path)
    source, target = (_field(data, k, int, path, "edges[].") for k in ("source", "target"))
    return RMEdge(source, target, guard, reward)


T = TypeVar("T")
_KINDS = {str: "a string", int: "an integer", float: "a number", dict: "an object"}


def _field(data: dict[str, Any], key: str, kind: type[T], path: str | None, at: str = "") -> T:
    """Return ``data[key]``, checked to be of ``kind`` (an integer counts as a number)."""
    if key not in data:
        raise InputError(f"reward machine: key '{at}{key}' is missing", path)
    return _checked(data[key], kind, f"'{at}{key}'", path)


def _list(data: dict[str, Any], key: str, kind: type[T], path: str | None) -> list[T]:
    """Return the list ``data[key]``, each item checked to be of ``kind``."""
    items = _field(data, key, list, path)
    return [_checked(item, kind, f"each of '{key}'", path) for item in items]


def _checked(value: Any, kind: type[T], what: str, path: str | None) -> T:
    number = kind is float and isinstance(value, int)
    if isinstance(value, bool) or not (isinstance(value, kind) or number):
        expected = _KINDS.get(kind, "a list")
        raise InputError(f"reward machine: {what} must be {expected}, not {_short(repr(value))}",
                         path)  # fmt: skip
    return float(value) if number else value  # type: ignore[return-value]


def write_json(path: str | Path, rm: RewardMachine) -> None:
    """Write ``rm`` to ``path`` as JSON (atomically)."""
    write_text_atomic(path, json.dumps(to_dict(rm), indent=2) + "\n")


def read_plan_json(path: str | Path) -> tuple[list[State], list[Atom]]:
    """Read the states and actions of a plan written by ``cdi-plan --json``.

    :return: the initial state and the state after each step; the step actions.
    :raises InputError: the file is not such a plan.
    """
    name = str(path)
    data = _read(path)
    if not isinstance(data, dict):
        raise InputError("not a plan written by 'cdi-plan --json': not a JSON object", name)
    if data.get("status") != "found":
        raise InputError(f"the plan's status is {data.get('status')!r}, not 'found'", name)
    try:
        states = [_plan_state(data["initial_state"])]
        actions = []
        for step in data["steps"]:
            actions.append(parse_atom(step["action"]))
            states.append(_plan_state(step["state"]))
    except (InputError, KeyError, TypeError, AttributeError, ValueError, ArithmeticError) as e:
        why = e.message if isinstance(e, InputError) else f"{type(e).__name__}: {e}"
        raise InputError(f"not a plan written by 'cdi-plan --json' ({why})", name) from None
    return states, actions


def _plan_state(data: dict[str, Any]) -> State:
    fluents = {parse_atom(k): _number(v) for k, v in data.get("fluents", {}).items()}
    return State(frozenset(parse_atom(a) for a in data["facts"]), FluentMap(fluents))


def _number(value: object) -> int | Fraction:
    if isinstance(value, bool) or not isinstance(value, int | float | str):
        raise ValueError(f"not a number: {value!r}")
    frac = Fraction(value)
    return frac.numerator if frac.denominator == 1 else frac


def read_json(path: str | Path) -> RewardMachine:
    """Read a machine written by :func:`write_json`.

    :raises InputError: the file is missing, is not UTF-8 JSON, or is not a machine; never
        another exception, whatever the file holds.
    """
    return from_dict(_read(path), str(path))


def _read(path: str | Path) -> Any:
    """Return the JSON value of a UTF-8 file, strictly (:func:`cdi_plan.io.json_strict.loads`)."""
    try:
        return loads(read_utf8(path))
    except InputError as e:
        raise e.located(str(path)) from None


def to_dot(rm: RewardMachine, name: str = "reward_machine") -> str:
    """Return Graphviz DOT text: accepting states doubly circled, dead states grey.

    Each state shows its number and remaining formula; each edge its guard and reward.
    """
    dead = rm.dead
    lines = [f"digraph {json.dumps(name)} {{", "  rankdir=LR;", '  node [fontname="Helvetica"];']
    lines.append('  start [shape=point, label=""];')
    for u, formula in enumerate(rm.states):
        shape = "doublecircle" if u in rm.accepting else "circle"
        style = ', style=filled, fillcolor="#dddddd"' if u in dead else ""
        label = json.dumps(f"{u}\n{_short(to_str(formula))}")
        lines.append(f"  {u} [shape={shape}, label={label}{style}];")
    lines.append(f"  start -> {rm.initial};")
    for e in rm.edges:
        label = json.dumps(f"{to_str(e.guard)} / {e.reward:g}")
        lines.append(f"  {e.source} -> {e.target} [label={label}];")
    lines.append("}")
    return "\n".join(lines) + "\n"


def _short(text: str, limit: int = 48) -> str:
    return text if len(text) <= limit else text[: limit - 1] + "…"
