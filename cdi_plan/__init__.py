"""cdi_plan: symbolic states, operator learning and planning for Curiosity-Driven Imagination.

Importing this package is cheap: it loads neither unified-planning nor torch, and the values
below (:mod:`cdi_plan.model`) are imported on first use, so that ``cdi-plan`` can start the JVM
before anything else.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from cdi_plan.exceptions import CdiError, InputError, LearningError, PlanningError

if TYPE_CHECKING:
    from cdi_plan.model import Atom, State, Transition, parse_atom

__all__ = [
    "Atom",
    "CdiError",
    "InputError",
    "LearningError",
    "PlanningError",
    "State",
    "Transition",
    "parse_atom",
]
__version__ = "0.1.0"

_FROM_MODEL = frozenset({"Atom", "State", "Transition", "parse_atom"})


def __getattr__(name: str) -> Any:
    """Import the values of :mod:`cdi_plan.model` when they are first asked for."""
    if name not in _FROM_MODEL:
        raise AttributeError(f"module 'cdi_plan' has no attribute {name!r}")
    from cdi_plan import model

    value = getattr(model, name)
    globals()[name] = value
    return value
