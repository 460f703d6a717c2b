"""What a planner call returns: a status, the steps, their cost and the states they lead to."""

from __future__ import annotations

import enum
from dataclasses import dataclass, replace
from fractions import Fraction
from typing import Any

from cdi_plan.model import Atom, Number, State

__all__ = ["PlanResult", "PlanStatus", "state_to_json"]


class PlanStatus(enum.Enum):
    """How a planner call ended."""

    FOUND = "found"
    """A plan was found (and validated against the domain)."""
    UNSOLVABLE = "unsolvable"
    """The engine proved that no plan exists."""
    TIMEOUT = "timeout"
    """The engine ran out of time (no conclusion about solvability)."""
    ERROR = "error"
    """The engine ended without a plan or a proof (crash, unsupported input); see ``message``."""


@dataclass(frozen=True, slots=True)
class PlanResult:
    """The outcome of one planner call.

    :ivar status: how the call ended.
    :ivar steps: the ground actions in order (empty unless ``FOUND``; also empty when the initial
        state already satisfies the goal).
    :ivar states: the symbolic state after each step, computed from our domain's effects (the
        same length as ``steps``); the imaginary states a reward machine is built from. Empty
        when not computed (the solving check replays its plans in another domain).
    :ivar cost: the plan's cost from the domain's operator costs (1 per step for an operator
        without a cost); ``None`` unless ``FOUND``.
    :ivar engine: the engine that produced the result.
    :ivar time: wall-clock seconds of the engine call (0 for a cache hit's own cost; see
        ``cached``).
    :ivar cached: whether the result came from a plan cache.
    :ivar message: why the call ended without a plan, or engine notes.
    """

    status: PlanStatus
    steps: tuple[Atom, ...] = ()
    states: tuple[State, ...] = ()
    cost: Number | None = None
    engine: str = ""
    time: float = 0.0
    cached: bool = False
    message: str = ""

    @property
    def found(self) -> bool:
        """Return whether a plan was found."""
        return self.status is PlanStatus.FOUND

    def __len__(self) -> int:
        return len(self.steps)

    def as_cached(self, seconds: float) -> PlanResult:
        """Return this result marked as served from a cache in ``seconds``."""
        return replace(self, cached=True, time=seconds)

    def to_json(self) -> dict[str, Any]:
        """Return a JSON-ready dictionary of this result.

        Steps are ``(action arg ...)`` strings, each with the state after it when known (sorted
        facts and a fluent map); the cost is an int or a fraction string such as ``"21/20"``.
        """
        steps: list[dict[str, Any]] = [{"action": str(a)} for a in self.steps]
        for step, state in zip(steps, self.states, strict=False):
            step["state"] = state_to_json(state)
        return {
            "status": self.status.value,
            "engine": self.engine,
            "time": round(self.time, 6),
            "cached": self.cached,
            "cost": _json_number(self.cost),
            "message": self.message,
            "steps": steps,
        }


def _json_number(value: Number | None) -> int | str | None:
    if value is None:
        return None
    frac = Fraction(value)
    return frac.numerator if frac.denominator == 1 else str(frac)


def state_to_json(state: State) -> dict[str, Any]:
    """Return ``state`` as ``{"facts": [sorted atoms], "fluents": {fluent: value}}``."""
    return {
        "facts": sorted(str(a) for a in state.facts),
        "fluents": {str(f): _json_number(v) for f, v in sorted(state.fluents.items())},
    }
