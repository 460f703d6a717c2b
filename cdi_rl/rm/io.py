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
from fractions import Fraction
from pathlib import Path
from typing import Any

from cdi_plan.exceptions import InputError
from cdi_plan.io.files import write_text_atomic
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

    :raises InputError: a key is missing, a formula does not parse, or the machine is invalid.
    """
    try:
        if data.get("format") != FORMAT:
            raise InputError(f"not a reward machine: 'format' must be {FORMAT!r}", path)
        atoms = []
        for text in data["atoms"]:
            atom = parse(text, path)
            if not isinstance(atom, Prop | Compare):
                raise InputError(f"atom {text!r} is not an atomic formula", path)
            atoms.append(atom)
        edges = tuple(
            RMEdge(int(e["source"]), int(e["target"]), parse(e["guard"], path), float(e["reward"]))
            for e in data["edges"]
        )
        states = tuple(parse(s, path) for s in data["states"])
        return RewardMachine(
            tuple(atoms), states, int(data["initial"]), frozenset(data["accepting"]), edges
        )
    except KeyError as e:
        raise InputError(f"reward machine: key {e.args[0]!r} is missing", path) from e
    except (AttributeError, TypeError, ValueError) as e:
        raise InputError(f"reward machine: {e}", path) from e


def write_json(path: str | Path, rm: RewardMachine) -> None:
    """Write ``rm`` to ``path`` as JSON (atomically)."""
    write_text_atomic(path, json.dumps(to_dict(rm), indent=2) + "\n")


def read_plan_json(path: str | Path) -> tuple[list[State], list[Atom]]:
    """Read the states and actions of a plan written by ``cdi-plan --json``.

    :return: the initial state and the state after each step; the step actions.
    :raises InputError: the file is not such a plan.
    """
    name = str(path)
    try:
        data = json.loads(Path(path).read_text(encoding="utf-8"))
        if data.get("status") != "found":
            raise InputError(f"the plan's status is {data.get('status')!r}, not 'found'", name)
        states = [_plan_state(data["initial_state"])]
        actions = []
        for step in data["steps"]:
            actions.append(parse_atom(step["action"]))
            states.append(_plan_state(step["state"]))
    except OSError as e:
        raise InputError(f"cannot read the file: {e.strerror}", name) from None
    except json.JSONDecodeError as e:
        raise InputError(f"not valid JSON: {e.msg}", name, e.lineno, e.colno) from None
    except (KeyError, TypeError, AttributeError, ValueError, ZeroDivisionError) as e:
        raise InputError(f"not a plan written by 'cdi-plan --json' ({e!r})", name) from None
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

    :raises InputError: the file is missing, is not JSON, or is not a machine.
    """
    name = str(path)
    try:
        text = Path(path).read_text(encoding="utf-8")
    except OSError as e:
        raise InputError(f"cannot read: {e.strerror}", name) from e
    try:
        data = json.loads(text)
    except json.JSONDecodeError as e:
        raise InputError(f"not JSON: {e.msg}", name, e.lineno, e.colno) from e
    return from_dict(data, name)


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
