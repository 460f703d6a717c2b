"""The SB3 callback of a CDI run: episode ends, machine swaps, evaluations, the stop at ``eta``.

SAC's ``learn`` calls :class:`CDICallback` after every env step. At an episode's end it hands the
episode to the :class:`~cdi_rl.cdi.loop.Loop` (``T_k``, ``sigma_im``, the θ rule, re-planning)
and, when the imagined plan changed, installs the new machine in the environments and the
replay buffer's sample-time rewards. Every ``[eval] every`` steps it evaluates the deterministic
policy and stops once the success rate reaches ``[cdi] eta``.
"""

from __future__ import annotations

import time
from collections.abc import Sequence

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm

from cdi_rl.cdi.environment import IPTEnv
from cdi_rl.cdi.loop import Loop
from cdi_rl.cdi.observe import EvalRow, Observer, Progress
from cdi_rl.cdi.values import ImaginedPlan
from cdi_rl.learning.buffer import MachineReplayBuffer, PendingStep
from cdi_rl.learning.callbacks import evaluate
from cdi_rl.learning.rewards import SampleRewards
from cdi_rl.rm.wrapper import machine_step

__all__ = ["CDICallback"]

PROGRESS_EVERY = 0.5
"""Seconds between progress reports."""


class CDICallback(BaseCallback):
    """SB3 callback: episode ends, machine swaps, evaluation, early stop, progress.

    :param loop: the run's loop.
    :param envs: the environments whose machine and ``β`` follow the imagined plan (the
        training env and the evaluation env).
    :param eval_env: the evaluation env (one of ``envs``).
    :param total: the budget (env steps).
    :param observer: receives the evaluation rows and the progress, or ``None``.
    :param t0: the run's start (``time.perf_counter()``).
    :param eval_episodes: episodes per evaluation (one from each held-out failure state).
    """

    def __init__(
        self,
        loop: Loop,
        envs: Sequence[IPTEnv],
        eval_env: IPTEnv,
        total: int,
        *,
        observer: Observer | None = None,
        t0: float,
        eval_episodes: int = 1,
    ) -> None:
        super().__init__()
        self.loop, self.envs, self.eval_env = loop, envs, eval_env
        self.total, self.observer, self.t0 = total, observer, t0
        self.eval_episodes = eval_episodes
        self.rows: list[EvalRow] = []
        self.offset = 0
        """Env steps taken outside SAC's ``learn`` (pokes, repair tests)."""
        self.returns: list[float] = []
        self._length = 0
        self._last_draw = 0.0
        self.stopped = False

    @property
    def buffer(self) -> MachineReplayBuffer:
        """Return the model's replay buffer."""
        model = self.model
        buf = model.replay_buffer if isinstance(model, OffPolicyAlgorithm) else None
        if not isinstance(buf, MachineReplayBuffer):
            raise TypeError("CDI needs SAC with a MachineReplayBuffer")
        return buf

    def install(self, plan: ImaginedPlan) -> None:
        """Use ``plan``'s machine and the loop's ``β`` from the next episode on."""
        for env in self.envs:
            env.install(plan.machine, self.loop.ipt.goal)
        buf = self.buffer
        spec = buf.rewards_spec
        buf.set_rewards(SampleRewards(plan.machine, spec.config, spec.gamma, plan.waypoints))

    def _episode_return(self) -> float:
        """Return the finished episode's return as SAC learns it (SB3 has not stored its end)."""
        info = self.locals["infos"][0]
        before = self.model._last_obs  # the observation the step started from
        if not isinstance(before, np.ndarray):
            raise TypeError("CDI needs a flat Box observation")
        last = PendingStep(
            obs=before[0],
            action=np.asarray(self.locals["buffer_actions"][0]),
            next_obs=np.asarray(info.get("terminal_observation", self.locals["new_obs"][0])),
            step=machine_step(info),
        )
        return self.buffer.episode_return(self._length - 1, last)

    def _on_step(self) -> bool:
        self._length += 1
        if self.locals["dones"][0]:
            self.returns.append(self._episode_return())
            self._length = 0
            if self.loop.end_episodes(self.returns):
                self.install(self.loop.plan)
            self.returns = []
            self.offset += self.loop.take_test_steps()
            if self.num_timesteps + self.offset >= self.total:
                return False  # the repair tests used the rest of the budget
        if self.num_timesteps % self.loop.config.eval.every == 0:
            row = self.evaluate()
            if float(row["success_rate"]) >= self.loop.config.cdi.eta:
                self.stopped = True
                self.report(force=True)
                return False
        self.report()
        return True

    def evaluate(self) -> EvalRow:
        """Evaluate the deterministic policy now; return (and keep) the row."""
        loop = self.loop
        res = evaluate(self.model, self.eval_env.env, loop.plan.machine, self.eval_episodes)
        recent = loop.successes[-100:]
        row: dict[str, float | str] = {
            "step": self.num_timesteps + self.offset,
            "success_rate": res.success_rate,
            "mean_return": round(res.mean_return, 4),
            "mean_length": res.mean_length,
            "checkpoints_reached": res.checkpoints_reached,
            "episodes_done": loop.episodes,
            "train_success": round(float(np.mean(recent)), 4) if recent else 0.0,
            "learned_operators": len(loop.imaginary.domain().operators)
            - len(loop.imaginary.known.operators),
            "plan": loop.plan.text(),
            "wall_s": round(time.perf_counter() - self.t0, 2),
            "eval_episodes": self.eval_episodes,
        }
        self.rows.append(row)
        if self.observer is not None:
            self.observer.evaluated(self.rows)
        return row

    def report(self, force: bool = False) -> None:
        """Tell the observer the progress (at most every :data:`PROGRESS_EVERY` seconds)."""
        if self.observer is None:
            return
        now = time.perf_counter()
        if not force and now - self._last_draw < PROGRESS_EVERY:
            return
        self._last_draw = now
        steps = self.num_timesteps + self.offset
        self.observer.progress(
            Progress(
                steps=steps,
                total=self.total,
                rate=steps / max(now - self.t0, 1e-9),
                success=float(self.rows[-1]["success_rate"]) if self.rows else 0.0,
                operators=len(self.loop.imaginary.domain().operators),
                plan=self.loop.plan.text(),
            )
        )
