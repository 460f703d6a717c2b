"""Novelty and world registries: names, errors, user-defined novelties and oracles."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np
import pytest

from cdi_plan.exceptions import InputError
from cdi_rl.envs import (
    Detector,
    Novelty,
    TabletopEnv,
    base_plan,
    make_world,
    novelty_names,
    oracle_plan,
    register_novelty,
    register_oracle,
    run_plan,
    world_names,
)
from cdi_rl.envs.pickplace import novelties as novelties_module
from cdi_rl.envs.pickplace import oracles as oracles_module
from cdi_rl.envs.pickplace.geometry import Box
from cdi_rl.envs.pickplace.layout import Layout, WorldConfig
from cdi_rl.envs.pickplace.operators import TASK_GOAL


def test_names() -> None:
    assert novelty_names() == ("base", "elevated", "hole", "lightoff", "locked", "obstacle")
    assert "tabletop" in world_names()


def test_unknown_novelty_lists_the_valid_names() -> None:
    with pytest.raises(InputError) as err:
        TabletopEnv("holes")
    assert "'holes'" in str(err.value)
    for name in novelty_names():
        assert name in str(err.value)


def test_unknown_world_lists_the_valid_names() -> None:
    with pytest.raises(InputError, match=r"valid names: .*tabletop"):
        make_world("mujoco")


def test_repeated_or_reserved_novelties_are_rejected() -> None:
    with pytest.raises(InputError, match="twice"):
        TabletopEnv("hole+hole")
    with pytest.raises(InputError, match="already registered"):
        register_novelty(novelties_module.Hole())
    with pytest.raises(InputError, match="cannot register"):
        register_novelty(_Named("base"))


@dataclass(frozen=True)
class _Named(Novelty):
    label: str

    name: ClassVar[str] = "named"
    breaks: ClassVar[str | None] = None
    summary: ClassVar[str] = "test"

    def __post_init__(self) -> None:
        object.__setattr__(self, "name", self.label)

    def apply(self, layout: Layout, cfg: WorldConfig, rng: np.random.Generator) -> None:
        """Change nothing."""


@dataclass(frozen=True)
class _Lid(Novelty):
    """A lid on the pick bin: the can cannot be reached until... never (no oracle trick)."""

    name: ClassVar[str] = "lid"
    breaks: ClassVar[str | None] = "reach_pick"
    summary: ClassVar[str] = "a lid covers the pick bin"

    def apply(self, layout: Layout, cfg: WorldConfig, rng: np.random.Generator) -> None:
        """Put a thin box over the pick bin."""
        x, y = cfg.pick_center
        hx, hy = cfg.bin_half
        layout.extra_boxes.append(Box(x - hx - 0.02, x + hx + 0.02, y - hy - 0.02, y + hy + 0.02,
                                      0.1, 0.11))  # fmt: skip


def test_a_user_novelty_and_oracle_plug_in(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(novelties_module, "_REGISTRY", dict(novelties_module._REGISTRY))
    monkeypatch.setattr(oracles_module, "_ORACLES", dict(oracles_module._ORACLES))
    register_novelty(_Lid())
    assert "lid" in novelty_names()
    env = make_world("tabletop", "lid")
    result = run_plan(env, base_plan(), Detector(), goal=TASK_GOAL, seed=0)
    assert result.failed is not None and result.failed.name == "reach_pick"
    with pytest.raises(InputError, match="no oracle"):
        oracle_plan("lid")
    register_oracle("lid", lambda plan, c: plan)
    assert [e.name for e in oracle_plan("lid")] == [e.name for e in base_plan()]
    with pytest.raises(InputError, match="already registered"):
        register_oracle("lid", lambda plan, c: plan)


def test_novelty_objects_and_sequences_are_accepted() -> None:
    env = TabletopEnv([novelties_module.Elevated(height=0.1), "hole"])
    env.reset(seed=0)
    assert env.layout.drop_floor == 0.1 and env.layout.hole is not None
    assert env.novelty_name == "elevated+hole"


def test_a_hole_that_cannot_fit_is_an_input_error() -> None:
    with pytest.raises(InputError, match="does not fit"):  # found at construction
        TabletopEnv([novelties_module.Hole(min_offset=0.5)])


@pytest.mark.parametrize("height", [0.1, 0.3])
def test_elevated_oracle_adapts_to_the_bin_height(height: float) -> None:
    env = TabletopEnv([novelties_module.Elevated(height=height)])
    detector = Detector()
    assert all(
        run_plan(env, oracle_plan("elevated"), detector, goal=TASK_GOAL, seed=s).success
        for s in range(20)
    )
    assert not run_plan(env, base_plan(), detector, goal=TASK_GOAL, seed=0).success


def test_world_config_rejects_sizes_that_break_the_kinematics() -> None:
    with pytest.raises(InputError, match="jump through a wall"):
        WorldConfig(max_step=0.05)
    with pytest.raises(InputError, match="positive"):
        WorldConfig(can_radius=0.0)
    with pytest.raises(InputError, match="max_episode_steps"):
        WorldConfig(max_episode_steps=0)
