"""Shared helpers for the tabletop world tests."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from cdi_rl.envs import Detector, TabletopEnv

REPO = Path(__file__).resolve().parents[3]
DOMAIN = REPO / "domains" / "pickplace.pddl"
PROBLEM = REPO / "problems" / "pickplace.pddl"
NOVELTIES = ("hole", "elevated", "obstacle", "locked", "lightoff")
ALL_WORLDS = ("base", *NOVELTIES)


@pytest.fixture
def detector() -> Detector:
    return Detector()


def random_rollout(env: TabletopEnv, seed: int, steps: int) -> list[np.ndarray]:
    """Return the observations of a seeded random-action rollout (resetting on termination)."""
    rng = np.random.default_rng(seed)
    obs, _ = env.reset(seed=seed)
    out = [obs]
    for _ in range(steps):
        obs, _, terminated, _, _ = env.step(rng.uniform(-1, 1, 4).astype(np.float32))
        out.append(obs)
        if terminated:
            obs, _ = env.reset()
            out.append(obs)
    return out


def act(env: TabletopEnv, dx: float, dy: float, dz: float, grip: float, n: int = 1) -> np.ndarray:
    """Apply the same action ``n`` times; return the last observation."""
    obs = None
    for _ in range(n):
        obs, *_ = env.step(np.array([dx, dy, dz, grip], dtype=np.float32))
    assert obs is not None
    return obs


def move_to(env: TabletopEnv, target: tuple[float, float, float], grip: float) -> np.ndarray:
    """Drive the gripper to ``target`` at full speed (unobstructed); return the observation."""
    step = env.config.max_step
    obs = None
    for _ in range(200):
        g = np.array(env.gripper_position)
        v = np.array(target) - g
        n = float(np.linalg.norm(v))
        if n < 1e-9:
            break
        v = v / step if n <= step else v / n
        obs, *_ = env.step(np.array([*v, grip], dtype=np.float32))
    if obs is None:
        obs, *_ = env.step(np.array([0, 0, 0, grip], dtype=np.float32))
    return obs
