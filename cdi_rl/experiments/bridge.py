"""The bridge-policy baseline: SAC with one more action, "call the planner".

Li, Kumar, Lozano-Pérez and Kaelbling (2024, *Learning to bridge the gap: efficient novelty
recovery with planning and reinforcement learning*): when a plan fails, a *bridge policy* acts
in the world until it hands control back to the planner, and learns from whether the planner's
plan then completes the task. Here, from each failure state of Algorithm 1 (the hybrid agent
runs its plan and meets the novelty), SAC acts with the world's actions plus one entry; when
that entry is above 0 (:data:`CALL`) the agent calls the planner: it plans the task from the
state it perceives, in its *known* domain, and runs the plan's executors
(:class:`PlannerCall`). The episode ends there, paid ``[rewards] checkpoint + goal`` if the
task's goal then holds and 0 otherwise. Nothing else pays: no machine, no curiosity, no shaping,
no aid of the CDI presets.

The protocol is the CDI methods': training episodes start in draws from the pool of failure
states (``[task] pool``), each evaluation runs the deterministic policy once from each held-out
state (``[task] held_out``); success is the task's goal after the call. The steps the planner's
executors take count towards the budget like the policy's (the ``step`` column is env steps,
both together); the learner sees one transition per call. Works in any world (through
:class:`~cdi_rl.cdi.hybrid.HybridAgent`). Needs torch, SB3 and the planner (Java).
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

import gymnasium as gym
import numpy as np
from gymnasium.wrappers import TimeLimit
from stable_baselines3.common.callbacks import BaseCallback

from cdi_plan.exceptions import InputError
from cdi_rl.configs import TrainConfig, config_to_dict
from cdi_rl.learning.callbacks import evaluate
from cdi_rl.learning.episodes import ResetInto
from cdi_rl.learning.eval_log import Row, append_row, read_rows, start_log

if TYPE_CHECKING:
    from stable_baselines3.common.base_class import BaseAlgorithm

    from cdi_rl.cdi.hybrid import HybridAgent

__all__ = [
    "BRIDGE_FIELDS",
    "CALL",
    "BridgeCallback",
    "PlannerCall",
    "plan_finisher",
    "train_bridge",
]

CALL = 0.0
"""The last action entry above this calls the planner."""
BRIDGE_FIELDS = ("step", "success_rate", "mean_return", "mean_length", "episodes_done",
                 "train_success", "calls", "wall_s", "eval_episodes")  # fmt: skip
"""Columns of a bridge run's ``eval.csv``."""

Finish = Callable[[gym.Env[np.ndarray, np.ndarray], np.ndarray], tuple[np.ndarray, bool, int]]
"""``finish(env, obs)`` -> the observation after the planner's plan, whether the task's goal
holds, the env steps the plan took."""


class PlannerCall(gym.Wrapper[np.ndarray, np.ndarray, np.ndarray, np.ndarray]):
    """A world env whose action has one more entry: above :data:`CALL`, call the planner.

    :param env: the world (unwrapped: the planner's executors step it).
    :param finish: plans from the current observation and runs the plan (:func:`plan_finisher`).
    :param reward: paid when the task's goal holds after a call.
    """

    def __init__(
        self, env: gym.Env[np.ndarray, np.ndarray], finish: Finish, reward: float = 1.0
    ) -> None:
        super().__init__(env)
        inner = env.action_space
        if not isinstance(inner, gym.spaces.Box) or len(inner.shape) != 1:
            raise InputError(f"the bridge policy needs a flat Box action space, not {inner}")
        low = np.append(inner.low, -1.0).astype(np.float32)
        high = np.append(inner.high, 1.0).astype(np.float32)
        self.action_space = gym.spaces.Box(low, high, dtype=np.float32)
        self.finish, self.reward = finish, reward
        self.planner_steps = 0
        self.calls = 0
        self._obs: np.ndarray | None = None

    def reset(self, **kwargs: Any) -> tuple[np.ndarray, dict[str, Any]]:
        """Reset the world."""
        obs, info = self.env.reset(**kwargs)
        self._obs = obs
        return obs, info

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """Act in the world, or call the planner (the episode then ends)."""
        a = np.asarray(action, dtype=np.float32)
        if a[-1] > CALL and self._obs is not None:
            obs, success, steps = self.finish(self.env, self._obs)
            self.planner_steps += steps
            self.calls += 1
            self._obs = obs
            info = {"is_success": success, "planner_steps": steps}
            return obs, self.reward if success else 0.0, True, False, info
        obs, _, terminated, truncated, info = self.env.step(a[:-1])
        self._obs = obs
        return obs, 0.0, terminated, truncated, {**info, "is_success": False}


def plan_finisher(agent: HybridAgent) -> Finish:
    """Return a :data:`Finish` that plans with the hybrid agent's domain and executors."""
    from cdi_rl.envs.executors import run_plan

    def finish(
        env: gym.Env[np.ndarray, np.ndarray], obs: np.ndarray
    ) -> tuple[np.ndarray, bool, int]:
        plan = agent.plan(agent.detector(obs))
        if plan is None:
            return obs, False, 0
        goal = agent.world.task.goal
        run = run_plan(env, [agent.executor(a) for a in plan], agent.detector, goal=goal, obs=obs)
        steps = sum(r.steps for r in run.results)
        last = run.results[-1].obs if run.results else obs
        return last, run.success, steps

    return finish


