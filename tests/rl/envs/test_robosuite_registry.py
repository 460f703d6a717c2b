"""The robosuite world's registry entry and import boundary: these run without robosuite."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from cdi_plan.exceptions import InputError
from cdi_rl.envs import ROBOSUITE_GYM_ID, make_world, world_names
from cdi_rl.envs.robosuite.layout import (
    ROBOSUITE_WORLD,
    RobosuiteConfig,
    check_novelties,
    sample_robosuite_layout,
    to_task,
    to_world,
)


def test_robosuite_is_a_registered_world_and_gym_id() -> None:
    import gymnasium as gym

    assert "robosuite" in world_names()
    assert ROBOSUITE_GYM_ID in gym.registry


def test_importing_cdi_rl_loads_neither_robosuite_nor_mujoco() -> None:
    code = (
        "import sys, cdi_rl, cdi_rl.envs, cdi_rl.cli.world\n"
        "bad = [m for m in sys.modules if m.split('.')[0] in ('robosuite', 'mujoco')]\n"
        "print(bad); sys.exit(1 if bad else 0)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert out.returncode == 0, out.stdout + out.stderr


def test_unknown_novelty_is_rejected_before_robosuite_is_built() -> None:
    with pytest.raises(InputError, match="unknown novelty 'holes'"):
        make_world("robosuite", "holes")
    with pytest.raises(InputError, match="at least 1"):
        make_world("robosuite", "base", max_episode_steps=0)


def test_task_frame_round_trip_and_orientation() -> None:
    p = np.array([0.3, -0.1, 0.2])
    assert np.allclose(to_task(to_world(p)), p)
    # pick -> drop is world +y; the compartment of robosuite's can target is at world (0.2, 0.405)
    assert np.allclose(to_world((*ROBOSUITE_WORLD.drop_center, 0.0)), (0.2, 0.405, 0.82))
    assert np.allclose(to_world((*ROBOSUITE_WORLD.pick_center, 0.0)), (0.2, -0.375, 0.82))


def test_layouts_are_drawn_from_the_generator() -> None:
    names = check_novelties("hole+locked+lightoff")
    a = sample_robosuite_layout(names, np.random.default_rng(3))
    b = sample_robosuite_layout(names, np.random.default_rng(3))
    c = sample_robosuite_layout(names, np.random.default_rng(4))
    assert a == b
    assert a != c
    assert a.lock_zone is not None and a.switch_zone is not None
    assert a.hole is not None and abs(a.hole[0] - ROBOSUITE_WORLD.drop_center[0]) >= 0.06


def test_config_rejects_a_timestep_that_does_not_divide_the_control_period() -> None:
    with pytest.raises(InputError, match="does not divide"):
        RobosuiteConfig(sim_timestep=0.003)
    RobosuiteConfig(sim_timestep=0.005)
