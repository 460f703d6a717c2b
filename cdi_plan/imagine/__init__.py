"""The imaginary domain ``sigma_im`` that Curiosity-Driven Imagination plans in while it learns.

- :mod:`~cdi_plan.imagine.domain`: :class:`ImaginaryDomain`, built from the known domain and
  grown from transitions (failures constrain, successes are learned from, merges, pruning);
- :mod:`~cdi_plan.imagine.hypotheses`: the imagined repairs of a failed operator;
- :mod:`~cdi_plan.imagine.costs`: the θ cost rule and the re-planning schedule ``f_p``;
- :mod:`~cdi_plan.imagine.pruning`: operator dominance, so ``sigma_im`` does not bloat.

Pure values and functions (no I/O beyond :meth:`ImaginaryDomain.write`); no unified-planning.
"""

from cdi_plan.imagine.costs import CostRule, CostRuleConfig, ReplanSchedule
from cdi_plan.imagine.domain import ImaginaryConfig, ImaginaryDomain
from cdi_plan.imagine.hypotheses import Hypothesis

__all__ = [
    "CostRule",
    "CostRuleConfig",
    "Hypothesis",
    "ImaginaryConfig",
    "ImaginaryDomain",
    "ReplanSchedule",
]
