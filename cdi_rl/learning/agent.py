"""The agent factory: SAC (SB3's or SBX's, unchanged) with the sample-time reward buffer.

:func:`make_agent` builds a :class:`Curiosity` (when the method uses one), the
:class:`~cdi_rl.learning.rewards.SampleRewards` of the machine, and a SAC (``[sac] backend``,
:mod:`cdi_rl.learning.backends`) whose replay buffer is
:class:`~cdi_rl.learning.buffer.MachineReplayBuffer`. Defaults (``SACConfig``) and why they suit the
tabletop tasks are in ``docs/learning-stack.md``. Needs torch and stable-baselines3.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import gymnasium as gym

try:
    from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm
    from stable_baselines3.common.utils import set_random_seed
except ImportError as e:  # pragma: no cover - exercised only without the extra
    raise ImportError("cdi_rl.learning.agent needs stable-baselines3: pip install 'cdi[rl]'") from e

from cdi_rl.configs import TrainConfig
from cdi_rl.learning.backends import sac_class
from cdi_rl.learning.buffer import MachineReplayBuffer
from cdi_rl.learning.icm import Curiosity
from cdi_rl.learning.rewards import DenseWaypoints, SampleRewards
from cdi_rl.rm.machine import RewardMachine

__all__ = ["Agent", "buffer_kwargs", "make_agent", "make_curiosity", "sac_kwargs"]


@dataclass(slots=True)
class Agent:
    """A SAC model with the pieces its buffer uses.

    :ivar model: the SAC (SB3's or SBX's).
    :ivar rewards: the sample-time reward computation.
    :ivar curiosity: the ICM, or ``None``.
    """

    model: OffPolicyAlgorithm
    rewards: SampleRewards
    curiosity: Curiosity | None

    @property
    def buffer(self) -> MachineReplayBuffer:
        """Return the replay buffer."""
        buf = self.model.replay_buffer
        if not isinstance(buf, MachineReplayBuffer):
            raise TypeError("the model's replay buffer is not a MachineReplayBuffer")
        return buf


def feature_dim(env: gym.Env[Any, Any], slots: int) -> int:
    """Return how many observation entries are the env's own (the rest: a one-hot of ``slots``)."""
    shape = env.observation_space.shape
    if shape is None or len(shape) != 1:
        raise ValueError(f"a flat Box observation is needed, not {env.observation_space}")
    return int(shape[0]) - slots


def make_curiosity(config: TrainConfig, env: gym.Env[Any, Any], slots: int) -> Curiosity:
    """Return an ICM over the env's own features (a one-hot of ``slots`` after them) and actions."""
    space = env.action_space
    discrete = isinstance(space, gym.spaces.Discrete)
    if discrete:
        n_actions = int(space.n)  # type: ignore[attr-defined]
    elif isinstance(space, gym.spaces.Box):
        n_actions = int(space.shape[0])
    else:
        raise ValueError(f"the ICM supports Box and Discrete actions, not {space}")
    return Curiosity(
        feature_dim(env, slots), n_actions, config.icm, discrete=discrete, device=config.sac.device
    )


def sac_kwargs(config: TrainConfig) -> dict[str, Any]:
    """Return SAC's keyword arguments from ``config.sac`` (and the run's seed)."""
    c = config.sac
    return {
        "learning_rate": c.learning_rate,
        "buffer_size": c.buffer_size,
        "learning_starts": c.learning_starts,
        "batch_size": c.batch_size,
        "tau": c.tau,
        "gamma": c.gamma,
        "train_freq": c.train_freq,
        "gradient_steps": c.gradient_steps,
        "ent_coef": c.ent_coef,
        "policy_kwargs": {"net_arch": list(c.net_arch)},
        "device": c.device,
        "seed": config.seed,
        "verbose": 0,
    }


def buffer_kwargs(
    rewards: SampleRewards,
    curiosity: Curiosity | None,
    features: int,
    slots: int,
    icm_batch: int = 0,
) -> dict[str, Any]:
    """Return the ``replay_buffer_kwargs`` of a :class:`MachineReplayBuffer`.

    :param icm_batch: ``[sac] batch_size`` (the ICM sees a sample one gradient step's batch
        at a time); ``0``: the whole sample.
    """
    return {"rewards": rewards, "curiosity": curiosity, "feature_dim": features, "slots": slots,
            "icm_batch": icm_batch}  # fmt: skip


def make_agent(
    config: TrainConfig,
    env: gym.Env[Any, Any],
    rm: RewardMachine,
    waypoints: DenseWaypoints | None = None,
    *,
    slots: int | None = None,
) -> Agent:
    """Return SAC with the sample-time reward buffer for ``env`` (wrapped with ``rm``).

    :param slots: the width of the machine one-hot in the observation (default
        ``rm.n_states``; wider for a learner that installs bigger machines later).
    """
    width = rm.n_states if slots is None else slots
    rewards = SampleRewards(rm, config.rewards, config.sac.gamma, waypoints)
    set_random_seed(config.seed)  # the ICM's initial weights
    curiosity = make_curiosity(config, env, width) if config.rewards.curiosity else None
    model = sac_class(config.sac.backend)(
        "MlpPolicy",
        env,
        replay_buffer_class=MachineReplayBuffer,
        replay_buffer_kwargs=buffer_kwargs(
            rewards, curiosity, feature_dim(env, width), width, config.sac.batch_size
        ),
        **sac_kwargs(config),
    )
    return Agent(model, rewards, curiosity)
