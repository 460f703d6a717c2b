"""The paper's baselines: presets without aids, the task from its start, the bridge policy."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

from cdi_plan.exceptions import InputError
from cdi_rl.configs import CDI_METHODS, METHODS, config_from_dict
from cdi_rl.envs.pickplace.operators import TASK_GOAL
from cdi_rl.envs.registry import load_world
from cdi_rl.experiments.methods import get_method
from cdi_rl.experiments.spec import RunSpec
from cdi_rl.learning.eval_log import read_rows
from cdi_rl.learning.task import make_task, task_machine
from cdi_rl.presets import AIDS, PRESETS
from cdi_rl.rm.machine import RewardMachine

POOL = {"task": {"pool": 2, "held_out": 2}}


@pytest.mark.parametrize("method", ["rapidlearn", "sac-task", "ltlgo"])
def test_the_paper_baselines_get_no_aid(method: str) -> None:
    config = config_from_dict({}, method=method)
    for section, key, off in AIDS.values():
        assert getattr(getattr(config, section), key) == off, (method, key)
    assert not config.rewards.curiosity and config.rewards.combine == "extrinsic"


def test_the_task_methods_learn_the_task_and_cdi_adapt_refuses_them() -> None:
    assert set(CDI_METHODS) < set(METHODS) == set(PRESETS)
    for method in ("sac-task", "ltlgo"):
        config = config_from_dict({}, method=method)
        assert config.task.scope == "task" and config.task.horizon == 200
        assert method not in CDI_METHODS
    from cdi_rl.cdi.adapt import adapt

    with pytest.raises(InputError, match="scope"):
        adapt(config_from_dict({}, method="ltlgo"), "unused-folder-never-made")
    assert not Path("unused-folder-never-made").exists()


def _reset_obs(world: Any, snapshot: object) -> np.ndarray:
    env = world.make_env().unwrapped
    obs, _ = env.reset(options={"snapshot": snapshot})
    return np.asarray(obs)


def test_a_task_from_its_start_starts_where_the_pool_episodes_start() -> None:
    config = config_from_dict(POOL, method="sac-task", novelty="locked")
    task = make_task(config.task)
    assert task.goal == TASK_GOAL and task.trace[0].facts == task.start.facts
    assert TASK_GOAL(task.trace[-1])
    assert len(task.train_starts) == len(task.eval_starts) == 2
    world = load_world("tabletop", "locked")
    env = world.make_env().unwrapped
    for first, starts in ((config.task.pool_seed, task.train_starts),
                          (config.task.held_out_seed, task.eval_starts)):  # fmt: skip
        fresh, _ = env.reset(seed=first)  # the first seed of each range fails as s_f did
        assert np.allclose(_reset_obs(world, starts[0]), fresh)
    # the held-out episodes are not training episodes
    train = {tuple(np.round(_reset_obs(world, s), 6)) for s in task.train_starts}
    held = {tuple(np.round(_reset_obs(world, s), 6)) for s in task.eval_starts}
    assert not train & held


def test_the_operator_task_trains_and_is_evaluated_in_failure_states() -> None:
    config = config_from_dict(POOL, method="rapidlearn", novelty="locked")
    task = make_task(config.task)
    world = load_world("tabletop", "locked")
    det = world.detector(fluents=True)
    for snapshot in (*task.train_starts, *task.eval_starts):
        assert det(_reset_obs(world, snapshot)).facts == task.start.facts
    assert task.starts("train") == list(task.train_starts)
    no_pool = make_task(config_from_dict({}, method="rapidlearn", novelty="locked").task)
    assert no_pool.starts("eval") == no_pool.starts("train") == [no_pool.snapshot]
    # one evaluation episode per held-out state kept, else [eval] episodes
    assert task.eval_episodes(5) == len(task.eval_starts) == 2 and no_pool.eval_episodes(5) == 5


def test_the_ltlgo_machine_is_the_known_plan_without_invariants() -> None:
    config = config_from_dict({}, method="ltlgo", novelty="locked")
    task = make_task(config.task)
    rm = task_machine(task, config.rewards)
    assert isinstance(rm, RewardMachine) and rm.n_states == len(task.steps) + 1  # and the start
    assert "G(" not in str(rm.states[rm.initial])  # the locked door may be opened
    assert task.names == ("reach_pick", "pick", "reach_drop", "drop")


class _Line(gym.Env[np.ndarray, np.ndarray]):
    """A point on a line: the action moves it; the goal is x >= 1."""

    observation_space = gym.spaces.Box(-5.0, 5.0, (1,), np.float32)
    action_space = gym.spaces.Box(-1.0, 1.0, (1,), np.float32)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> Any:
        self.x = 0.0
        return np.array([self.x], np.float32), {}

    def step(self, action: Any) -> Any:
        self.x += float(action[0])
        return np.array([self.x], np.float32), 0.0, False, False, {}


def _finish(env: Any, obs: np.ndarray) -> tuple[np.ndarray, bool, int]:
    """A planner that walks to x = 1 in steps of 1 when x >= 0, and fails when x < 0."""
    if obs[0] < 0:
        return obs, False, 0
    steps = 0
    while env.unwrapped.x < 1:
        obs, *_ = env.step(np.array([1.0], np.float32))
        steps += 1
    return obs, True, steps


def test_the_planner_call_ends_the_episode_and_pays_only_on_the_goal() -> None:
    from cdi_rl.experiments.bridge import PlannerCall

    env = PlannerCall(_Line(), _finish, reward=2.0)
    assert env.action_space.shape == (2,)
    env.reset()
    obs, reward, terminated, _, info = env.step(np.array([-0.5, -1.0], np.float32))  # act
    assert obs[0] == pytest.approx(-0.5) and reward == 0.0 and not terminated
    obs, reward, terminated, _, info = env.step(np.array([0.0, 1.0], np.float32))  # call: fails
    assert terminated and reward == 0.0 and not info["is_success"]
    env.reset()
    obs, reward, terminated, _, info = env.step(np.array([0.3, 0.9], np.float32))  # call from 0
    assert terminated and reward == 2.0 and info["is_success"] and obs[0] >= 1
    assert env.calls == 2 and env.planner_steps == 1


@pytest.mark.java
def test_the_bridge_policy_counts_the_planners_steps_in_the_budget(tmp_path: Path) -> None:
    config = config_from_dict(
        {"task": {"pool": 2, "held_out": 1}, "eval": {"every": 100},
         "sac": {"learning_starts": 50, "batch_size": 16, "net_arch": [16]}},
        method="rapidlearn", novelty="elevated", steps=150,
    )  # fmt: skip
    rows = get_method("bridge").run(RunSpec("tabletop", "elevated", "bridge", 0, config), tmp_path)
    assert rows and rows[-1]["step"] >= 150 and all(r["eval_episodes"] == 1 for r in rows)
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["steps"] > summary["agent_steps"]  # the random policy calls the planner
    assert read_rows(tmp_path / "eval.csv") == rows
