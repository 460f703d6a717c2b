"""A training run: task, machine, agent, evaluation, checkpoints and resume.

:func:`train` learns the failed operator of a novelty with one method and writes a run folder::

    config.toml        the full configuration (re-run with ``cdi-train --config``)
    task.json          failed operator, status, imagined plan, machine formula
    eval.csv           one row per evaluation (columns: ``train_callbacks.EVAL_FIELDS``)
    transitions.jsonl  the symbolic transitions experienced (cdi-learn-ops reads it)
    checkpoint/        model.zip (policy, optimisers), replay.pkl, state.pt (ICM, RNGs, ...)
    final_model.zip    the policy after the last step
    summary.json       final success rate, steps, wall time
    tb/                TensorBoard scalars, when tensorboard is installed

``resume=True`` continues from ``checkpoint/``: the run after resuming is the one an
uninterrupted run would have made (checkpoints are taken at episode boundaries, after the
step's gradient updates; every RNG is restored; with ``[task] pool``, the draws of training
starts are seeded anew from the seed and the step). A run stopped before its first checkpoint
starts again from scratch. Ctrl-C (or ``SIGTERM``) while learning stops at the next step and
writes a checkpoint first (a second one stops at once); a run resumed from such a mid-episode
checkpoint starts a new episode there. Checkpoints are replaced without ever leaving none on disk
(:mod:`cdi_rl.learning.run_folder`). Needs torch and stable-baselines3.
"""

from __future__ import annotations

import json
import os
import random
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any

import numpy as np
import torch
from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm

from cdi_plan.exceptions import InputError
from cdi_plan.io.files import write_text_atomic
from cdi_rl.configs import TrainConfig, config_to_dict, load_config
from cdi_rl.learning.agent import Agent, buffer_kwargs, feature_dim, make_agent, make_curiosity
from cdi_rl.learning.backends import load_sac, random_keys, set_random_keys
from cdi_rl.learning.buffer import MachineReplayBuffer
from cdi_rl.learning.callbacks import (
    CheckpointCallback,
    EvalCallback,
    ProgressCallback,
    tensorboard_writer,
)
from cdi_rl.learning.eval_log import EVAL_FIELDS, truncate_rows
from cdi_rl.learning.rewards import SampleRewards
from cdi_rl.learning.run_folder import (
    MARK,
    TRAIN_MARKS,
    clear,
    holds_run,
    new_checkpoint,
    recover_checkpoint,
    replace_checkpoint,
)
from cdi_rl.learning.stopping import StopCallback, stop_on_signals
from cdi_rl.learning.task import (
    AdaptationTask,
    make_task,
    make_task_env,
    task_machine,
)
from cdi_rl.ltl import to_str
from cdi_rl.rm.machine import RewardMachine

__all__ = [
    "RUN_FILES",
    "RunInterrupted",
    "TrainResult",
    "load_policy",
    "load_run_config",
    "train",
    "write_toml",
]

RUN_FILES = (
    "config.toml",
    "task.json",
    "eval.csv",
    "transitions.jsonl",
    "final_model.zip",
    "summary.json",
    "tb",
)
"""What :func:`train` writes in a run folder, but for the checkpoint."""


class RunInterrupted(KeyboardInterrupt):
    """Ctrl-C stopped a run while it learned, after a checkpoint of the step reached.

    :ivar out: the run folder (resume it with ``train(..., resume=True)``).
    :ivar step: the checkpoint's step.
    """

    def __init__(self, out: Path, step: int) -> None:
        super().__init__(f"interrupted at step {step}")
        self.out, self.step = out, step


@dataclass(frozen=True, slots=True)
class TrainResult:
    """The outcome of a run.

    :ivar out: the run folder.
    :ivar steps: env steps taken in all.
    :ivar success_rate: the last evaluation's success rate.
    :ivar resumed_from: the checkpoint step the run resumed from, or ``None``.
    """

    out: Path
    steps: int
    success_rate: float
    resumed_from: int | None


