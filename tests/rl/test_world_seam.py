"""The World seam: the built-in worlds implement it, the registry serves it, steps perceive once."""

from __future__ import annotations

import numpy as np
import pytest

from cdi_plan.exceptions import InputError
from cdi_plan.model import State, parse_atom
from cdi_plan.problem import Goal
from cdi_rl.cdi.environment import make_ipt_env
from cdi_rl.cdi.values import StretchIPT
from cdi_rl.envs import World, load_world, make_tabletop, register_world, registry
from cdi_rl.envs.executors import SnapshotEnv
from cdi_rl.envs.registry import world_names
from cdi_rl.rm.machine import RewardMachine
from cdi_rl.rm.wrapper import machine_step


@pytest.mark.parametrize("novelty", ["base", "locked", "lightoff"])
def test_the_tabletop_world_implements_the_seam(novelty: str) -> None:
    world = load_world("tabletop", novelty)
    assert isinstance(world, World) and world.name == "tabletop" and world.novelty == novelty
    env = world.make_env()
    assert isinstance(env, SnapshotEnv)
    obs, _ = env.reset(seed=0)
    state = world.detector()(obs)
    assert not state.fluents and world.detector(fluents=True)(obs).fluents
    for op in world.known_domain.operators:
        action = parse_atom(f"{op.name}({','.join(v.lstrip('?') for v, _ in op.parameters)})")
        ex = world.executor(action)
        assert ex is not None and ex.action is not None and ex.action.name == op.name
    assert world.task.goal(State(frozenset({parse_atom("at(can,drop_bin)")})))
    assert all(o in world.object_types for a in state.facts for o in a.args)
    width = obs.shape[0]
    assert world.frames and all(max(f.columns) < width for f in world.frames)
    pokes = world.pokes(obs)
    assert pokes and all(p(obs).shape == env.action_space.shape for p in pokes)


def test_the_robosuite_world_is_registered_without_importing_robosuite() -> None:
    import sys

    world = load_world("robosuite", "hole")
    assert isinstance(world, World) and world.known_domain.name == "pickplace"
    assert "robosuite" in world_names()
    assert "robosuite" not in sys.modules or "mujoco" in sys.modules  # made lazily


def test_unknown_worlds_and_novelties_are_input_errors(monkeypatch: pytest.MonkeyPatch) -> None:
    with pytest.raises(InputError, match="valid names"):
        load_world("mars")
    with pytest.raises(InputError, match="'holes'"):
        load_world("tabletop", "holes")
    monkeypatch.setattr(registry, "_WORLDS", dict(registry._WORLDS))  # undone after the test
    register_world("envs-only", make_tabletop)
    with pytest.raises(InputError, match="no World"):
        load_world("envs-only")


class CountingDetector:
    """The world's detector, counting its calls."""

    def __init__(self) -> None:
        self.inner = load_world("tabletop", "locked").detector()
        self.calls = 0

    def __call__(self, obs: np.ndarray) -> State:
        self.calls += 1
        return self.inner(obs)


def test_a_step_of_the_cdi_env_perceives_once() -> None:
    world = load_world("tabletop", "locked")
    env = world.make_env()
    obs, _ = env.reset(seed=0)
    snap = env.snapshot()  # type: ignore[attr-defined]
    start = world.detector()(obs)
    goal = Goal(frozenset({parse_atom("at_gripper(gripper,drop_bin)")}))
    ipt = StretchIPT(parse_atom("reach_drop(gripper,can,pick_bin,drop_bin)"), "timeout", start,
                     snap, goal, (), np.asarray(obs, dtype=np.float64))  # fmt: skip
    machine = RewardMachine.from_plan([start, ipt.goal_state()], numeric="none", invariant="none")
    detector = CountingDetector()
    made = make_ipt_env(ipt, world.make_env, machine, detector, horizon=20, slots=4)
    made.env.reset()
    assert detector.calls == 1
    for i in range(5):
        seen, _, _, _, info = made.env.step(np.array([0.1, 0.0, 0.0, 1.0], np.float32))
        assert detector.calls == 2 + i
        assert machine_step(info).state == detector.inner(seen[:-4])
        assert info["is_success"] is False
