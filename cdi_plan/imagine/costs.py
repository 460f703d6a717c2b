"""Operator cost updates (the θ rule) and the re-planning schedule ``f_p`` of CDI.

**Cost rule.** After every episode, ``R̄`` is the mean episodic return over the last ``T_e``
episodes. Once a previous mean exists: if ``R̄`` is strictly greater than it, the cost ``C`` of
every operator in the current imaginary plan becomes ``C / θ``; otherwise (equal or lower) it
becomes ``C · θ``. Other operators keep their cost. Defaults ``T_e = 5``, ``θ = 1.05``.
Arithmetic is exact (:class:`~fractions.Fraction`; a float return enters with its exact binary
value), so ``k`` divisions then ``k`` multiplications give back the original cost exactly.

**Re-planning schedule.** ``f_p`` re-plans in episode 0 and in the episodes
``⌊scale · base^k⌋``, ``k = 0, 1, 2, ...``: with the defaults (``base = 2``) episodes 0, 1, 2,
4, 8, 16, ...; ``n`` episodes re-plan ``O(log n)`` times.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Literal

from cdi_plan.domain import Domain
from cdi_plan.model import Number

__all__ = [
    "CostRule",
    "CostRuleConfig",
    "CostUpdate",
    "ReplanSchedule",
    "scale_costs",
    "update_costs",
]


def _positive(value: Fraction, what: str) -> None:
    if value <= 0:
        raise ValueError(f"{what} must be positive, not {value}")


@dataclass(frozen=True, slots=True)
class CostRuleConfig:
    """Parameters of the θ rule."""

    window: int = 5
    """``T_e``: how many recent episodes the mean return is taken over."""
    theta: Fraction = Fraction(21, 20)
    """``θ > 1``: the factor costs are divided (improvement) or multiplied (none) by."""
    windows: Literal["sliding", "disjoint"] = "sliding"
    """``sliding``: update after every episode, comparing the mean of the last ``T_e`` episodes
    with the mean one episode earlier; ``disjoint``: update every ``T_e`` episodes, comparing
    consecutive non-overlapping windows."""

    def __post_init__(self) -> None:
        if self.window < 1:
            raise ValueError(f"window (T_e) must be at least 1, not {self.window}")
        if Fraction(self.theta) <= 1:
            raise ValueError(f"theta must be greater than 1, not {self.theta}")
        if self.windows not in ("sliding", "disjoint"):
            raise ValueError(f"windows must be 'sliding' or 'disjoint', not {self.windows!r}")


def update_costs(
    costs: Mapping[str, Number], operators: Iterable[str], improved: bool, theta: Number
) -> dict[str, Number]:
    """Return ``costs`` with each of ``operators`` scaled by the θ rule.

    Each named operator's cost is divided by ``theta`` if ``improved``, else multiplied by it;
    names not in ``costs`` are ignored.
    """
    factor = 1 / Fraction(theta) if improved else Fraction(theta)
    out = dict(costs)
    for name in set(operators):
        if name in out:
            out[name] = _exact(Fraction(out[name]) * factor)
    return out


def scale_costs(domain: Domain, operators: Iterable[str], factor: Number) -> Domain:
    """Return ``domain`` with the cost of each named operator multiplied by ``factor``.

    An operator without a cost counts as cost 1.
    """
    names = set(operators)
    f = Fraction(factor)
    _positive(f, "factor")
    return domain.with_operators(
        op.with_cost(_exact(Fraction(1 if op.cost is None else op.cost) * f))
        if op.name in names
        else op
        for op in domain.operators
    )


def _exact(value: Fraction) -> Number:
    return value.numerator if value.denominator == 1 else value


@dataclass(frozen=True, slots=True)
class CostUpdate:
    """One application of the θ rule.

    :ivar improved: whether the mean return strictly improved on the previous mean.
    :ivar factor: ``1/θ`` when improved, else ``θ``.
    :ivar operators: the operators of the current imaginary plan, whose costs change.
    :ivar mean: the mean return of the current window.
    :ivar previous: the mean it was compared with.
    """

    improved: bool
    factor: Fraction
    operators: frozenset[str]
    mean: Fraction
    previous: Fraction

    def apply(self, costs: Mapping[str, Number]) -> dict[str, Number]:
        """Return ``costs`` with this update applied."""
        return {
            k: _exact(Fraction(v) * self.factor) if k in self.operators else v
            for k, v in costs.items()
        }

    def apply_to(self, domain: Domain) -> Domain:
        """Return ``domain`` with this update applied to its operators' costs."""
        return scale_costs(domain, self.operators, self.factor)


class CostRule:
    """Track episodic returns and say, after each episode, how operator costs change."""

    def __init__(self, config: CostRuleConfig | None = None) -> None:
        self.config = config or CostRuleConfig()
        self._recent: deque[Fraction] = deque(maxlen=self.config.window)
        self._previous: Fraction | None = None
        self.episodes = 0

    @property
    def mean(self) -> Fraction | None:
        """Return the mean of the last ``T_e`` returns, or ``None`` before ``T_e`` episodes."""
        if len(self._recent) < self.config.window:
            return None
        return sum(self._recent, Fraction(0)) / len(self._recent)

    def end_episode(self, episode_return: float | Number, plan: Iterable[str]) -> CostUpdate | None:
        """Record one episode's return; return the update for the ``plan``'s operators, if due.

        :param plan: the operator names of the current imaginary plan (repeats are fine).
        """
        self._recent.append(Fraction(episode_return))
        self.episodes += 1
        window = self.config.window
        if self.config.windows == "disjoint" and self.episodes % window:
            return None
        mean = self.mean
        if mean is None:
            return None
        previous, self._previous = self._previous, mean
        if previous is None:
            return None
        improved = mean > previous
        theta = Fraction(self.config.theta)
        factor = 1 / theta if improved else theta
        return CostUpdate(improved, factor, frozenset(plan), mean, previous)


@dataclass(frozen=True, slots=True)
class ReplanSchedule:
    """The logarithmic re-planning schedule ``f_p``."""

    base: Fraction = Fraction(2)
    """``> 1``: the ratio between consecutive re-planning episodes."""
    scale: Fraction = Fraction(1)
    """``> 0``: the first re-planning episode after episode 0."""
    always: frozenset[int] = field(default_factory=lambda: frozenset({0}))
    """Episodes that always re-plan (episode 0 by default)."""

    def __post_init__(self) -> None:
        if Fraction(self.base) <= 1:
            raise ValueError(f"base must be greater than 1, not {self.base}")
        _positive(Fraction(self.scale), "scale")

    def due(self, episode: int) -> bool:
        """Return whether episode ``episode`` (0-based) re-plans."""
        if episode in self.always:
            return True
        value = Fraction(self.scale)
        base = Fraction(self.base)
        while int(value) <= episode:
            if int(value) == episode:
                return True
            value *= base
        return False

    def episodes(self, until: int) -> list[int]:
        """Return the re-planning episodes in ``[0, until)``, in order."""
        out = {e for e in self.always if 0 <= e < until}
        value = Fraction(self.scale)
        base = Fraction(self.base)
        while int(value) < until:
            out.add(int(value))
            value *= base
        return sorted(out)
