"""Episode wrappers of a learning task: start in ``s_f``, succeed on ``β``, keep the env's own end.

:class:`ResetInto` starts every episode in a world snapshot (the failure state ``s_f``);
:class:`TaskSuccess` sets SB3's ``info["is_success"]`` to whether a test (``β``) holds in the
state :class:`~cdi_rl.envs.perception.Perceive` saw;
:class:`EnvTermination` copies the environment's own ``terminated`` into ``info`` below the
reward-machine wrapper, whose ``terminated`` also covers the machine.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, Literal

import gymnasium as gym
import numpy as np

from cdi_plan.exceptions import InputError
from cdi_plan.problem import Goal
from cdi_rl.envs.perception import percept

__all__ = ["EnvTermination", "ResetInto", "TaskSuccess"]


class EnvTermination(gym.Wrapper[Any, Any, Any, Any]):
    """Copy the environment's own ``terminated`` into ``info["env_terminated"]``.

    Put it *under* the reward-machine wrapper, whose ``terminated`` also covers the machine.
    """

    def step(self, action: Any) -> tuple[Any, Any, bool, bool, dict[str, Any]]:
        """Step and record the env's termination."""
        obs, reward, terminated, truncated, info = self.env.step(action)
        return obs, reward, terminated, truncated, {**info, "env_terminated": bool(terminated)}


class ResetInto(gym.Wrapper[Any, Any, Any, Any]):
    """Start every episode in a world snapshot: a failure state ``s_f``, or one of several.

    :param env: the world (it resets into ``options={"snapshot": s}``).
    :param snapshots: the snapshots to draw from (one: every episode starts there).
    :param order: ``"random"``: a uniform draw at every reset (training from a pool);
        ``"cycle"``: each in turn, from the first (an evaluation, once from each).
    :param seed: the draws' seed.
    """

    def __init__(
        self,
        env: gym.Env[Any, Any],
        snapshots: Sequence[object],
        *,
        order: Literal["random", "cycle"] = "random",
        seed: int = 0,
    ) -> None:
        super().__init__(env)
        self.snapshots: tuple[object, ...] = tuple(snapshots)
        if not self.snapshots:
            raise InputError("ResetInto needs at least one snapshot")
        self.order = order
        self._rng = np.random.default_rng(seed)
        self._next = 0

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Any, dict[str, Any]]:
        """Reset into the next snapshot (other options are an error)."""
        if options:
            raise InputError(f"ResetInto takes no reset options, got {sorted(options)}")
        return self.env.reset(seed=seed, options={"snapshot": self._draw()})

    def _draw(self) -> object:
        n = len(self.snapshots)
        if n == 1:
            return self.snapshots[0]
        if self.order == "cycle":
            snap, self._next = self.snapshots[self._next], (self._next + 1) % n
            return snap
        return self.snapshots[int(self._rng.integers(n))]


class TaskSuccess(gym.Wrapper[Any, Any, Any, Any]):
    """Set ``info["is_success"]`` (SB3's key) to whether the goal (``β``) holds.

    The state is the one :class:`~cdi_rl.envs.perception.Perceive` saw below this wrapper.

    :ivar goal: the test; the loop may point it at another goal between episodes.
    """

    def __init__(self, env: gym.Env[Any, Any], goal: Goal) -> None:
        super().__init__(env)
        self.goal = goal

    def step(self, action: Any) -> tuple[Any, Any, bool, bool, dict[str, Any]]:
        """Step and test the goal."""
        obs, reward, terminated, truncated, info = self.env.step(action)
        return obs, reward, terminated, truncated, {**info, "is_success": self.goal(percept(info))}
