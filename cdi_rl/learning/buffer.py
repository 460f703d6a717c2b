"""A replay buffer for SB3's off-policy algorithms that computes rewards at sample time.

:class:`MachineReplayBuffer` is passed to SAC as ``replay_buffer_class`` (SAC itself is used
unchanged). Next to SB3's arrays it stores, per transition, the machine state before and after the
step, the label mask of the next symbolic state and whether the *environment* (not the machine)
terminated, all read from the ``info`` of :class:`~cdi_rl.rm.wrapper.RewardMachineWrapper` (and
``env_terminated`` from :class:`~cdi_rl.learning.episodes.EnvTermination`, placed under it). For
every sampled batch it then

1. with CRM, draws for each transition a live machine state to replay it from and rewrites the
   machine one-hot at the end of both observations;
2. steps the machine on the stored label (``R_m``, ``u'``) and recomputes ``done``;
3. computes the curiosity bonus with the *current* ICM on the env features (the observation
   without the one-hot) and then updates the ICM on that batch;
4. combines and shapes the rewards (:class:`~cdi_rl.learning.rewards.SampleRewards`).

Time limits are handled as SB3 does: a transition cut by ``TimeLimit`` is stored with
``TimeLimit.truncated`` and bootstraps, unless the relabelled machine state makes it terminal.
Needs torch and stable-baselines3 (the ``rl`` extra).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

try:
    import gymnasium as gym
    import torch
    from stable_baselines3.common.buffers import ReplayBuffer
    from stable_baselines3.common.type_aliases import ReplayBufferSamples
except ImportError as e:  # pragma: no cover - exercised only without the extra
    raise ImportError(
        "cdi_rl.learning.buffer needs torch and stable-baselines3: pip install 'cdi[rl]'"
    ) from e

from cdi_rl.learning.icm import Curiosity
from cdi_rl.learning.rewards import SampleRewards
from cdi_rl.rm.wrapper import MachineStep, machine_step

__all__ = ["BatchStats", "MachineReplayBuffer", "PendingStep"]


@dataclass(frozen=True, slots=True)
class PendingStep:
    """A step SB3 has not stored in the buffer yet (the one a callback's ``on_step`` sees).

    :ivar obs: the observation before it (with the machine one-hot).
    :ivar action: the action as the buffer stores it (scaled to ``[-1, 1]``).
    :ivar next_obs: the observation after it (the terminal one at an episode's end).
    :ivar step: what it did to the machine.
    """

    obs: np.ndarray
    action: np.ndarray
    next_obs: np.ndarray
    step: MachineStep


class BatchStats:
    """Running sums over sampled batches, for logging (reset by :meth:`pop`)."""

    def __init__(self) -> None:
        self.totals: dict[str, float] = {}
        self.batches = 0

    def add(self, **values: float) -> None:
        """Add one batch's means."""
        self.batches += 1
        for k, v in values.items():
            self.totals[k] = self.totals.get(k, 0.0) + v

    def pop(self) -> dict[str, float]:
        """Return the means since the last call and reset."""
        out = {k: v / max(self.batches, 1) for k, v in self.totals.items()}
        self.totals, self.batches = {}, 0
        return out


class MachineReplayBuffer(ReplayBuffer):
    """SB3 ``ReplayBuffer`` with labels, CRM, curiosity and shaping at sample time.

    The first arguments are SB3's (SAC passes them); the rest come through
    ``replay_buffer_kwargs``.

    :param rewards: the machine and the reward configuration.
    :param curiosity: the ICM, required unless ``rewards.config.combine == "extrinsic"``.
    :param feature_dim: how many leading observation entries are the env's own features (the
        rest is the machine one-hot, ``rm.n_states`` entries).
    :param icm_updates: update the ICM on each sampled batch (``False``: frozen ICM).
    :param slots: the width of the machine one-hot (default ``rm.n_states``), for a machine
        that :meth:`set_rewards` replaces as learning goes on. Transitions whose
        :class:`~cdi_rl.rm.wrapper.MachineStep` says ``relabel`` (``RewardMachineWrapper(...,
        slots=...)``) are stored by symbolic state, so that any later machine labels them;
        those stored under an older machine (its ``version``) are replayed from a uniform live
        state of the current one.
    :param icm_batch: the transitions of one gradient step (``[sac] batch_size``). A sample of
        several (SBX samples ``gradient_steps`` batches at once) reaches the ICM one such
        batch after the other, so that ``icm.update_every`` counts gradient steps, the ICM
        takes the same updates on the same batches whatever the back-end, and each batch's
        bonus is read under the ICM the batches before it left. ``0``: the whole sample.
    """

    def __init__(
        self,
        buffer_size: int,
        observation_space: gym.spaces.Space[Any],
        action_space: gym.spaces.Space[Any],
        device: torch.device | str = "auto",
        n_envs: int = 1,
        optimize_memory_usage: bool = False,
        handle_timeout_termination: bool = True,
        *,
        rewards: SampleRewards,
        curiosity: Curiosity | None = None,
        feature_dim: int,
        icm_updates: bool = True,
        slots: int | None = None,
        icm_batch: int = 0,
    ) -> None:
        if optimize_memory_usage:
            raise ValueError("MachineReplayBuffer does not support optimize_memory_usage")
        super().__init__(
            buffer_size,
            observation_space,
            action_space,
            device,
            n_envs=n_envs,
            optimize_memory_usage=False,
            handle_timeout_termination=handle_timeout_termination,
        )
        n_states = rewards.rm.n_states if slots is None else slots
        if self.obs_shape != (feature_dim + n_states,):
            raise ValueError(
                f"observations of shape {self.obs_shape} are not {feature_dim} features "
                f"plus a one-hot of {n_states} machine states"
            )
        self.slots = n_states
        self.version = 0
        self._state_ids: dict[frozenset[Any], int] = {}
        self._states: list[Any] = []
        self._mask_table = np.zeros(0, dtype=np.int64)
        if curiosity is None and rewards.config.combine != "extrinsic":
            raise ValueError(f"combine = {rewards.config.combine!r} needs a Curiosity")
        self.rewards_spec = rewards
        self.curiosity = curiosity
        self.feature_dim = feature_dim
        self.icm_updates = icm_updates
        self.icm_batch = icm_batch
        self.icm_batches = 0
        self.stats = BatchStats()
        shape = (self.buffer_size, self.n_envs)
        self.machine_states = np.zeros(shape, dtype=np.int64)
        self.next_machine_states = np.zeros(shape, dtype=np.int64)
        self.label_masks = np.zeros(shape, dtype=np.int64)
        self.state_ids = np.full(shape, -1, dtype=np.int64)
        self.versions = np.zeros(shape, dtype=np.int64)
        self.env_terminated = np.zeros(shape, dtype=bool)

    # -- storing ----------------------------------------------------------------------------

    def add(
        self,
        obs: np.ndarray,
        next_obs: np.ndarray,
        action: np.ndarray,
        reward: np.ndarray,
        done: np.ndarray,
        infos: list[dict[str, Any]],
    ) -> None:
        """Store a transition with its machine states, label mask and env termination."""
        rm = self.rewards_spec.rm
        pos = self.pos
        for i, info in enumerate(infos):
            step = machine_step(info)
            self.machine_states[pos, i] = step.before
            self.next_machine_states[pos, i] = step.after
            if not step.relabel:
                mask = step.mask if step.machine is rm else rm.masks(step.label_bits[None, :])[0]
                self.label_masks[pos, i] = int(mask)
            else:  # labelled at sample time, by whichever machine is current then
                key = step.state.facts
                sid = self._state_ids.get(key)
                if sid is None:
                    sid = self._state_ids[key] = len(self._states)
                    self._states.append(step.state)
                self.state_ids[pos, i] = sid
            self.versions[pos, i] = step.version if step.relabel else self.version
            terminal = step.after in rm.terminal
            fallback = bool(done[i]) and not terminal and not info.get("TimeLimit.truncated")
            self.env_terminated[pos, i] = bool(info.get("env_terminated", fallback))
        super().add(obs, next_obs, action, reward, done, infos)

    # -- sampling ---------------------------------------------------------------------------

    def _get_samples(self, batch_inds: np.ndarray, env: Any = None) -> ReplayBufferSamples:
        env_indices = np.random.randint(0, high=self.n_envs, size=(len(batch_inds),))
        obs = self.observations[batch_inds, env_indices, :].copy()
        next_obs = self.next_observations[batch_inds, env_indices, :].copy()
        actions = self.actions[batch_inds, env_indices, :]
        states = self.machine_states[batch_inds, env_indices]
        masks = self.label_masks[batch_inds, env_indices]
        env_done = self.env_terminated[batch_inds, env_indices]
        spec = self.rewards_spec
        ids = self.state_ids[batch_inds, env_indices]
        if self._states:
            table = self._masks()
            masks = np.where(ids >= 0, table[np.maximum(ids, 0)], masks)
        stale = self.versions[batch_inds, env_indices] != self.version
        states = spec.relabel(states)
        if stale.any() and len(spec.live):
            states = states.copy()
            states[stale] = spec.live[np.random.randint(0, len(spec.live), int(stale.sum()))]
        next_states, machine = spec.step(states, masks)
        self._write_one_hot(obs, states)
        self._write_one_hot(next_obs, next_states)
        dones = spec.dones(next_states, env_done)
        intrinsic = self._curiosity(obs, actions, next_obs)
        progress = spec.progress(states, next_states)
        reward = spec.combine(machine, intrinsic, progress)
        shaping = spec.shaping(obs, states, next_obs, next_states)
        reward = reward + shaping
        self.stats.add(
            machine=float(machine.mean()),
            intrinsic=float(intrinsic.mean()) if intrinsic is not None else 0.0,
            shaping=float(shaping.mean()),
            reward=float(reward.mean()),
            progress=float(progress.mean()),
        )
        data = (
            self._normalize_obs(obs, env),
            actions,
            self._normalize_obs(next_obs, env),
            dones.astype(np.float32).reshape(-1, 1),
            self._normalize_reward(reward.astype(np.float32).reshape(-1, 1), env),
        )
        return ReplayBufferSamples(*(self.to_torch(np.asarray(d)) for d in data))

    def episode_return(self, length: int, last: PendingStep | None = None) -> float:
        """Return the return of an episode's steps, rewarded as SAC learns now.

        The same reward as a sampled batch gets (the machine's, the curiosity bonus combined as
        ``[rewards] combine`` says, the shaping), on the steps as they happened: from their own
        machine states (no CRM relabelling), the ICM and its scale left as they are. This is
        the episodic return of the θ cost rule: one reward definition for the learner and the
        rule. Undiscounted.

        :param length: the episode's steps stored last in the buffer (cut to what it holds).
        :param last: the episode's final step when SB3 has not stored it yet (a callback's
            ``on_step`` runs before SAC stores the step).
        """
        n = max(0, min(length, self.buffer_size if self.full else self.pos))
        rows = (self.pos - n + np.arange(n)) % self.buffer_size
        obs = self.observations[rows, 0, :]
        next_obs = self.next_observations[rows, 0, :]
        actions = self.actions[rows, 0, :]
        states = self.machine_states[rows, 0]
        masks = self.label_masks[rows, 0]
        ids = self.state_ids[rows, 0]
        if self._states:
            masks = np.where(ids >= 0, self._masks()[np.maximum(ids, 0)], masks)
        if last is not None:
            obs = np.vstack([obs, last.obs.reshape(1, -1)])
            next_obs = np.vstack([next_obs, last.next_obs.reshape(1, -1)])
            actions = np.vstack([actions, last.action.reshape(1, -1)])
            states = np.append(states, last.step.before)
            labels = self.rewards_spec.rm.labels
            masks = np.append(masks, labels.mask(last.step.state))
        if len(states) == 0:
            return 0.0
        return float(np.sum(self._rewards(obs.copy(), actions, next_obs.copy(), states, masks)))

    def _rewards(
        self,
        obs: np.ndarray,
        actions: np.ndarray,
        next_obs: np.ndarray,
        states: np.ndarray,
        masks: np.ndarray,
    ) -> np.ndarray:
        """Return the learner's reward of steps from machine states ``states`` (no updates)."""
        spec = self.rewards_spec
        next_states, machine = spec.step(states.astype(np.int64), masks.astype(np.int64))
        self._write_one_hot(obs, states)
        self._write_one_hot(next_obs, next_states)
        intrinsic = None
        if self.curiosity is not None:
            dev = self.curiosity.device
            bonus = self.curiosity.bonus(
                torch.as_tensor(obs[:, : self.feature_dim], device=dev),
                torch.as_tensor(actions, device=dev),
                torch.as_tensor(next_obs[:, : self.feature_dim], device=dev),
                update_scale=False,
            )
            intrinsic = np.asarray(bonus.cpu().numpy(), dtype=np.float64)
        reward = spec.combine(machine, intrinsic, spec.progress(states, next_states))
        return np.asarray(reward + spec.shaping(obs, states, next_obs, next_states))

    def set_rewards(self, rewards: SampleRewards) -> None:
        """Replace the machine (and its reward computation) for the samples from now on."""
        if rewards.rm.n_states > self.slots:
            raise ValueError(f"{rewards.rm.n_states} machine states do not fit {self.slots} slots")
        self.rewards_spec = rewards
        self.version += 1
        self._mask_table = np.zeros(0, dtype=np.int64)

    def _masks(self) -> np.ndarray:
        """Return the current machine's label mask of every stored symbolic state."""
        known = len(self._mask_table)
        if known < len(self._states):
            labels = self.rewards_spec.rm.labels
            new = [labels.mask(s) for s in self._states[known:]]
            self._mask_table = np.concatenate([self._mask_table, np.array(new, dtype=np.int64)])
        return self._mask_table

    def _write_one_hot(self, obs: np.ndarray, states: np.ndarray) -> None:
        obs[:, self.feature_dim :] = 0.0
        obs[np.arange(len(states)), self.feature_dim + states] = 1.0

    def _curiosity(
        self, obs: np.ndarray, actions: np.ndarray, next_obs: np.ndarray
    ) -> np.ndarray | None:
        if self.curiosity is None:
            return None
        dev = self.curiosity.device
        s = torch.as_tensor(obs[:, : self.feature_dim], device=dev)
        a = torch.as_tensor(actions, device=dev)
        s2 = torch.as_tensor(next_obs[:, : self.feature_dim], device=dev)
        every = self.curiosity.config.update_every
        size = self.icm_batch if 0 < self.icm_batch < len(s) else max(len(s), 1)
        parts = []
        for j in range(0, len(s), size):
            part = slice(j, j + size)
            self.icm_batches += 1
            if self.icm_updates and (self.icm_batches - 1) % every == 0:
                parts.append(self.curiosity.bonus_and_update(s[part], a[part], s2[part]))
            else:
                parts.append(self.curiosity.bonus(s[part], a[part], s2[part]))
        bonus = torch.cat(parts) if len(parts) > 1 else parts[0]
        return np.asarray(bonus.cpu().numpy(), dtype=np.float64)

    # -- checkpoints ------------------------------------------------------------------------

    def __getstate__(self) -> dict[str, Any]:
        """Pickle everything but the machine and the ICM (they are saved on their own)."""
        state = self.__dict__.copy()
        state["rewards_spec"] = None
        state["curiosity"] = None
        return state

    def attach(self, rewards: SampleRewards, curiosity: Curiosity | None) -> None:
        """Re-attach the machine and the ICM after unpickling."""
        self.rewards_spec, self.curiosity = rewards, curiosity
