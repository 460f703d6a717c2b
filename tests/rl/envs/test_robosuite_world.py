"""The robosuite world: real robosuite and MuJoCo, a few short episodes per claim."""

from __future__ import annotations

import ctypes.util
import math
import os
import subprocess
import sys
import warnings
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest

pytest.importorskip("robosuite")

from cdi_plan.exceptions import InputError
from cdi_plan.model import Atom
from cdi_rl.envs import Detector, base_plan, execute, make_world, oracle_plan, run_plan
from cdi_rl.envs.pickplace.observation import field_slice
from cdi_rl.envs.pickplace.operators import TASK_GOAL
from cdi_rl.envs.robosuite.controllers import RobosuiteControllers
from cdi_rl.envs.robosuite.layout import ROBOSUITE_WORLD

pytestmark = pytest.mark.robosuite

DETECTOR = Detector(world=ROBOSUITE_WORLD)
CONTROLLERS = RobosuiteControllers()
BREAKS = {  # novelty -> (failing base executor, its status)
    "hole": ("drop", "timeout"),
    "elevated": ("reach_drop", "timeout"),
    "obstacle": ("reach_drop", "timeout"),
    "locked": ("reach_drop", "timeout"),
    "lightoff": ("reach_pick", "not_applicable"),
}
_ENVS: dict[str, Any] = {}


def world(novelty: str) -> Any:
    """Return a cached TimeLimit(RobosuitePickPlaceEnv) (building one takes about a second)."""
    if novelty not in _ENVS:
        _ENVS[novelty] = make_world("robosuite", novelty)
    return _ENVS[novelty]


@pytest.fixture(scope="module", autouse=True)
def _close_worlds() -> Iterator[None]:
    yield
    for env in _ENVS.values():
        env.close()
    _ENVS.clear()


def test_gymnasium_check_env_is_clean() -> None:
    from gymnasium.utils.env_checker import check_env

    env = world("locked+lightoff").unwrapped
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env, skip_render_check=True)
    assert [str(w.message) for w in caught] == []


def test_gym_id_builds_the_world_with_its_time_limit() -> None:
    import gymnasium as gym

    from cdi_rl.envs import ROBOSUITE_GYM_ID

    env = gym.make(ROBOSUITE_GYM_ID, novelty="obstacle")
    try:
        assert env.spec is not None and env.spec.max_episode_steps == 300
        base: Any = env.unwrapped
        assert base.novelties == ("obstacle",)
        obs, _ = env.reset(seed=0)
        assert obs[field_slice("pole_present")][0] == 1.0
    finally:
        env.close()


def test_action_is_4d_osc_position_and_validated() -> None:
    env = world("base")
    assert env.action_space.shape == (4,)
    assert env.unwrapped.sim_env.action_dim == 4  # OSC_POSITION (3) + gripper (1)
    env.reset(seed=0)
    with pytest.raises(InputError):
        env.step(np.array([0.0, 0.0, np.nan, 0.0]))
    with pytest.raises(InputError):
        env.step(np.zeros(3))


def test_same_seed_same_episode_and_seeds_differ() -> None:
    env = world("hole")
    runs = []
    for seed in (5, 5, 6):
        obs, _ = env.reset(seed=seed)
        for _ in range(5):
            obs, *_ = env.step(np.array([0.5, -0.2, 0.1, 1.0], dtype=np.float32))
        runs.append(obs)
    assert np.array_equal(runs[0], runs[1])
    assert not np.allclose(runs[0][field_slice("hole")], runs[2][field_slice("hole")])


def test_timeout_is_a_truncation_not_a_termination() -> None:
    env = make_world("robosuite", "base", max_episode_steps=3)
    try:
        env.reset(seed=0)
        flags = [env.step(np.zeros(4, dtype=np.float32))[2:4] for _ in range(3)]
    finally:
        env.close()
    assert flags == [(False, False), (False, False), (False, True)]


@pytest.mark.parametrize("seed", [0, 1])
def test_base_plan_solves_the_base_world(seed: int) -> None:
    env = world("base")
    result = run_plan(env, base_plan(CONTROLLERS), DETECTOR, goal=TASK_GOAL, seed=seed)
    assert [r.status for r in result.results] == ["success"] * 4
    assert result.success
    assert result.results[-1].terminated  # the env's own success agrees with the detector


@pytest.mark.parametrize("novelty", sorted(BREAKS))
def test_each_novelty_breaks_its_operator_and_its_oracle_solves_it(novelty: str) -> None:
    env = world(novelty)
    failed = run_plan(env, base_plan(CONTROLLERS), DETECTOR, goal=TASK_GOAL, seed=0).failed
    assert failed is not None
    assert (failed.name, failed.status) == BREAKS[novelty]
    solved = run_plan(env, oracle_plan(novelty, CONTROLLERS), DETECTOR, goal=TASK_GOAL, seed=0)
    assert solved.success, [(r.name, r.status) for r in solved.results]


def test_unlocked_door_really_swings_open_on_its_hinge() -> None:
    env = world("locked")
    result = run_plan(env, oracle_plan("locked", CONTROLLERS), DETECTOR, goal=TASK_GOAL, seed=1)
    reach = next(r for r in result.results if r.name == "reach_drop")
    assert Atom("open", ("door",)) in reach.end.facts
    assert env.unwrapped.scene.door_angle() >= math.pi / 4
    # locked, the same push leaves the door shut
    failed = run_plan(env, base_plan(CONTROLLERS), DETECTOR, goal=TASK_GOAL, seed=1).failed
    assert failed is not None and failed.name == "reach_drop"
    assert env.unwrapped.scene.door_angle() < 0.1


def test_dark_world_masks_the_can_until_the_switch() -> None:
    env = world("lightoff")
    obs, _ = env.reset(seed=2)
    assert not np.any(obs[field_slice("can_pos")]) and not np.any(obs[field_slice("can_rel")])
    state = DETECTOR(obs)
    assert not any("can" in a.args for a in state.facts)
    assert all("can" not in f.args for f in state.fluents)
    assert env.unwrapped.scene.model.light_active.sum() == 0
    light = oracle_plan("lightoff", CONTROLLERS)[0]
    result = execute(env, light, obs, DETECTOR)
    assert result.success
    assert Atom("at", ("can", "pick_bin")) in result.end.facts
    assert env.unwrapped.scene.model.light_active.sum() > 0


def test_reset_into_the_failure_state_lets_the_oracle_finish() -> None:
    env = world("hole")
    failed = run_plan(env, base_plan(CONTROLLERS), DETECTOR, goal=TASK_GOAL, seed=3).failed
    assert failed is not None and failed.name == "drop"
    obs, _ = env.reset(options={"snapshot": failed.snapshot})
    assert DETECTOR(obs).facts == failed.start.facts
    rest = [e for e in oracle_plan("hole", CONTROLLERS) if e.name == "drop_through_hole"]
    assert run_plan(env, rest, DETECTOR, goal=TASK_GOAL, obs=obs).success


@pytest.mark.skipif(ctypes.util.find_library("OSMesa") is None, reason="needs libOSMesa")
def test_cli_renders_an_offscreen_frame(tmp_path: Path) -> None:
    out = tmp_path / "out.png"
    cmd = [sys.executable, "-m", "cdi_rl.cli.world", "--world", "robosuite", "--novelty",
           "locked", "--oracle", "--render", str(out)]  # fmt: skip
    env = {**os.environ, "MUJOCO_GL": "osmesa"}
    done = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=300)
    assert done.returncode == 0, done.stdout + done.stderr
    assert "goal reached" in done.stdout and "-(locked door)" in done.stdout
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
