"""The detector: predicates and thresholds, numeric fluents, the dark, the PDDL vocabulary."""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pddl
import pytest
from hypothesis import given
from hypothesis import strategies as st

from cdi_plan.model import Atom, parse_atom
from cdi_rl.envs import Detector, DetectorConfig, TabletopEnv
from cdi_rl.envs.perception import quantise
from cdi_rl.envs.pickplace.observation import field_slice
from cdi_rl.envs.pickplace.operators import OBJECT_TYPES

from .conftest import ALL_WORLDS, DOMAIN, random_rollout


def _start(seed: int = 0, novelty: str = "base") -> np.ndarray:
    obs, _ = TabletopEnv(novelty).reset(seed=seed)
    return np.array(obs, dtype=np.float32)


def _set(obs: np.ndarray, name: str, values: list[float]) -> np.ndarray:
    out = np.array(obs, dtype=np.float32)
    out[field_slice(name)] = values
    return out


def test_initial_state_of_the_base_world(detector: Detector) -> None:
    state = detector(_start())
    assert state.facts == {
        parse_atom("at(can,pick_bin)"),
        parse_atom("gripper_open(gripper)"),
        parse_atom("light_on"),
    }


def _with_gripper_at_offset(obs: np.ndarray, dxy: float, dz: float) -> np.ndarray:
    """Place the gripper ``dxy`` (along x) and ``dz`` from the can's grasp point."""
    w = Detector().world
    can = obs[field_slice("can_pos")].astype(np.float64)
    grasp = can + np.array([0.0, 0.0, -w.can_height / 2 + w.grasp_height])
    g = grasp + np.array([dxy, 0.0, dz])
    out = _set(obs, "gripper_pos", list(g))
    return _set(out, "can_rel", list(can - g))


@pytest.mark.parametrize(
    ("dxy", "dz", "near"),
    [(0.0, 0.0, True), (0.0195, 0.0, True), (0.0, -0.0195, True), (0.0205, 0.0, False),
     (0.0, 0.0205, False), (0.015, 0.015, True)],
)  # fmt: skip
def test_near_threshold(detector: Detector, dxy: float, dz: float, near: bool) -> None:
    obs = _with_gripper_at_offset(_start(1), dxy, dz)
    assert detector(obs).holds(Atom("near", ("gripper", "can"))) is near


def test_near_implies_the_world_would_grasp() -> None:
    env, detector = TabletopEnv(), Detector()
    for seed in range(30):
        env.reset(seed=seed)
        w = env.config
        cx, cy, cz = env.can_position
        dz = float(np.random.default_rng(seed).uniform(-0.03, 0.03))
        env._g = [cx + 0.01, cy, cz - w.can_height / 2 + w.grasp_height + dz]
        near = detector(env._observe()).holds(Atom("near", ("gripper", "can")))
        env._actuate(True)
        assert not near or env._grasped


@pytest.mark.parametrize(
    ("xy", "at_pick"),
    [((-0.3, 0.0), True), ((-0.3 + 0.08, 0.12), True), ((-0.3 + 0.0805, 0.0), False),
     ((-0.3, -0.1205), False), ((0.3, 0.0), False)],
)  # fmt: skip
def test_at_gripper_is_over_the_bin_interior(
    detector: Detector, xy: tuple[float, float], at_pick: bool
) -> None:
    obs = _set(_start(), "gripper_pos", [xy[0], xy[1], 0.3])
    assert detector(obs).holds(Atom("at_gripper", ("gripper", "pick_bin"))) is at_pick


@pytest.mark.parametrize(("bottom", "inside"), [(0.0, True), (0.0599, True), (0.06, False)])
def test_at_can_needs_the_can_below_the_rim(
    detector: Detector, bottom: float, inside: bool
) -> None:
    obs = _start()
    can = obs[field_slice("can_pos")]
    obs = _set(obs, "can_pos", [can[0], can[1], bottom + 0.04])
    assert detector(obs).holds(Atom("at", ("can", "pick_bin"))) is inside


