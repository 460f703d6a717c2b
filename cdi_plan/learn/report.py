"""What the learner tells about the operators it learned."""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

from cdi_plan.model import Number

__all__ = ["LearningReport", "OperatorReport"]


@dataclass(frozen=True, slots=True)
class OperatorReport:
    """Statistics of one learned operator."""

    name: str
    """The operator name (before sanitising for PDDL)."""
    source: str
    """``labelled``, ``effects`` or ``grounded`` (added after a failure was overcome)."""
    support: int
    """Transitions that support it."""
    distinct: int
    """Distinct ``(grounding, s, s')`` among them."""
    cost: Number | None
    """The lowest observed cost (the action cost written to PDDL)."""
    mean_cost: Number | None
    """The mean observed cost."""
    excluded: tuple[str, ...]
    """Groundings ruled out by failed executions."""
    unexplained: tuple[str, ...]
    """Observations the learned effects do not reproduce (at most 10): non-STRIPS data."""
    numeric_notes: tuple[str, ...] = ()
    """Numeric trouble: fluents with no consistent effect, effects fitted on too little data."""


@dataclass(frozen=True, slots=True)
class LearningReport:
    """Statistics of one learning run."""

    transitions: int
    failed: int
    unchanged: int
    """Unlabelled transitions with no change (they teach nothing in effects mode)."""
    operators: tuple[OperatorReport, ...]
    unattributed_failures: tuple[str, ...]
    """Failed actions the learner has no lifted operator to constrain."""

    def to_json(self) -> dict[str, Any]:
        """Return a JSON-ready dictionary (exact numbers as ints or floats)."""
        data = asdict(self)
        for op in data["operators"]:
            for key in ("cost", "mean_cost"):
                if op[key] is not None:
                    op[key] = int(op[key]) if op[key] == int(op[key]) else float(op[key])
        return data
