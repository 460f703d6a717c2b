"""The tabletop world as a Gymnasium env: API, determinism, kinematics, grasping, novelties."""

from __future__ import annotations

import math
import pickle
import re
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from hypothesis import given, settings
from hypothesis import strategies as st

from cdi_plan.exceptions import InputError
from cdi_rl.envs import GYM_ID, TabletopEnv, make_tabletop
from cdi_rl.envs.pickplace.observation import FIELDS, OBS_DIM, field_slice

from .conftest import ALL_WORLDS, act, move_to, random_rollout


@pytest.mark.parametrize("novelty", [*ALL_WORLDS, "locked+lightoff", "hole+elevated"])
def test_check_env_is_clean(novelty: str) -> None:
    check_env(TabletopEnv(novelty), skip_render_check=True)


def test_check_env_with_rendering_is_clean() -> None:
    pytest.importorskip("matplotlib")
    check_env(gym.make(GYM_ID, novelty="hole", render_mode="rgb_array").unwrapped)


def test_gym_id_makes_the_world_with_its_horizon() -> None:
    env = gym.make(GYM_ID, novelty="hole")
    assert isinstance(env.unwrapped, TabletopEnv)
    assert env.unwrapped.novelty_name == "hole"
    env.reset(seed=0)
    zero = np.zeros(4, dtype=np.float32)
    for t in range(200):
        _, _, terminated, truncated, _ = env.step(zero)
        assert not terminated
        assert truncated == (t == 199)


def test_make_tabletop_rejects_a_bad_horizon() -> None:
    with pytest.raises(InputError, match="max_episode_steps"):
        make_tabletop(max_episode_steps=0)


@pytest.mark.parametrize("novelty", ALL_WORLDS)
def test_same_seed_same_episode_other_seed_other_episode(novelty: str) -> None:
    a = random_rollout(TabletopEnv(novelty), seed=7, steps=150)
    b = random_rollout(TabletopEnv(novelty), seed=7, steps=150)
    c = random_rollout(TabletopEnv(novelty), seed=8, steps=150)
    assert len(a) == len(b)
    assert all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))
    assert not np.array_equal(a[0], c[0])


def test_observation_layout_is_documented_and_complete() -> None:
    assert sum(width for _, width, _ in FIELDS) == OBS_DIM
    covered = sorted(i for name, _, _ in FIELDS for i in range(OBS_DIM)[field_slice(name)])
    assert covered == list(range(OBS_DIM))
    env = TabletopEnv()
    obs, _ = env.reset(seed=3)
    assert np.allclose(obs[field_slice("gripper_pos")], env.gripper_position)
    assert np.allclose(obs[field_slice("can_pos")], env.can_position)
    assert np.allclose(
        obs[field_slice("can_rel")], np.subtract(env.can_position, env.gripper_position), atol=1e-6
    )
    assert obs[field_slice("light_on")][0] == 1.0


@pytest.mark.parametrize("novelty", ALL_WORLDS)
def test_random_play_keeps_bounds_and_never_penetrates(novelty: str) -> None:
    env = TabletopEnv(novelty)
    rng = np.random.default_rng(1)
    env.reset(seed=1)
    cfg = env.config
    for _ in range(1500):
        action = rng.uniform(-1.5, 1.5, 4).astype(np.float32)  # out-of-range values are clipped
        obs, _, terminated, _, _ = env.step(action)
        assert env.observation_space.contains(obs)
        x, y, z = env.gripper_position
        assert cfg.x_range[0] <= x <= cfg.x_range[1] and cfg.y_range[0] <= y <= cfg.y_range[1]
        assert 0.0 < z <= cfg.z_max
        assert not env._hits(x, y, z)
        if terminated:
            env.reset()


@settings(max_examples=40, deadline=None)
@given(
    seed=st.integers(0, 10_000),
    actions=st.lists(st.tuples(*[st.floats(-1, 1, allow_nan=False)] * 4), min_size=1, max_size=40),
)
def test_property_gripper_moves_at_most_max_step_per_axis(
    seed: int, actions: list[tuple[float, float, float, float]]
) -> None:
    env = TabletopEnv("locked")
    env.reset(seed=seed)
    for a in actions:
        before = np.array(env.gripper_position)
        env.step(np.array(a, dtype=np.float32))
        moved = np.abs(np.array(env.gripper_position) - before)
        assert np.all(moved <= env.config.max_step * np.abs(a[:3]) + 1e-9)
        assert not env._hits(*env.gripper_position)


