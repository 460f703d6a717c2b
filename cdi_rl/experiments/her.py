"""The HyGOAL-like baseline: goal-conditioned SAC with hindsight experience replay on ``β``.

The paper's HyGOAL baseline (Algorithm 1's failure detection, then goal-conditioned RL with
HER towards the failed operator's effects): the regressed ``β`` (``o_f``'s effects and what
the rest of the plan needs of them, the same ``β`` as every method's) is the goal, and
SB3's :class:`~stable_baselines3.HerReplayBuffer` relabels stored transitions with goals the
agent did reach. :class:`GoalTaskEnv` turns the task env (cdi-train's, with the *goal* machine:
one checkpoint, no invariant, the episode ends on success) into a goal-conditioned one:

- ``observation``: the world's own features (the machine one-hot dropped);
- ``achieved_goal``: one bit per literal of ``β`` (sorted positive atoms, then sorted negated
  ones): 1 when the literal holds in the detector's state;
- ``desired_goal``: all ones (every literal of ``β`` holds);
- ``compute_reward``: ``R`` when every bit matches, else 0, with ``R = rewards.checkpoint +
  rewards.goal`` (what the ``sac`` method is paid on success).

It uses no reward machine, no imagined plan, no shaping, no curiosity. Training episodes start
in the task's training starts (``[task] pool``), evaluations once from each held-out state.
The known domain's plan from ``s_f`` is ``o_f`` alone, so the plan's subgoals are ``β``'s
literals. Needs torch and SB3.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Literal

import gymnasium as gym
import numpy as np

from cdi_plan.problem import Goal
from cdi_rl.configs import TrainConfig, config_to_dict
from cdi_rl.envs import Detector

__all__ = ["HER_GOAL_SELECTION", "HER_SAMPLED_GOALS", "GoalTaskEnv", "train_her"]

HER_SAMPLED_GOALS = 4
"""Virtual transitions per real one (SB3's default and the HER paper's ``k = 4``)."""
HER_GOAL_SELECTION = "future"
"""Relabel with a goal achieved later in the same episode (the HER paper's best strategy)."""


class GoalTaskEnv(gym.Wrapper[Any, Any, Any, Any]):
    """A task env as a goal-conditioned env (Dict observation, ``compute_reward``).

    :param env: the task env (``make_task_env``; flat observation: world features, one-hot).
    :param goal: the failed operator's effects.
    :param n_features: how many observation entries are the world's own.
    :param reward: paid when the achieved goal equals the desired one.
    :param detector: the detector giving the symbolic state of a world observation.
    """

    def __init__(
        self,
        env: gym.Env[Any, Any],
        goal: Goal,
        n_features: int,
        reward: float = 1.0,
        detector: Detector | None = None,
    ) -> None:
        super().__init__(env)
        self.positive = tuple(sorted(goal.positive))
        self.negative = tuple(sorted(goal.negative))
        self.n_features, self.reward, self.detector = n_features, reward, detector or Detector()
        inner = env.observation_space
        if not isinstance(inner, gym.spaces.Box) or len(inner.shape) != 1:
            raise ValueError(f"GoalTaskEnv needs a flat Box observation, not {inner}")
        k = len(self.positive) + len(self.negative)
        bits = gym.spaces.Box(0.0, 1.0, (k,), np.float32)
        self.observation_space = gym.spaces.Dict(
            {
                "observation": gym.spaces.Box(
                    inner.low[:n_features], inner.high[:n_features], dtype=np.float32
                ),
                "achieved_goal": bits,
                "desired_goal": bits,
            }
        )
        self.desired = np.ones(k, np.float32)

    def goal_bits(self, world_obs: np.ndarray) -> np.ndarray:
        """Return, per literal of the goal, whether it holds for a world observation."""
        facts = self.detector(world_obs).facts
        bits = [a in facts for a in self.positive] + [a not in facts for a in self.negative]
        return np.asarray(bits, np.float32)

    def _observe(self, obs: np.ndarray) -> dict[str, np.ndarray]:
        world = np.asarray(obs[: self.n_features], np.float32)
        return {
            "observation": world,
            "achieved_goal": self.goal_bits(world),
            "desired_goal": self.desired.copy(),
        }

    def reset(self, **kwargs: Any) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        """Reset the task env."""
        obs, info = self.env.reset(**kwargs)
        return self._observe(obs), info

    def step(self, action: Any) -> tuple[dict[str, np.ndarray], float, bool, bool, dict[str, Any]]:
        """Step; the reward is :meth:`compute_reward` of the new achieved goal."""
        obs, _, terminated, truncated, info = self.env.step(action)
        d = self._observe(obs)
        reward = float(self.compute_reward(d["achieved_goal"], d["desired_goal"], info))
        return d, reward, terminated, truncated, info

    def compute_reward(self, achieved_goal: Any, desired_goal: Any, info: Any) -> np.ndarray:
        """Return ``reward`` where every bit of the achieved goal matches, else 0 (batched)."""
        match = np.all(np.abs(np.asarray(achieved_goal) - np.asarray(desired_goal)) < 0.5, -1)
        out: np.ndarray = match.astype(np.float32) * np.float32(self.reward)
        return out


def train_her(config: TrainConfig, out: str | Path) -> list[dict[str, float]]:
    """Train goal-conditioned SAC + HER on ``config``'s task; write the run folder ``out``.

    The folder has ``config.toml``, ``eval.csv`` (cdi-train's columns),
    ``transitions.jsonl`` (when ``task.record``), ``final_model.zip`` and ``summary.json``.
    No checkpoints: an interrupted run starts again. ``sac.learning_starts`` is raised to the
    horizon when below it (HER samples complete episodes only).
    """
    import torch
    from stable_baselines3 import HerReplayBuffer

    from cdi_rl.learning.agent import sac_kwargs
    from cdi_rl.learning.backends import sac_class
    from cdi_rl.learning.callbacks import EvalCallback
    from cdi_rl.learning.eval_log import read_rows
    from cdi_rl.learning.train import write_toml

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    if config.sac.torch_threads:
        torch.set_num_threads(config.sac.torch_threads)
    rm, env, eval_env, episodes = _goal_envs(config, out / "transitions.jsonl")
    write_toml(config_to_dict(config), out / "config.toml")
    kwargs = sac_kwargs(config)
    kwargs["learning_starts"] = max(config.sac.learning_starts, config.task.horizon)
    her = {"n_sampled_goal": HER_SAMPLED_GOALS, "goal_selection_strategy": HER_GOAL_SELECTION}
    model = sac_class(config.sac.backend)(
        "MultiInputPolicy", env, replay_buffer_class=HerReplayBuffer,
        replay_buffer_kwargs=her, **kwargs,
    )  # fmt: skip
    evaluator = EvalCallback(eval_env, rm, out / "eval.csv", config.eval.every, episodes)
    try:
        model.learn(config.steps, callback=[evaluator])
    finally:
        env.close()
    model.save(out / "final_model.zip", exclude=["replay_buffer_kwargs"])
    last = evaluator.last or {"success_rate": 0.0}
    summary = {"method": "her", "novelty": config.task.novelty, "steps": model.num_timesteps,
               "success_rate": last["success_rate"]}  # fmt: skip
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n", encoding="utf-8")
    return read_rows(out / "eval.csv")


def _goal_envs(config: TrainConfig, record: Path) -> tuple[Any, GoalTaskEnv, GoalTaskEnv, int]:
    """Return the goal machine, the training and eval envs, and the evaluation's episodes.

    The training env records when asked; an evaluation runs once from each held-out state.
    """
    from cdi_rl.learning.agent import feature_dim
    from cdi_rl.learning.task import make_task, make_task_env, task_machine

    task = make_task(config.task)
    rm = task_machine(task, config.rewards)
    reward = config.rewards.checkpoint + config.rewards.goal
    dead = config.rewards.terminate_on_dead
    envs = []
    splits: tuple[tuple[Path | None, Literal["train", "eval"]], ...] = (
        (record if config.task.record else None, "train"), (None, "eval"),
    )  # fmt: skip
    for sink, split in splits:
        inner = make_task_env(
            task, rm, terminate_on_dead=dead, record=sink, split=split, seed=config.seed
        )
        envs.append(GoalTaskEnv(inner, task.goal, feature_dim(inner, rm.n_states), reward))
    return rm, envs[0], envs[1], task.eval_episodes(config.eval.episodes)