def train_bridge(config: TrainConfig, out: str | Path) -> list[Row]:
    """Train the bridge policy on ``config``'s world and novelty; write the run folder ``out``.

    The folder has ``config.toml``, ``eval.csv`` (:data:`BRIDGE_FIELDS`), ``final_model.zip``
    and ``summary.json``. No checkpoints: an interrupted run starts again.

    :raises InputError: the plan does not fail under the novelty.
    """
    import torch

    from cdi_rl.cdi.hybrid import HybridAgent
    from cdi_rl.envs.registry import load_world
    from cdi_rl.learning.agent import sac_kwargs
    from cdi_rl.learning.backends import sac_class
    from cdi_rl.learning.train import write_toml

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    if config.sac.torch_threads:
        torch.set_num_threads(config.sac.torch_threads)
    world = load_world(config.task.world, config.task.novelty)
    agent = HybridAgent(config, world)
    failure = agent.first_failure(config.task.failure_seed)
    if failure is None:
        raise InputError(f"the plan does not fail under novelty {config.task.novelty!r}")
    pool = agent.failure_pool(failure.plan, failure.index, failure.result)
    here = [failure.result.snapshot]
    train_starts = [s.snapshot for s in pool.train] if pool is not None and pool.train else here
    held = [s.snapshot for s in pool.held_out] if pool is not None and pool.held_out else here
    finish, reward = plan_finisher(agent), config.rewards.checkpoint + config.rewards.goal

    def make(
        starts: Sequence[object], order: Literal["random", "cycle"]
    ) -> tuple[PlannerCall, ResetInto]:
        call = PlannerCall(world.make_env().unwrapped, finish, reward)
        env = TimeLimit(call, max_episode_steps=config.task.horizon)
        return call, ResetInto(env, starts, order=order, seed=config.seed)

    calls, env = make(train_starts, "random")
    _, eval_env = make(held, "cycle")
    write_toml(config_to_dict(config), out / "config.toml")
    model = sac_class(config.sac.backend)("MlpPolicy", env, **sac_kwargs(config))
    every = BridgeCallback(eval_env, calls, out / "eval.csv", config.steps, config.eval.every,
                           len(held))  # fmt: skip
    try:
        model.learn(config.steps, callback=every)
    finally:
        env.close()
    model.save(out / "final_model.zip")
    last = every.last or {"success_rate": 0.0}
    summary = {"method": "bridge", "novelty": config.task.novelty, "steps": every.env_steps(),
               "agent_steps": model.num_timesteps, "calls": calls.calls,
               "success_rate": last["success_rate"]}  # fmt: skip
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n", encoding="utf-8")
    return read_rows(out / "eval.csv")


class BridgeCallback(BaseCallback):
    """Evaluate every ``every`` env steps (the policy's and the planner's); stop at the budget.

    :param eval_env: the evaluation env (held-out starts, in turn).
    :param calls: the training env's planner calls (their steps count).
    :param csv_path: the ``eval.csv`` to append to.
    :param budget: env steps in all.
    :param every: env steps between evaluations.
    :param episodes: episodes per evaluation.
    """

    def __init__(
        self,
        eval_env: gym.Env[np.ndarray, np.ndarray],
        calls: PlannerCall,
        csv_path: Path,
        budget: int,
        every: int,
        episodes: int,
    ) -> None:
        super().__init__()
        self.eval_env, self.calls, self.csv_path = eval_env, calls, csv_path
        self.budget, self.every, self.episodes = budget, every, episodes
        self.episodes_done = 0
        self.next_eval = every
        self.last: Row | None = None
        self._t0 = time.perf_counter()

    def env_steps(self) -> int:
        """Return the env steps taken in training: the policy's and its planner calls'."""
        return int(self.num_timesteps) + self.calls.planner_steps

    def _on_training_start(self) -> None:
        self._t0 = time.perf_counter()
        start_log(self.csv_path, BRIDGE_FIELDS)

    def _on_step(self) -> bool:
        self.episodes_done += int(np.sum(self.locals.get("dones", 0)))
        steps = self.env_steps()
        if steps >= self.next_eval:
            self.run_eval()
            self.next_eval = (steps // self.every + 1) * self.every
        return steps < self.budget

    def _on_training_end(self) -> None:
        if self.last is None or self.last["step"] != self.env_steps():
            self.run_eval()

    def run_eval(self) -> Row:
        """Evaluate now (once from each held-out state) and append the row."""
        result = evaluate(self.model, self.eval_env, None, self.episodes)
        model: BaseAlgorithm = self.model
        success = list(model.ep_success_buffer or ())
        row: Row = {
            "step": self.env_steps(),
            "success_rate": result.success_rate,
            "mean_return": result.mean_return,
            "mean_length": result.mean_length,
            "episodes_done": self.episodes_done,
            "train_success": float(np.mean(success)) if success else 0.0,
            "calls": self.calls.calls,
            "wall_s": time.perf_counter() - self._t0,
            "eval_episodes": self.episodes,
        }
        append_row(self.csv_path, row, BRIDGE_FIELDS)
        self.last = row
        return row
