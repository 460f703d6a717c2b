"""The values CDI passes around: the Stretch-IPT, an imagined plan, the learned policy, the outcome.

Needs numpy only at import; :class:`LearnedPolicy` holds a SAC model (SB3's or SBX's).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from cdi_plan.domain import Operator
from cdi_plan.imagine.domain import ImaginaryDomain
from cdi_plan.model import Atom, State
from cdi_plan.problem import Goal
from cdi_rl.envs.executors import SymbolicDetector
from cdi_rl.learning.rewards import DenseWaypoints
from cdi_rl.rm.machine import RewardMachine

if TYPE_CHECKING:
    from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm

__all__ = ["Discovery", "ImaginedPlan", "LearnedPolicy", "StretchIPT"]


@dataclass(frozen=True, slots=True)
class StretchIPT:
    """What Algorithm 1 hands to CDI when an executor fails.

    :ivar failed: the failed grounding ``o_f``, e.g. ``reach_drop(gripper,can,pick_bin,drop_bin)``.
    :ivar status: how its executor failed (``timeout``, ``not_applicable``, ``wrong_effects``).
    :ivar start: the failure state ``s_f`` as the detector saw it.
    :ivar snapshot: the world's snapshot at ``s_f`` (episodes reset into it).
    :ivar goal: ``β``: ``o_f``'s effects and what the rest of the plan needs of them.
    :ivar rest: the plan's steps after ``o_f``.
    :ivar origin: the observation at ``s_f``.
    """

    failed: Atom
    status: str
    start: State
    snapshot: object
    goal: Goal
    rest: tuple[Atom, ...]
    origin: np.ndarray = field(repr=False, compare=False)

    def goal_state(self) -> State:
        """Return ``s_f`` with ``β`` made true (the one-checkpoint machine's target)."""
        return State((self.start.facts - self.goal.negative) | self.goal.positive)


@dataclass(frozen=True, slots=True)
class ImaginedPlan:
    """An imaginary plan from ``s_f`` and the machine built from it.

    :ivar steps: the plan's actions (empty: no plan, the machine has the one checkpoint ``β``).
    :ivar trace: the symbolic states from ``s_f`` (facts only), one more than ``steps``.
    :ivar machine: the reward machine.
    :ivar waypoints: the dense potential's waypoints.
    """

    steps: tuple[Atom, ...]
    trace: tuple[State, ...]
    machine: RewardMachine
    waypoints: DenseWaypoints

    def text(self) -> str:
        """Return the plan as ``a1 -> a2`` (``(none)`` without one)."""
        return " -> ".join(str(a) for a in self.steps) or "(none)"


class LearnedPolicy:
    """``π`` of ``o_discovery``: the SAC policy with the reward machine it was trained with.

    The policy reads the machine's one-hot, so it tracks the machine along a run: :meth:`start`
    puts it in its initial state, each call steps it on the observation's symbolic state.
    """

    def __init__(
        self,
        model: OffPolicyAlgorithm,
        machine: RewardMachine,
        slots: int,
        detector: SymbolicDetector,
    ) -> None:
        self.model, self.machine, self.slots, self.detector = model, machine, slots, detector
        self._state = machine.initial
        self._first = True

    def start(self) -> None:
        """Begin a run."""
        self._state, self._first = self.machine.initial, True

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        """Return the deterministic action for ``obs``."""
        if self._first:
            self._first = False
        else:
            self._state, _ = self.machine.step(self._state, self.detector(obs))
        one_hot = np.zeros(self.slots, dtype=np.float32)
        one_hot[self._state] = 1.0
        flat = np.concatenate([np.asarray(obs, dtype=np.float32).reshape(-1), one_hot])
        action, _ = self.model.predict(flat, deterministic=True)
        return np.asarray(action)


@dataclass(frozen=True, slots=True, kw_only=True)
class Discovery:
    """The outcome of CDI.

    :ivar operator: ``o_discovery`` (ground: its objects are domain constants), or ``None``
        when the budget ran out first.
    :ivar initiation: ``I`` (the facts of ``s_f``).
    :ivar termination: ``β``.
    :ivar policy: ``π``.
    :ivar steps: env steps taken (``T_adapt`` when it succeeded).
    :ivar success_rate: the last evaluation's success rate.
    :ivar plan: the last imaginary plan.
    :ivar imaginary: the imaginary domain at the end.
    :ivar rows: the evaluation rows (``ADAPT_FIELDS``).
    :ivar mean_length: mean steps of the policy's successful evaluation runs.
    :ivar imagined: whether some imaginary plan was found on the way.
    :ivar failed: the failed grounding ``o_f``.
    :ivar log: what the loop decided on the way (failed imagined steps, dearer hypotheses,
        repair tests, planner trouble), one line each.
    :ivar repair: the confirmed repair of ``o_f`` (its grounding with the literals it needs,
        run by ``o_f``'s executor) when ``o_discovery`` only brings the world to its
        preconditions (``[cdi] delegate_repairs``); ``None`` otherwise.
    """

    operator: Operator | None
    initiation: Goal
    termination: Goal
    policy: LearnedPolicy
    steps: int
    success_rate: float
    plan: ImaginedPlan
    imaginary: ImaginaryDomain = field(repr=False)
    rows: tuple[Mapping[str, float | str], ...] = field(repr=False)
    mean_length: float = 0.0
    imagined: bool = False
    failed: Atom | None = None
    log: tuple[str, ...] = ()
    repair: Operator | None = None

    @property
    def found(self) -> bool:
        """Return whether an operator was discovered."""
        return self.operator is not None