def test_door_predicates_follow_lock_and_angle(detector: Detector) -> None:
    obs = _start(novelty="locked")
    assert detector(obs).holds(Atom("locked", ("door",)))
    obs = _set(_set(obs, "door_locked", [0.0]), "door_angle", [math.pi / 4 - 0.01])
    state = detector(obs)
    assert not state.holds(Atom("locked", ("door",))) and not state.holds(Atom("open", ("door",)))
    assert detector(_set(obs, "door_angle", [math.pi / 4 + 0.01])).holds(Atom("open", ("door",)))
    no_door = detector(_start())
    assert not {a.name for a in no_door.facts} & {"open", "locked"}


def test_dark_hides_every_fact_and_fluent_about_the_can(detector: Detector) -> None:
    state = detector(_start(novelty="lightoff"))
    assert not state.holds(Atom("light_on"))
    assert all("can" not in a.args for a in state.facts)
    assert all("can" not in f.args for f in state.fluents)
    assert Atom("distance", ("gripper", "switch")) in state.fluents


def test_fluents_are_exact_multiples_of_the_grid(detector: Detector) -> None:
    state = detector(_start(2))
    grid = detector.config.grid
    assert grid is not None
    for value in state.fluents.values():
        assert isinstance(value, int | Fraction)
        assert (Fraction(value) / grid).denominator == 1
    g = _start(2)[field_slice("gripper_pos")]
    assert state.value(Atom("height", ("gripper",))) == quantise(float(g[2]), grid)


def test_no_grid_keeps_the_exact_float32_value() -> None:
    obs = _start(3)
    state = Detector(config=DetectorConfig(grid=None))(obs)
    z = obs[field_slice("gripper_pos")][2]
    assert state.value(Atom("height", ("gripper",))) == Fraction(float(z))


def test_fluents_can_be_switched_off() -> None:
    assert Detector(config=DetectorConfig(fluents=False))(_start()).fluents == {}


def test_wrong_observation_length_is_an_error(detector: Detector) -> None:
    with pytest.raises(ValueError, match="length"):
        detector(np.zeros(5, dtype=np.float32))


@given(
    st.floats(-2, 2, allow_nan=False) | st.sampled_from([0.005, 0.015, -0.025, 0.5, 1 / 3]),
    st.sampled_from([Fraction(1, 100), Fraction(1, 7), Fraction(3, 40), Fraction(1, 2)]),
)
def test_property_quantise_rounds_to_the_nearest_cell(value: float, grid: Fraction) -> None:
    q = quantise(value, grid)
    assert q == round(Fraction(value) / grid) * grid  # the plain Fraction definition
    assert (Fraction(q) / grid).denominator == 1
    assert abs(Fraction(q) - Fraction(value)) <= grid / 2
    assert isinstance(q, int) == (Fraction(q).denominator == 1)


def _declared() -> tuple[dict[str, tuple[str, ...]], dict[str, tuple[str, ...]]]:
    domain = pddl.parse_domain(DOMAIN)
    preds = {p.name: tuple(sorted(t)[0] for t in (a.type_tags for a in p.terms))
             for p in domain.predicates}  # fmt: skip
    funcs = {f.name: tuple(sorted(t)[0] for t in (a.type_tags for a in f.terms))
             for f in domain.functions}  # fmt: skip
    return preds, funcs


@pytest.mark.parametrize("novelty", [*ALL_WORLDS, "locked+lightoff"])
def test_every_detected_atom_is_in_the_domain_vocabulary(novelty: str, detector: Detector) -> None:
    preds, funcs = _declared()
    seen: set[str] = set()
    for obs in random_rollout(TabletopEnv(novelty), seed=0, steps=400):
        state = detector(obs)
        for atom in state.facts:
            assert atom.name in preds, atom
            types = tuple(OBJECT_TYPES[o] for o in atom.args)
            assert types == preds[atom.name], atom
            seen.add(atom.name)
        for fluent in state.fluents:
            assert fluent.name in funcs and len(fluent.args) == len(funcs[fluent.name]), fluent
    assert {"gripper_open", "at_gripper"} <= seen
