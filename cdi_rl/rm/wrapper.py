"""A Gymnasium wrapper that pays an agent through a reward machine.

Needs the ``rl`` extra (gymnasium).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, SupportsFloat

import numpy as np

try:
    import gymnasium as gym
    from gymnasium import spaces
except ImportError as e:  # pragma: no cover - exercised only without the extra
    raise ImportError("cdi_rl.rm.wrapper needs gymnasium: pip install 'cdi[rl]'") from e

from cdi_plan.model import State
from cdi_rl.ltl import to_str
from cdi_rl.rm.labelling import Detector
from cdi_rl.rm.machine import RewardMachine
from cdi_rl.rm.shaping import PotentialShaping

__all__ = ["MACHINE_STEP", "MachineStep", "RewardMachineWrapper", "machine_step"]

MACHINE_STEP = "rm_step"
"""The ``info`` key of the :class:`MachineStep` of every step of a :class:`RewardMachineWrapper`."""


@dataclass(frozen=True, slots=True)
class MachineStep:
    """What one env step did to the reward machine.

    :ivar before: the machine state before the step.
    :ivar after: the machine state after it.
    :ivar mask: the label: bit ``i`` set when the machine's atom ``i`` holds.
    :ivar reward: the reward paid (machine, shaping and the env's own scaled).
    :ivar accepting: whether ``after`` accepts.
    :ivar env_reward: the environment's own reward.
    :ivar state: the symbolic state the machine read.
    :ivar version: how many machines were installed before this one.
    :ivar relabel: the machine may be replaced (``slots``): replay buffers store the step by
        symbolic state and label it with whichever machine is current when they replay it.
    :ivar machine: the machine that took the step.
    """

    before: int
    after: int
    mask: int
    reward: float
    accepting: bool
    env_reward: float
    state: State
    version: int
    relabel: bool
    machine: RewardMachine = field(repr=False, compare=False)

    def __copy__(self) -> MachineStep:
        return self

    def __deepcopy__(self, memo: dict[int, object]) -> MachineStep:
        """Return the step itself: an immutable value whose machine is shared by design.

        SB3's ``DummyVecEnv`` deep-copies every step's ``info``; copying the machine (and its
        labelling cache, which grows with the states seen) made each step slower than the last.
        """
        return self

    @property
    def label(self) -> tuple[str, ...]:
        """Return the atomic formulas that held, as text."""
        return tuple(to_str(a) for i, a in enumerate(self.machine.atoms) if self.mask >> i & 1)

    @property
    def label_bits(self) -> np.ndarray:
        """Return the label as one bool per machine atom."""
        return self.machine.labels.unpack(self.mask)


def machine_step(info: Mapping[str, Any]) -> MachineStep:
    """Return the :class:`MachineStep` of a step's ``info``.

    :raises KeyError: the env is not wrapped in a :class:`RewardMachineWrapper`.
    """
    step = info.get(MACHINE_STEP)
    if not isinstance(step, MachineStep):
        raise KeyError(f"info has no {MACHINE_STEP!r}: wrap the env in RewardMachineWrapper")
    return step


class RewardMachineWrapper(gym.Wrapper[Any, Any, Any, Any]):
    """Track a reward machine alongside an environment and pay its rewards.

    After every step the detector turns the observation and ``info`` into a symbolic state, the
    machine moves on it, and the wrapper returns the machine's reward (plus the shaping term and
    ``env_reward_scale`` times the environment's reward). The observation gets a one-hot of the
    machine state: appended to a ``Box`` observation, or as key ``"rm_state"`` of a ``Dict`` one.
    The episode ends (``terminated``) when the machine accepts or, with ``terminate_on_dead``,
    can no longer accept. ``info[MACHINE_STEP]`` holds a :class:`MachineStep` (read it with
    :func:`machine_step`): the machine states before and after, the label, the reward, the
    symbolic state read. A machine whose initial state accepts (a plan with no step) ends the
    episode at the first step with reward 0.

    :param env: the environment.
    :param rm: the reward machine.
    :param detector: maps ``(observation, info)`` to a symbolic state; a ``vocabulary``
        attribute, when present, is checked against the machine's atoms (warnings, once each).
    :param shaping: potential-based shaping over machine states, or ``None``.
    :param env_reward_scale: weight of the environment's own reward (0: ignore it).
    :param terminate_on_dead: end the episode in a dead machine state.
    :param slots: the width of the one-hot (default ``rm.n_states``); a wider one lets
        :meth:`set_machine` install a bigger machine later without changing the observation
        space (what a learner that re-plans needs). ``info`` then also carries
        :attr:`MachineStep.relabel`: the step is to be labelled again by whichever machine is
        current when it is replayed.
    """

    def __init__(
        self,
        env: gym.Env[Any, Any],
        rm: RewardMachine,
        detector: Detector,
        *,
        shaping: PotentialShaping | None = None,
        env_reward_scale: float = 0.0,
        terminate_on_dead: bool = True,
        slots: int | None = None,
    ) -> None:
        super().__init__(env)
        if shaping is not None and len(shaping.potential) != rm.n_states:
            raise ValueError("the shaping has a potential per state of another machine")
        self.slots = rm.n_states if slots is None else slots
        if self.slots < rm.n_states:
            raise ValueError(f"{rm.n_states} machine states do not fit in {self.slots} slots")
        self.version = 0
        self.rm = rm
        self.detector = detector
        self.shaping = shaping
        self.env_reward_scale = env_reward_scale
        self.terminate_on_dead = terminate_on_dead
        self.machine_state = rm.initial
        self._dead = rm.dead
        self.observation_space = _augmented_space(env.observation_space, self.slots)
        vocabulary = getattr(detector, "vocabulary", None)
        if vocabulary is not None:
            rm.labels.check_vocabulary(vocabulary)

    def set_machine(self, rm: RewardMachine) -> None:
        """Install another machine (between episodes: it starts in its initial state).

        :raises ValueError: it has more states than the one-hot has slots, or there is a
            shaping (its potentials belong to the old machine).
        """
        if rm.n_states > self.slots:
            raise ValueError(f"{rm.n_states} machine states do not fit in {self.slots} slots")
        if self.shaping is not None:
            raise ValueError("set_machine does not support a shaping: pass shaping=None")
        self.rm, self._dead = rm, rm.dead
        self.machine_state = rm.initial
        self.version += 1

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Any, dict[str, Any]]:
        """Reset the environment and put the machine in its initial state."""
        obs, info = self.env.reset(seed=seed, options=options)
        self.machine_state = self.rm.initial
        return self._observe(obs), info

    def step(self, action: Any) -> tuple[Any, SupportsFloat, bool, bool, dict[str, Any]]:
        """Step the environment and the machine; return the machine's reward."""
        obs, env_reward, terminated, truncated, info = self.env.step(action)
        before = self.machine_state
        symbolic = self.detector(obs, info)
        mask = self.rm.labels.mask(symbolic)
        after, reward = self.rm.step_mask(before, mask)
        if self.shaping is not None:
            reward += self.shaping.reward(before, after)
        reward += self.env_reward_scale * float(env_reward)
        self.machine_state = after
        accepting = after in self.rm.accepting
        terminated = (
            bool(terminated) or accepting or (self.terminate_on_dead and after in self._dead)
        )
        step = MachineStep(
            before=before,
            after=after,
            mask=mask,
            reward=float(reward),
            accepting=accepting,
            env_reward=float(env_reward),
            state=symbolic,
            version=self.version,
            relabel=self.slots != self.rm.n_states or self.version > 0,
            machine=self.rm,
        )
        info = {**info, MACHINE_STEP: step}
        return self._observe(obs), float(reward), terminated, bool(truncated), info

    def _observe(self, obs: Any) -> Any:
        one_hot = np.zeros(self.slots, dtype=np.float32)
        one_hot[: self.rm.n_states] = self.rm.one_hot(self.machine_state)
        if isinstance(self.observation_space, spaces.Dict):
            return {**obs, "rm_state": one_hot}
        space = self.observation_space
        flat = np.asarray(obs, dtype=space.dtype).reshape(-1)
        return np.concatenate([flat, one_hot.astype(space.dtype)])


def _augmented_space(space: gym.Space[Any], n_states: int) -> gym.Space[Any]:
    one_hot = spaces.Box(0.0, 1.0, shape=(n_states,), dtype=np.float32)
    if isinstance(space, spaces.Dict):
        if "rm_state" in space.spaces:
            raise ValueError("the observation space already has a key 'rm_state'")
        return spaces.Dict({**space.spaces, "rm_state": one_hot})
    if isinstance(space, spaces.Box):
        dtype = np.result_type(space.dtype, np.float32)
        low = np.concatenate([space.low.reshape(-1).astype(dtype), np.zeros(n_states, dtype)])
        high = np.concatenate([space.high.reshape(-1).astype(dtype), np.ones(n_states, dtype)])
        return spaces.Box(low, high, dtype=dtype)
    raise TypeError(f"RewardMachineWrapper supports Box and Dict observations, not {space}")