def test_bad_actions_raise_input_errors() -> None:
    env = TabletopEnv()
    env.reset(seed=0)
    with pytest.raises(InputError, match="NaN"):
        env.step(np.array([np.nan, 0, 0, 0], dtype=np.float32))
    with pytest.raises(InputError, match="4 numbers"):
        env.step(np.zeros(3, dtype=np.float32))


def _grasp_point(env: TabletopEnv) -> tuple[float, float, float]:
    cfg = env.config
    x, y, z = env.can_position
    return (x, y, z - cfg.can_height / 2 + cfg.grasp_height)


def _grasp(env: TabletopEnv) -> None:
    gp = _grasp_point(env)
    move_to(env, (gp[0], gp[1], 0.2), -1.0)
    move_to(env, gp, -1.0)
    act(env, 0, 0, 0, 1.0)


def test_closing_away_from_the_can_grasps_nothing() -> None:
    env = TabletopEnv()
    env.reset(seed=2)
    gp = _grasp_point(env)
    move_to(env, (gp[0], gp[1], gp[2] + 0.05), -1.0)
    obs = act(env, 0, 0, 0, 1.0)
    assert obs[field_slice("can_grasped")][0] == 0.0
    assert obs[field_slice("gripper_closed")][0] == 1.0


def test_closed_gripper_reaching_the_can_does_not_grasp_it() -> None:
    env = TabletopEnv()
    env.reset(seed=2)
    gp = _grasp_point(env)
    move_to(env, (gp[0], gp[1], 0.2), 1.0)
    obs = move_to(env, gp, 1.0)
    assert obs[field_slice("can_grasped")][0] == 0.0


def test_grasped_can_follows_the_gripper_and_falls_into_the_drop_bin() -> None:
    env = TabletopEnv()
    env.reset(seed=4)
    _grasp(env)
    offset = np.subtract(env.can_position, env.gripper_position)
    move_to(env, (env.gripper_position[0], env.gripper_position[1], 0.2), 1.0)
    move_to(env, (0.3, 0.0, 0.2), 1.0)
    assert np.allclose(np.subtract(env.can_position, env.gripper_position), offset)
    _, reward, terminated, _, info = env.step(np.array([0, 0, 0, -1], dtype=np.float32))
    assert env.can_position[2] == pytest.approx(env.config.can_height / 2)
    assert (reward, terminated, info["success"]) == (1.0, True, True)


def test_can_released_over_the_table_lands_on_it_without_success() -> None:
    env = TabletopEnv()
    env.reset(seed=4)
    _grasp(env)
    move_to(env, (env.gripper_position[0], env.gripper_position[1], 0.2), 1.0)
    move_to(env, (0.0, 0.2, 0.2), 1.0)
    _, reward, terminated, _, _ = env.step(np.array([0, 0, 0, -1], dtype=np.float32))
    assert env.can_position[2] == pytest.approx(env.config.can_height / 2)
    assert (reward, terminated) == (0.0, False)


def test_held_can_collides_with_a_bin_wall_but_the_open_gripper_passes_through_the_can() -> None:
    env = TabletopEnv()
    env.reset(seed=5)
    gp = _grasp_point(env)
    move_to(env, (gp[0], gp[1], 0.2), -1.0)
    move_to(env, gp, -1.0)
    move_to(env, (gp[0], gp[1] + 0.02, gp[2]), -1.0)  # the fingers straddle a resting can
    assert env.gripper_position == pytest.approx((gp[0], gp[1] + 0.02, gp[2]))
    move_to(env, gp, -1.0)
    act(env, 0, 0, 0, 1.0)
    wall_inner = env.config.pick_center[0] + env.config.bin_half[0]
    move_to(env, (0.0, env.gripper_position[1], env.gripper_position[2]), 1.0)
    can_edge = env.can_position[0] + env.config.can_radius
    assert can_edge == pytest.approx(wall_inner, abs=2e-4)  # stopped at the wall, not through it


