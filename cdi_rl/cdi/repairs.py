"""Repair tests: run ``o_f``'s own executor where an imagined repair of it holds.

An imagined repair of the failed operator ``o_f`` is ``o_f`` plus one literal that was false in
``s_f`` (:mod:`cdi_plan.imagine.hypotheses`). When an episode first reaches a state where a repair's
preconditions hold, the world is snapshotted there; at the episode's end :class:`RepairTests`
runs ``o_f``'s executor from that snapshot on a copy of the world: a success confirms the repair,
a failure refutes it. The test steps count towards the budget.
"""

from __future__ import annotations

from collections.abc import Callable

import gymnasium as gym
import numpy as np

from cdi_plan.domain import Operator
from cdi_plan.imagine.domain import ImaginaryDomain
from cdi_plan.model import Atom, State, Transition
from cdi_rl.envs.executors import Executor, SymbolicDetector, execute

__all__ = ["RepairTests"]


class RepairTests:
    """Test imagined repairs by running ``o_f``'s executor where they hold.

    :param imaginary: ``sigma_im`` (its hypotheses are tested, its failures recorded).
    :param failed: ``o_f``.
    :param executor: ``o_f``'s executor (its budget bounds a test).
    :param make_world: builds a copy of the world's environment (unwrapped) to test in.
    :param detector: observation -> symbolic state.
    :param snapshot: returns the training world's snapshot now.
    """

    def __init__(
        self,
        imaginary: ImaginaryDomain,
        failed: Atom,
        executor: Executor,
        make_world: Callable[[], gym.Env[np.ndarray, np.ndarray]],
        detector: SymbolicDetector,
        snapshot: Callable[[], object],
    ) -> None:
        self.imaginary, self.failed, self.executor = imaginary, failed, executor
        self.make_world, self.detector, self.snapshot = make_world, detector, snapshot
        self.pending: dict[str, object] = {}
        self.tested: set[str] = set()
        self.steps = 0
        """Env steps the tests took (not yet handed to the step count)."""
        self.total = 0
        """Env steps all tests took."""
        self.log: list[str] = []
        self._world: gym.Env[np.ndarray, np.ndarray] | None = None
        self._ops: tuple[int, list[Operator]] = (-1, [])

    def _untested(self) -> list[Operator]:
        version = self.imaginary.version
        if self._ops[0] != version:
            ops = [op for h, op in self.imaginary.hypothesis_operators() if not h.confirmed]
            self._ops = (version, ops)
        return [op for op in self._ops[1] if op.name not in self.tested]

    def watch(self, facts: frozenset[Atom]) -> None:
        """Snapshot the world where an untested repair's preconditions first hold."""
        state = State(facts)
        for op in self._untested():
            if op.name not in self.pending and op.applicable(state, ()):
                self.pending[op.name] = self.snapshot()

    def run(self, budget: int) -> list[Transition]:
        """Run the pending tests that fit in ``budget`` env steps; return what they experienced.

        A test needs the executor's whole budget to be conclusive; one that does not fit waits.
        """
        out: list[Transition] = []
        for name, snap in list(self.pending.items()):
            if budget < self.executor.budget:
                break
            del self.pending[name]
            self.tested.add(name)
            if self._world is None:
                self._world = self.make_world()
            obs, _ = self._world.reset(options={"snapshot": snap})
            result = execute(self._world, self.executor, obs, self.detector)
            self.steps += result.steps
            self.total += result.steps
            budget -= result.steps
            start, end = State(result.start.facts), State(result.end.facts)
            if result.status == "success":
                out.append(Transition(start, end, cost=max(result.steps, 1), episode="test"))
                self.log.append(f"{name}: {self.failed} worked there: confirmed")
            elif result.status in ("timeout", "episode_end"):
                self.imaginary.fail(self.failed, start)
                out.append(Transition(start, end, self.failed, success=False, episode="test"))
                self.log.append(f"{name}: {self.failed} failed there too: refuted")
        return out

    def take_steps(self) -> int:
        """Return the test steps since the last call."""
        steps, self.steps = self.steps, 0
        return steps
