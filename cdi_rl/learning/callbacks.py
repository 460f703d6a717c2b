"""SB3 callbacks of a training run: evaluation (CSV, TensorBoard), progress, checkpoints.

Needs stable-baselines3. TensorBoard is optional: :func:`tensorboard_writer` returns ``None``
when the ``tensorboard`` package is missing.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm

from cdi_rl.learning.buffer import MachineReplayBuffer
from cdi_rl.learning.eval_log import append_row, start_log
from cdi_rl.learning.progress import StepBar
from cdi_rl.rm.machine import RewardMachine
from cdi_rl.rm.wrapper import machine_step

__all__ = [
    "CheckpointCallback",
    "EvalCallback",
    "EvalResult",
    "ProgressCallback",
    "evaluate",
    "tensorboard_writer",
]


@dataclass(frozen=True, slots=True)
class EvalResult:
    """Deterministic evaluation over some episodes.

    :ivar success_rate: fraction of episodes that reached the failed operator's effects.
    :ivar mean_return: mean episodic return (machine reward plus shaping as the env pays it).
    :ivar mean_length: mean episode length.
    :ivar checkpoints_reached: mean number of machine checkpoints reached.
    """

    success_rate: float
    mean_return: float
    mean_length: float
    checkpoints_reached: float


def evaluate(model: Any, env: Any, rm: RewardMachine | None, episodes: int) -> EvalResult:
    """Run ``episodes`` episodes of the deterministic policy on ``env`` (a gym env).

    :param rm: the machine whose checkpoints are counted (``None``: an env without one).
    """
    dist = rm.automaton.distances() if rm is not None else None
    d0 = (dist[rm.initial] or 0) if rm is not None and dist is not None else 0
    succ, rets, lens, reached = [], [], [], []
    for _ in range(episodes):
        obs, _ = env.reset()
        done, ret, n, best, success = False, 0.0, 0, 0, False
        while not done:
            action, _ = model.predict(obs, deterministic=True)
            obs, reward, terminated, truncated, info = env.step(action)
            ret, n = ret + float(reward), n + 1
            if dist is not None:
                d = dist[machine_step(info).after]
                best = max(best, d0 - d) if d is not None else best
            success = success or bool(info.get("is_success"))
            done = terminated or truncated
        succ.append(success)
        rets.append(ret)
        lens.append(n)
        reached.append(best)
    return EvalResult(
        float(np.mean(succ)), float(np.mean(rets)), float(np.mean(lens)), float(np.mean(reached))
    )


def tensorboard_writer(path: Path) -> Any | None:
    """Return a TensorBoard ``SummaryWriter`` on ``path``, or ``None`` without tensorboard."""
    try:
        from torch.utils.tensorboard import SummaryWriter
    except ImportError:
        return None
    return SummaryWriter(str(path))


class EvalCallback(BaseCallback):
    """Evaluate every ``every`` steps (and at the end); append a row to a CSV file.

    :param eval_env: a separate env for evaluation (same task).
    :param rm: the machine (to count checkpoints).
    :param csv_path: the CSV file (created with a header when missing).
    :param every: steps between evaluations.
    :param episodes: episodes per evaluation.
    :param writer: a TensorBoard writer, or ``None``.
    :param on_eval: called with each row (e.g. by the progress bar).
    """

    def __init__(
        self,
        eval_env: Any,
        rm: RewardMachine,
        csv_path: Path,
        every: int,
        episodes: int,
        writer: Any | None = None,
        on_eval: Callable[[dict[str, float]], None] | None = None,
    ) -> None:
        super().__init__()
        self.eval_env, self.rm, self.csv_path = eval_env, rm, csv_path
        self.every, self.episodes, self.writer, self.on_eval = every, episodes, writer, on_eval
        self.episodes_done = 0
        self._t0 = time.perf_counter()
        self._steps0 = 0
        self.last: dict[str, float] | None = None

    def _on_training_start(self) -> None:
        self._t0, self._steps0 = time.perf_counter(), self.num_timesteps
        start_log(self.csv_path)

    def _on_step(self) -> bool:
        self.episodes_done += int(np.sum(self.locals.get("dones", 0)))
        if self.num_timesteps % self.every == 0:
            self.run_eval()
        return True

    def _on_training_end(self) -> None:
        if self.last is None or self.last["step"] != self.num_timesteps:
            self.run_eval()

    def run_eval(self) -> dict[str, float]:
        """Evaluate now and write the row."""
        result = evaluate(self.model, self.eval_env, self.rm, self.episodes)
        model = self.model
        buf = model.replay_buffer if isinstance(model, OffPolicyAlgorithm) else None
        ours = buf if isinstance(buf, MachineReplayBuffer) else None  # HER's has no stats
        stats = ours.stats.pop() if ours is not None else {}
        curiosity = ours.curiosity if ours is not None else None
        losses = curiosity.last_losses if curiosity is not None else None
        wall = time.perf_counter() - self._t0
        row = {
            "step": self.num_timesteps,
            "success_rate": result.success_rate,
            "mean_return": result.mean_return,
            "mean_length": result.mean_length,
            "checkpoints_reached": result.checkpoints_reached,
            "episodes_done": self.episodes_done,
            "train_success": _mean(model.ep_success_buffer or ()),
            "train_reward": stats.get("reward", 0.0),
            "train_intrinsic": stats.get("intrinsic", 0.0),
            "train_progress": stats.get("progress", 0.0),
            "icm_loss": losses.total if losses is not None else 0.0,
            "wall_s": wall,
            "steps_per_s": (self.num_timesteps - self._steps0) / max(wall, 1e-9),
            "eval_episodes": self.episodes,
        }
        append_row(self.csv_path, row)
        if self.writer is not None:
            for k, v in row.items():
                if k != "step":
                    self.writer.add_scalar(f"eval/{k}", v, self.num_timesteps)
            self.writer.flush()
        self.last = row
        if self.on_eval is not None:
            self.on_eval(row)
        return row


def _mean(values: Any) -> float:
    values = list(values)
    return float(np.mean(values)) if values else 0.0


class ProgressCallback(BaseCallback):
    """A progress line on a stream (:class:`~cdi_rl.learning.progress.StepBar`).

    :param total: the step count at the end of training.
    :param stream: where to write (e.g. ``sys.stderr``).
    :param interval: seconds between redraws.
    """

    def __init__(self, total: int, stream: IO[str], interval: float = 0.5) -> None:
        super().__init__()
        self.total, self.stream, self.interval = total, stream, interval
        self.bar = StepBar(stream, total)
        self.success: float | None = None
        self._last = 0.0
        self._t0 = time.perf_counter()
        self._steps0 = 0

    def _on_training_start(self) -> None:
        self._t0, self._steps0 = time.perf_counter(), self.num_timesteps

    def set_success(self, row: dict[str, float]) -> None:
        """Show the latest evaluation's success rate."""
        self.success = row["success_rate"]

    def _on_step(self) -> bool:
        now = time.perf_counter()
        if now - self._last >= self.interval:
            self._last = now
            self.draw(now)
        return True

    def _on_training_end(self) -> None:
        self.draw(time.perf_counter())
        self.bar.close()

    def draw(self, now: float) -> None:
        """Redraw the bar."""
        rate = (self.num_timesteps - self._steps0) / max(now - self._t0, 1e-9)
        self.bar.draw(self.num_timesteps, rate, self.success)


class CheckpointCallback(BaseCallback):
    """Save a checkpoint at the first episode boundary ``every`` steps after the last one.

    Saving happens at the start of a rollout, after the previous step's gradient updates, so
    a checkpoint is a state the uninterrupted run passes through exactly.

    :param save: called with the model to write the checkpoint.
    :param every: steps between checkpoints.
    :param last: the step of the last checkpoint (when resuming).
    """

    def __init__(self, save: Callable[[Any], None], every: int, last: int = 0) -> None:
        super().__init__()
        self.save, self.every, self.last = save, every, last
        self._boundary = False

    def _on_step(self) -> bool:
        self._boundary = bool(np.all(self.locals.get("dones", False)))
        return True

    def _on_rollout_start(self) -> None:
        if self._boundary and self.num_timesteps - self.last >= self.every:
            self.save(self.model)
            self.last = self.num_timesteps
            self._boundary = False