def test_gripper_stops_on_the_table() -> None:
    env = TabletopEnv()
    env.reset(seed=0)
    move_to(env, (-0.15, 0.2, 0.2), -1.0)
    act(env, 0, 0, -1, -1, n=20)
    assert env.gripper_position[2] == pytest.approx(env.config.gripper_half_height)


def test_snapshot_restores_the_exact_continuation() -> None:
    env = TabletopEnv("locked")
    env.reset(seed=9)
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, (60, 4)).astype(np.float32)
    for a in actions[:30]:
        env.step(a)
    snap = env.snapshot()
    first = [env.step(a)[0] for a in actions[30:]]
    env.restore(snap)
    second = [env.step(a)[0] for a in actions[30:]]
    assert all(np.array_equal(x, y) for x, y in zip(first, second, strict=True))


# ------------------------------------------------------------------------- novelties, physically
def _carry_can_to_drop_center(env: TabletopEnv, height: float) -> None:
    _grasp(env)
    move_to(env, (env.gripper_position[0], env.gripper_position[1], height), 1.0)
    move_to(env, (0.3, 0.0, height), 1.0)


def test_hole_plate_catches_the_can_unless_it_is_over_the_hole() -> None:
    env = TabletopEnv("hole")
    env.reset(seed=3)
    rim = env.layout.drop_floor + env.config.wall_height
    _carry_can_to_drop_center(env, 0.2)
    _, _, terminated, _, _ = env.step(np.array([0, 0, 0, -1], dtype=np.float32))
    bottom = env.can_position[2] - env.config.can_height / 2
    assert not terminated and bottom == pytest.approx(rim + 0.01)

    env.reset(seed=3)
    hx, hy, _ = env.layout.hole  # type: ignore[misc]
    _grasp(env)
    offset = np.subtract(env.can_position, env.gripper_position)
    move_to(env, (env.gripper_position[0], env.gripper_position[1], 0.2), 1.0)
    move_to(env, (hx - offset[0], hy - offset[1], 0.2), 1.0)
    _, reward, terminated, _, _ = env.step(np.array([0, 0, 0, -1], dtype=np.float32))
    assert terminated and reward == 1.0


def test_hole_position_is_random_and_off_centre() -> None:
    env = TabletopEnv("hole")
    holes = set()
    for seed in range(20):
        env.reset(seed=seed)
        hx, hy, _ = env.layout.hole  # type: ignore[misc]
        assert math.hypot(hx - 0.3, hy) >= 0.05
        holes.add((round(hx, 4), round(hy, 4)))
    assert len(holes) == 20


def test_elevated_bin_blocks_a_low_carry_and_accepts_a_high_one() -> None:
    env = TabletopEnv("elevated")
    env.reset(seed=1)
    _carry_can_to_drop_center(env, 0.15)
    pedestal_face = 0.3 - env.config.bin_half[0] - env.config.wall_thickness
    assert env.can_position[0] + env.config.can_radius <= pedestal_face + 1e-6
    env.reset(seed=1)
    _carry_can_to_drop_center(env, 0.4)
    _, reward, terminated, _, _ = env.step(np.array([0, 0, 0, -1], dtype=np.float32))
    assert terminated and reward == 1.0
    assert env.can_position[2] == pytest.approx(0.2 + env.config.can_height / 2)


def test_obstacle_pole_stands_on_the_straight_path() -> None:
    env = TabletopEnv("obstacle")
    for seed in range(10):
        env.reset(seed=seed)
        px, py, _ = env.layout.pole  # type: ignore[misc]
        cx, cy, _ = env.can_position
        # the pole's centre is on the segment from the can to the drop bin's centre
        cross = (px - cx) * (0.0 - cy) - (py - cy) * (0.3 - cx)
        assert abs(cross) < 1e-12 and cx < px < 0.3