def train(
    config: TrainConfig,
    out: str | Path,
    *,
    resume: bool = False,
    progress: IO[str] | None = None,
    tensorboard: bool = True,
) -> TrainResult:
    """Train ``config.method`` on the config's task, writing the run folder ``out``.

    :param resume: continue the run in ``out`` from its checkpoint; without one (a run stopped
        before its first checkpoint, a missing or empty folder) start it from scratch.
    :param progress: a stream for the progress bar, or ``None``.
    :param tensorboard: write TensorBoard scalars when tensorboard is installed.
    :raises InputError: ``out`` holds a run and ``resume`` is false.
    :raises RunInterrupted: Ctrl-C while learning (a checkpoint was written first).
    """
    out = Path(out)
    ckpt = recover_checkpoint(out) if resume and out.is_dir() else None
    if not resume and holds_run(out, TRAIN_MARKS):
        raise InputError("the folder already holds a run: resume it, or choose another", str(out))
    if resume and ckpt is None and out.is_dir():
        clear(out, RUN_FILES)  # stopped before its first checkpoint: start again
    out.mkdir(parents=True, exist_ok=True)
    if config.sac.torch_threads:
        torch.set_num_threads(config.sac.torch_threads)
    task = make_task(config.task)
    rm = task_machine(task, config.rewards)
    state = _read_state(ckpt) if ckpt is not None else None
    record = _open_record(out, config, state)
    prefix = f"resume{state['step']}-" if state is not None else ""
    draws = config.seed + (0 if state is None else int(state["step"]))  # the pool's draws
    env = make_task_env(
        task, rm, terminate_on_dead=config.rewards.terminate_on_dead, record=record,
        episode_prefix=prefix, seed=draws,
    )  # fmt: skip
    eval_env = make_task_env(
        task, rm, terminate_on_dead=config.rewards.terminate_on_dead, split="eval"
    )
    waypoints = task.dense_waypoints() if config.rewards.shaping == "dense" else None
    if ckpt is None or state is None:
        write_toml(config_to_dict(config), out / "config.toml")
        _write_task(task, rm, out / "task.json")
        agent = make_agent(config, env, rm, waypoints)
    else:
        agent = _load_agent(config, env, rm, waypoints, ckpt, state)
        truncate_rows(out / "eval.csv", int(state["step"]))
    try:
        episodes = task.eval_episodes(config.eval.episodes)
        result = _learn(
            config, agent, (eval_env, episodes), rm, out, record, state, progress, tensorboard
        )
    finally:
        env.close()
        if record is not None:
            record.close()
    return result


def _learn(
    config: TrainConfig,
    agent: Agent,
    evaluation: tuple[Any, int],
    rm: RewardMachine,
    out: Path,
    record: IO[str] | None,
    state: dict[str, Any] | None,
    progress: IO[str] | None,
    tensorboard: bool,
) -> TrainResult:
    eval_env, episodes = evaluation  # the env and its episodes: one per held-out state
    writer = tensorboard_writer(out / "tb") if tensorboard else None
    bar = ProgressCallback(config.steps, progress) if progress is not None else None
    evaluator = EvalCallback(
        eval_env, rm, out / "eval.csv", config.eval.every, episodes, writer,
        bar.set_success if bar is not None else None,
    )  # fmt: skip
    start = 0 if state is None else int(state["step"])
    evaluator.episodes_done = 0 if state is None else int(state["episodes_done"])

    def save(model: Any) -> None:
        _save_checkpoint(agent, out, record, evaluator.episodes_done)

    checkpoints = CheckpointCallback(save, config.eval.checkpoint_every, start)
    stop = StopCallback(save, checkpoints)
    callbacks = [evaluator, checkpoints, stop]
    if bar is not None:
        callbacks.insert(0, bar)
    remaining = max(config.steps - start, 0)
    with stop_on_signals(stop) as deliver:
        if remaining:
            agent.model.learn(remaining, callback=callbacks, reset_num_timesteps=state is None)
        if writer is not None:
            writer.close()
        if stop.saved_at is not None:
            deliver(lambda: RunInterrupted(out, stop.saved_at or 0))
        result = _finish(config, agent, evaluator, out, state)
    return result


def _finish(
    config: TrainConfig,
    agent: Agent,
    evaluator: EvalCallback,
    out: Path,
    state: dict[str, Any] | None,
) -> TrainResult:
    agent.model.save(out / "final_model.zip", exclude=["replay_buffer_kwargs"])
    last = evaluator.last or {"success_rate": 0.0}
    resumed = None if state is None else int(state["step"])
    summary = {
        "method": config.method,
        "novelty": config.task.novelty,
        "steps": agent.model.num_timesteps,
        "success_rate": last["success_rate"],
        "resumed_from": resumed,
        "csv_fields": list(EVAL_FIELDS),
    }
    write_text_atomic(out / "summary.json", json.dumps(summary, indent=2) + "\n")
    return TrainResult(out, agent.model.num_timesteps, float(last["success_rate"]), resumed)


# -- checkpoints ----------------------------------------------------------------------------


def _save_checkpoint(agent: Agent, out: Path, record: IO[str] | None, episodes_done: int) -> None:
    """Write model, replay buffer and the rest beside the old checkpoint; swap them."""
    tmp = new_checkpoint(out)
    model = agent.model
    model.save(tmp / "model.zip", exclude=["replay_buffer_kwargs"])
    model.save_replay_buffer(tmp / "replay.pkl")
    if record is not None:
        record.flush()
        os.fsync(record.fileno())
    state = {
        "step": model.num_timesteps,
        "episodes_done": episodes_done,
        "record_offset": record.tell() if record is not None else 0,
        "icm": agent.curiosity.state_dict() if agent.curiosity is not None else None,
        "rng": _rng_state(model),
    }
    torch.save(state, tmp / MARK)
    replace_checkpoint(out)


def _read_state(ckpt: Path) -> dict[str, Any]:
    """Return a checkpoint's ``state.pt``.

    :raises InputError: it cannot be read (a damaged file).
    """
    try:
        state = torch.load(ckpt / MARK, weights_only=False)
    except Exception as e:  # a damaged pickle raises many kinds of errors
        raise InputError(f"cannot read the checkpoint: {e}; remove {ckpt} to start again from "
                         "scratch", str(ckpt / MARK)) from None  # fmt: skip
    if not isinstance(state, dict) or "step" not in state:
        raise InputError("not a checkpoint of cdi-train", str(ckpt / MARK))
    return state


