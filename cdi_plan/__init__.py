"""cdi_plan: symbolic states, operator learning and planning for Curiosity-Driven Imagination.

Importing this package is cheap: it loads neither unified-planning nor torch.
"""

from cdi_plan.exceptions import CdiError, InputError, LearningError, PlanningError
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
