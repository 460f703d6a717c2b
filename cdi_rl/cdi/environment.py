"""The environment of CDI's modified MDP: every episode starts in ``s_f`` and ends on ``β``.

The wrappers, innermost first: the world (a fresh copy), :class:`~cdi_rl.envs.perception.Perceive`
(the detector, run once per step),
:class:`~cdi_rl.learning.episodes.TaskSuccess` (``info["is_success"]``: ``β`` holds),
:class:`~cdi_rl.learning.episodes.EnvTermination`, the horizon,
:class:`~cdi_rl.learning.episodes.ResetInto` (``s_f``'s snapshot),
:class:`~cdi_rl.cdi.experience.Experience` (``T_k``) and the reward-machine wrapper (the machine's
one-hot in the observation). :class:`IPTEnv` keeps a typed handle on the pieces the loop changes
between episodes.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, Literal

import gymnasium as gym
from gymnasium.wrappers import TimeLimit

from cdi_plan.problem import Goal
from cdi_rl.cdi.experience import Experience
from cdi_rl.cdi.values import StretchIPT
from cdi_rl.envs.executors import SymbolicDetector
from cdi_rl.envs.perception import Perceive, percept
from cdi_rl.learning.episodes import EnvTermination, ResetInto, TaskSuccess
from cdi_rl.rm.machine import RewardMachine
from cdi_rl.rm.wrapper import RewardMachineWrapper

__all__ = ["IPTEnv", "make_ipt_env"]


@dataclass(frozen=True, slots=True)
class IPTEnv:
    """The modified MDP's environment and the wrappers in it that the loop reconfigures.

    :ivar env: the outermost wrapper (what SAC steps).
    :ivar experience: ``T_k``'s recorder.
    :ivar success: the ``β`` test.
    """

    env: RewardMachineWrapper
    experience: Experience
    success: TaskSuccess

    def install(self, machine: RewardMachine, goal: Goal) -> None:
        """Use ``machine`` and the termination ``goal`` from the next episode on."""
        self.env.set_machine(machine)
        self.success.goal = goal


def make_ipt_env(
    ipt: StretchIPT,
    make_world: Callable[[], gym.Env[Any, Any]],
    machine: RewardMachine,
    detector: SymbolicDetector,
    *,
    horizon: int,
    slots: int,
    terminate_on_dead: bool = True,
    starts: Sequence[object] | None = None,
    order: Literal["random", "cycle"] = "random",
    seed: int = 0,
) -> IPTEnv:
    """Return the env of the modified MDP: world → ``β`` → horizon → ``s_f`` → ``T_k`` → machine.

    :param starts: the snapshots episodes start from (default: ``s_f``'s alone).
    :param order: how they are drawn (``"random"``: uniformly, ``"cycle"``: in turn).
    :param seed: the draws' seed.
    """
    success = TaskSuccess(Perceive(make_world(), detector), ipt.goal)
    env: gym.Env[Any, Any] = EnvTermination(success)
    snapshots = list(starts) if starts else [ipt.snapshot]
    env = ResetInto(TimeLimit(env, max_episode_steps=horizon), snapshots, order=order, seed=seed)
    experience = Experience(env)
    wrapped = RewardMachineWrapper(
        experience,
        machine,
        lambda obs, info: percept(info),
        terminate_on_dead=terminate_on_dead,
        slots=slots,
    )
    return IPTEnv(wrapped, experience, success)