def _load_agent(
    config: TrainConfig,
    env: Any,
    rm: RewardMachine,
    waypoints: Any,
    ckpt: Path,
    state: dict[str, Any],
) -> Agent:
    rewards = SampleRewards(rm, config.rewards, config.sac.gamma, waypoints)
    curiosity = make_curiosity(config, env, rm.n_states) if config.rewards.curiosity else None
    if curiosity is not None:
        curiosity.load_state_dict(state["icm"])
    kwargs = buffer_kwargs(rewards, curiosity, feature_dim(env, rm.n_states), rm.n_states,
                           config.sac.batch_size)  # fmt: skip
    model = load_sac(ckpt / "model.zip", config.sac.backend, env=env, replay_buffer_kwargs=kwargs)
    model.load_replay_buffer(ckpt / "replay.pkl")
    buf = model.replay_buffer
    if not isinstance(buf, MachineReplayBuffer):
        raise InputError(f"{ckpt}: the replay buffer is not a MachineReplayBuffer")
    buf.attach(rewards, curiosity)
    assert model.env is not None
    model._last_obs = model.env.reset()  # type: ignore[assignment]  # an episode boundary
    _set_rng_state(model, state["rng"])
    return Agent(model, rewards, curiosity)


def _rng_state(model: Any) -> dict[str, Any]:
    return {
        "torch": torch.get_rng_state(),
        "numpy": np.random.get_state(),
        "random": random.getstate(),
        "action_space": model.action_space.np_random.bit_generator.state,
        "backend": random_keys(model),  # SBX: its JAX keys
    }


def _set_rng_state(model: Any, rng: dict[str, Any]) -> None:
    torch.set_rng_state(rng["torch"])
    np.random.set_state(rng["numpy"])
    random.setstate(rng["random"])
    model.action_space.np_random.bit_generator.state = rng["action_space"]
    set_random_keys(model, rng.get("backend", {}))


def _open_record(out: Path, config: TrainConfig, state: dict[str, Any] | None) -> IO[str] | None:
    if not config.task.record:
        return None
    path = out / "transitions.jsonl"
    if state is None:
        return path.open("w", encoding="utf-8")
    f = path.open("r+" if path.exists() else "w+", encoding="utf-8")
    f.seek(int(state["record_offset"]))
    f.truncate()
    return f


# -- run folder -----------------------------------------------------------------------------


def _write_task(task: AdaptationTask, rm: RewardMachine, path: Path) -> None:
    data = {
        "novelty": task.config.novelty,
        "scope": task.config.scope,
        "failed_operator": task.failed,
        "failure_status": task.status,
        "failure_state" if task.config.scope == "operator" else "start_state": str(task.start),
        "imagined_plan": list(task.names),
        "checkpoints": [str(c) for c in task.steps],
        "waypoints": task.waypoints.round(4).tolist(),
        "machine_states": rm.n_states,
        "machine_formula": to_str(rm.states[rm.initial]),
    }
    write_text_atomic(path, json.dumps(data, indent=2) + "\n")


def write_toml(data: dict[str, Any], path: Path) -> None:
    """Write nested dicts of scalars and lists as TOML (tables for nested dicts)."""
    lines = [f"{k} = {_toml_value(v)}" for k, v in data.items() if not isinstance(v, dict)]
    for k, v in data.items():
        if isinstance(v, dict):
            lines += ["", f"[{k}]"] + [f"{kk} = {_toml_value(vv)}" for kk, vv in v.items()]
    write_text_atomic(path, "\n".join(lines) + "\n")


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    raise TypeError(f"cannot write {value!r} as TOML")


def load_policy(
    path: str | Path, env: Any = None, backend: str | None = None
) -> OffPolicyAlgorithm:
    """Load a saved model (``final_model.zip`` or a checkpoint) for inference.

    The machine and the ICM are not part of the file: the model gets a plain one-slot
    replay buffer (``model.predict`` needs none; continue *training* with ``train(resume=True)``).

    :param backend: the ``[sac] backend`` that saved it; ``None``: the one in the run's
        ``config.toml`` (beside the file, or one folder up for a checkpoint), else ``"sb3"``.
    """
    from stable_baselines3.common.buffers import ReplayBuffer

    path = Path(path)
    if backend is None:
        configs = [p / "config.toml" for p in (path.parent, path.parent.parent)]
        found = next((c for c in configs if c.is_file()), None)
        backend = load_config(found).sac.backend if found is not None else "sb3"
    return load_sac(
        path,
        backend,
        env=env,
        custom_objects={"replay_buffer_class": ReplayBuffer, "buffer_size": 1},
    )


def load_run_config(out: str | Path, **overrides: Any) -> TrainConfig:
    """Return the configuration saved in a run folder (``overrides`` as in ``load_config``)."""
    path = Path(out) / "config.toml"
    if not path.exists():
        raise InputError(f"{out} holds no run (config.toml is missing)")
    return load_config(path, **overrides)