def test_locked_door_holds_until_the_lock_zone_is_visited_then_swings_open() -> None:
    env = TabletopEnv("locked")
    env.reset(seed=2)
    move_to(env, (-0.1, 0.0, 0.25), -1.0)
    act(env, 1, 0, 0, -1, n=20)
    assert env.locked and env.door_angle == 0.0
    assert env.gripper_position[0] < 0.0
    zone = env.layout.lock_zone
    assert zone is not None
    move_to(env, (zone.x, zone.y, zone.z), -1.0)
    assert not env.locked
    move_to(env, (-0.1, 0.0, 0.25), -1.0)
    act(env, 1, 0, 0, -1, n=20)
    assert env.gripper_position[0] > 0.2
    assert env.door_angle >= math.pi / 4
    opened = env.door_angle
    act(env, -1, 0, 0, -1, n=20)  # the door does not swing back
    assert env.door_angle == opened


def test_lightoff_hides_the_can_until_the_switch_is_visited() -> None:
    env = TabletopEnv("lightoff")
    obs, _ = env.reset(seed=6)
    hidden = np.concatenate([obs[field_slice("can_pos")], obs[field_slice("can_rel")]])
    assert not hidden.any() and obs[field_slice("light_on")][0] == 0.0
    zone = env.layout.switch_zone
    assert zone is not None
    obs = move_to(env, (zone.x, zone.y, zone.z), -1.0)
    assert obs[field_slice("light_on")][0] == 1.0
    assert np.allclose(obs[field_slice("can_pos")], env.can_position)


@pytest.mark.parametrize("novelty", ["hole", "elevated", "obstacle", "locked"])
def test_every_novelty_changes_the_geometry(novelty: str) -> None:
    base, changed = TabletopEnv(), TabletopEnv(novelty)
    base.reset(seed=0)
    changed.reset(seed=0)
    assert changed.scene != base.scene


def test_docs_observation_table_matches_the_code() -> None:
    text = (Path(__file__).resolve().parents[3] / "docs" / "worlds.md").read_text()
    rows = re.findall(r"^\| (\d+)(?:\u2013(\d+))? \| `(\w+)` \| (.+) \|$", text, re.MULTILINE)
    documented = [(name, int(lo), int(hi or lo), doc) for lo, hi, name, doc in rows]
    expected = [
        (name, field_slice(name).start, field_slice(name).stop - 1, doc) for name, _, doc in FIELDS
    ]
    assert documented == expected


def test_reset_into_a_snapshot_continues_from_it() -> None:
    env = make_tabletop("hole")
    env.reset(seed=4)
    for _ in range(10):
        env.step(np.array([0.5, 0.2, 0.1, -1], dtype=np.float32))
    snap = env.unwrapped.snapshot()  # type: ignore[attr-defined]
    obs_a = env.unwrapped._observe()  # type: ignore[attr-defined]
    env.reset(seed=99)
    obs_b, info = env.reset(options={"snapshot": snap})
    assert np.array_equal(obs_a, obs_b) and info == {"success": False}
    with pytest.raises(InputError, match="unknown reset option"):
        env.reset(options={"snap": snap})
    with pytest.raises(InputError, match="WorldSnapshot"):
        env.reset(options={"snapshot": 3})


def test_rgb_array_rendering() -> None:
    pytest.importorskip("matplotlib")
    env = TabletopEnv("locked", render_mode="rgb_array")
    env.reset(seed=0)
    image = env.render()
    assert image is not None and image.dtype == np.uint8 and image.ndim == 3
    assert image.shape[2] == 3 and image.std() > 0
    assert TabletopEnv().render() is None
    with pytest.raises(InputError, match="render_mode"):
        TabletopEnv(render_mode="human")


def test_importing_the_worlds_loads_no_heavy_library() -> None:
    code = (
        "import sys, cdi_rl.envs; "
        "print(sorted(m for m in ('matplotlib', 'torch', 'unified_planning', 'robosuite') "
        "if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_worlds_pickle_and_vectorise() -> None:
    env = TabletopEnv("locked+lightoff")
    env.reset(seed=1)
    clone = pickle.loads(pickle.dumps(env))
    action = np.array([0.3, 0.1, -0.2, 1.0], dtype=np.float32)
    assert np.array_equal(env.step(action)[0], clone.step(action)[0])
    vec = gym.make_vec(GYM_ID, num_envs=2, vectorization_mode="sync", novelty="hole")
    obs, _ = vec.reset(seed=0)
    assert obs.shape == (2, OBS_DIM)
    vec.close()
