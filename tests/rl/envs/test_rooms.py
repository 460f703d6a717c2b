"""The rooms world: spaces, determinism, snapshots, detector, plans, novelties, the World seam."""

from __future__ import annotations

import pickle
import re
from collections.abc import Callable, Iterator
from dataclasses import dataclass, replace
from pathlib import Path
from typing import ClassVar

import gymnasium as gym
import numpy as np
import pddl
import pytest

from cdi_plan.domain import Domain, substitute
from cdi_plan.exceptions import InputError
from cdi_plan.learn import LearnerConfig, OperatorLearner
from cdi_plan.model import Atom, State, Transition, parse_atom
from cdi_plan.problem import Problem
from cdi_rl.envs import make_world, world_names
from cdi_rl.envs.executors import Executor, SnapshotEnv, run_plan
from cdi_rl.envs.rooms import (
    BASE_PLAN,
    GOAL,
    NOVELTIES,
    OBJECT_TYPES,
    OBS_DIM,
    ROOMS_GYM_ID,
    RoomsConfig,
    RoomsEnv,
    RoomsLayout,
    RoomsNovelty,
    RoomsSnapshot,
    RoomsWorld,
    field_slice,
    ground_operator,
    make_rooms,
    oracles,
    register_oracle,
)
from cdi_rl.envs.rooms.observation import DYNAMIC_DIM, FIELDS
from cdi_rl.envs.world import Frame, World

REPO = Path(__file__).resolve().parents[3]
EPISODES = 50
NOVELTIES_ = ("locked", "keyed", "dark")
COMPOSED = ("locked+dark", "keyed+locked", "keyed+locked+dark")
FAILS_AT = {  # novelty -> the base plan's step that fails, and how (docs/worlds.md, same table)
    "locked": ("(move robot mid east d2)", "timeout"),
    "keyed": ("(move robot west mid d1)", "timeout"),
    "dark": ("(reach robot parcel mid)", "not_applicable"),
}
R = 0.06  # the robot's radius
WALL = 0.02  # half the thickness of a wall


def _act(vx: float, vy: float, hand: float) -> np.ndarray:
    return np.array([vx, vy, hand], dtype=np.float32)


def _random_obs(env: RoomsEnv, seed: int, steps: int) -> Iterator[np.ndarray]:
    rng = np.random.default_rng(seed)
    obs, _ = env.reset(seed=seed)
    yield obs
    for _ in range(steps):
        obs, _, terminated, _, _ = env.step(rng.uniform(-1, 1, 3).astype(np.float32))
        yield obs
        if terminated:
            obs, _ = env.reset()


def _failure(world: RoomsWorld, seed: int) -> tuple[RoomsEnv, np.ndarray]:
    """Return an env reset into the failure state of the base plan, and its observation."""
    env = world.make_env()
    failed = run_plan(env, world.base_plan(), world.detector(), goal=GOAL, seed=seed).failed
    assert failed is not None
    obs, _ = env.reset(options={"snapshot": failed.snapshot})
    return env, obs


# ---------------------------------------------------------------------------------- the env
def test_spaces_and_observation_layout() -> None:
    env = RoomsEnv()
    assert env.action_space == gym.spaces.Box(-1.0, 1.0, (3,), np.float32)
    assert env.observation_space.shape == (OBS_DIM,) and env.observation_space.dtype == np.float32
    assert sum(width for _, width, _ in FIELDS) == OBS_DIM == 33 and DYNAMIC_DIM == 22
    for novelty in ("base", "keyed+locked+dark"):
        env = RoomsEnv(novelty)
        for obs in _random_obs(env, 0, 300):
            assert env.observation_space.contains(obs)


def test_docs_observation_table_matches_the_code() -> None:
    text = (REPO / "docs" / "worlds.md").read_text(encoding="utf-8")
    rows = re.findall(r"^\| `(\w+)` \| (\d+)(?:\u2013(\d+))? \| (.+) \|$", text, re.MULTILINE)
    documented = [(name, int(lo), int(hi or lo), doc) for name, lo, hi, doc in rows]
    expected = [(n, field_slice(n).start, field_slice(n).stop - 1, d) for n, _, d in FIELDS]
    assert documented == expected


def test_same_seed_same_episode_other_seed_other_episode() -> None:
    runs = [list(_random_obs(RoomsEnv("keyed+locked+dark"), s, 200)) for s in (3, 3, 4)]
    assert all(np.array_equal(a, b) for a, b in zip(runs[0], runs[1], strict=True))
    assert not np.array_equal(runs[0][0], runs[2][0])
    starts = {tuple(RoomsEnv().reset(seed=s)[0][:2]) for s in range(20)}
    assert len(starts) == 20


def test_snapshot_restores_the_episode_exactly() -> None:
    env = RoomsEnv("keyed+locked+dark")
    rng = np.random.default_rng(1)
    env.reset(seed=1)
    for _ in range(40):
        env.step(rng.uniform(-1, 1, 3).astype(np.float32))
    snap = pickle.loads(pickle.dumps(env.snapshot()))
    actions = rng.uniform(-1, 1, (60, 3)).astype(np.float32)
    first = [env.step(a)[0] for a in actions]
    env.reset(seed=99)
    _, info = env.reset(options={"snapshot": snap})
    assert env.snapshot() == snap and info == {"success": False}
    assert all(np.array_equal(a, env.step(b)[0]) for a, b in zip(first, actions, strict=True))
    with pytest.raises(InputError, match="unknown reset option"):
        env.reset(options={"snap": snap})
    with pytest.raises(InputError, match="RoomsSnapshot"):
        env.reset(options={"snapshot": 3})


def test_bad_actions_and_options_are_input_errors() -> None:
    env = RoomsEnv()
    env.reset(seed=0)
    with pytest.raises(InputError, match="3 numbers"):
        env.step(np.zeros(4, dtype=np.float32))
    with pytest.raises(InputError, match="NaN"):
        env.step(_act(np.nan, 0, 0))
    with pytest.raises(InputError, match="render_mode"):
        RoomsEnv(render_mode="human")
    with pytest.raises(InputError, match=r"unknown rooms novelty 'lockd'; valid names: base, dark"):
        RoomsEnv("lockd")
    with pytest.raises(InputError, match="twice"):
        RoomsEnv("dark+dark")


def test_walls_hold_and_unlocked_doors_open_when_pushed() -> None:
    env = RoomsEnv()
    obs, _ = env.reset(seed=0)
    d1y = float(obs[field_slice("d1_pos")][1])
    off = 0.15 if d1y > 0.5 else 0.85  # well off the doorway
    closed_at: list[float] = []
    _drive(env, [(0.8, off, -1.0), *[_act(1, 0, -1)] * 20], lambda o: closed_at.append(o[0]))
    assert max(closed_at) <= 1 - WALL - R + 1e-9
    assert env.snapshot().opened == (False, False)
    _drive(env, [(0.8, d1y, -1.0), *[_act(1, 0, -1)] * 8])
    assert env.snapshot().opened == (True, False) and env.robot_position[0] > 1 + WALL + R


def test_rendering_is_an_rgb_array() -> None:
    env = RoomsEnv("keyed+locked+dark", render_mode="rgb_array")
    env.reset(seed=0)
    img = env.render()
    assert img is not None and img.shape == (200, 600, 3) and img.dtype == np.uint8
    assert RoomsEnv().render() is None


# ---------------------------------------------------------------------------------- detector
def test_detector_at_seed_0_is_the_stated_task() -> None:
    world = RoomsWorld()
    obs, _ = world.make_env().reset(seed=0)
    state = world.detector(fluents=True)(obs)
    assert state == world.task.init
    assert world.detector()(obs) == State(world.task.init.facts)


def test_detector_facts_follow_the_world() -> None:
    world = RoomsWorld("keyed+locked+dark")
    env = world.make_env()
    det = world.detector()
    state = det(env.reset(seed=2)[0])
    assert {parse_atom(a) for a in ("locked(d1)", "locked(d2)", "at(key,west)", "in(robot,west)",
                                    "light_on(west)", "light_on(east)")} <= state.facts  # fmt: skip
    assert not any(a.args[:1] == ("parcel",) for a in state.facts)  # in the dark
    obs = env.reset(seed=2)[0]
    assert not np.any(obs[field_slice("parcel_pos")]) and not np.any(obs[field_slice("parcel_rel")])
    result = run_plan(
        env, world.oracle_plan()[:3], det, goal=GOAL, seed=2
    )  # reach, pick the key; move
    end = result.results[-1].end
    assert {parse_atom(a) for a in ("holding(robot,key)", "in(robot,mid)", "open(d1)")} <= end.facts
    assert not {parse_atom("locked(d1)"), parse_atom("hand_open(robot)")} & end.facts
    with pytest.raises(ValueError, match="length 33"):
        det(np.zeros(5))


def test_near_holds_exactly_where_closing_the_hand_grasps() -> None:
    world = RoomsWorld()
    env = world.make_env()
    run_plan(env, world.base_plan()[:2], world.detector(), goal=GOAL, seed=6)  # onto the parcel
    snap = env.snapshot()
    px, py = env.item_position("parcel") or (0.0, 0.0)
    outcomes = set()
    for dx in np.linspace(-0.07, 0.07, 15):
        for dy in np.linspace(-0.07, 0.07, 15):
            env.restore(snap)
            obs = _drive(env, [(px + dx, py + dy, -1.0)])
            near = Atom("near", ("robot", "parcel")) in world.detector()(obs).facts
            grasped = env.step(_act(0, 0, 1))[0][field_slice("parcel_held")][0] == 1
            assert grasped or not near
            outcomes.add((near, grasped))
    assert {(True, True), (False, False)} <= outcomes


# ---------------------------------------------------------------------------------- PDDL, plans
def test_domain_and_problem_parse_and_the_base_plan_is_valid_in_them() -> None:
    assert pddl.parse_domain(REPO / "domains" / "delivery.pddl").name == "delivery"
    assert pddl.parse_problem(REPO / "problems" / "delivery.pddl").domain_name == "delivery"
    world = RoomsWorld()
    domain, task = world.known_domain, world.task
    assert {op.name for op in domain.operators} == {"reach", "pick", "move", "drop"}
    state = task.init
    for action in BASE_PLAN:
        op = ground_operator(domain, action)
        assert op.applicable(state), action
        state = op.apply(state)
    assert task.goal.satisfied(state)


def test_executors_test_their_operator_from_the_domain() -> None:
    world = RoomsWorld()
    for key, ex in world.executors().items():
        assert ex.action is not None and key == str(ex.action) == ex.name
        op = ground_operator(world.known_domain, ex.action)
        assert ex.initiation == op.precondition and ex.termination == op.effect
    assert world.executor(parse_atom("(move robot mid east d2)")).name == "(move robot mid east d2)"
    with pytest.raises(InputError, match="no scripted executor"):
        world.executor(parse_atom("(move robot west east d1)"))


def test_base_plan_succeeds_in_the_base_world() -> None:
    world = RoomsWorld()
    env = make_rooms()
    for seed in range(EPISODES):
        result = run_plan(env, world.base_plan(), world.detector(), goal=GOAL, seed=seed)
        assert world.solved(result), (seed, result.failed)
        assert result.steps <= 200 and result.results[-1].terminated


@pytest.mark.parametrize("novelty", NOVELTIES_)
def test_novelty_breaks_its_step_and_only_that_one(novelty: str) -> None:
    step, status = FAILS_AT[novelty]
    assert (NOVELTIES[novelty].breaks, NOVELTIES[novelty].status) == (step, status)
    world = RoomsWorld(novelty)
    env = world.make_env()
    names = [str(a) for a in BASE_PLAN]
    for seed in range(EPISODES):
        result = run_plan(env, world.base_plan(), world.detector(), goal=GOAL, seed=seed)
        assert result.failed is not None and not world.solved(result)
        assert (result.failed.name, result.failed.status) == (step, status)
        assert [r.name for r in result.results] == names[: names.index(step) + 1]


@pytest.mark.parametrize("novelty", [*NOVELTIES_, *COMPOSED])
def test_oracle_solves_the_novelty_within_the_horizon(novelty: str) -> None:
    world = RoomsWorld(novelty)
    env = make_rooms(novelty)
    wins = 0
    for seed in range(EPISODES):
        result = run_plan(env, world.oracle_plan(), world.detector(), goal=GOAL, seed=seed)
        wins += world.solved(result) and result.steps <= 200
    assert wins >= 0.95 * EPISODES


@pytest.mark.parametrize("novelty", NOVELTIES_)
def test_oracle_finishes_from_the_failure_state(novelty: str) -> None:
    """Every oracle puts its trick right where the base plan fails: from ``s_f`` (the world's
    snapshot when the failed step started) the rest of the oracle reaches the goal."""
    world = RoomsWorld(novelty)
    for seed in range(5):
        env, obs = _failure(world, seed)
        start = [str(a) for a in BASE_PLAN].index(FAILS_AT[novelty][0])
        result = run_plan(env, world.oracle_plan()[start:], world.detector(), goal=GOAL, obs=obs)
        assert world.solved(result), (seed, result.failed)


def test_operators_learned_from_the_oracles_runs_have_the_domains_effects() -> None:
    learner = OperatorLearner(LearnerConfig(negative_preconditions=True))
    learner.declare_objects(OBJECT_TYPES)
    for novelty in ("base", "keyed"):
        world = RoomsWorld(novelty)
        plan = world.oracle_plan() if novelty == "keyed" else world.base_plan()
        for seed in range(10):
            for r in run_plan(
                world.make_env(), plan, world.detector(), goal=GOAL, seed=seed
            ).results:
                action = world.executors()[r.name].action
                learner.add(Transition(r.start, r.end, action, r.steps, f"{novelty}{seed}"))
    learned = {op.name: op for op in learner.domain().operators}
    assert set(learned) == {"reach", "pick", "move", "drop"}
    for op in RoomsWorld().known_domain.operators:  # same effects, up to renaming
        names = dict(zip(op.variables, learned[op.name].variables, strict=True))
        assert {substitute(a, names) for a in op.add} <= learned[op.name].add
        assert {substitute(a, names) for a in op.delete} <= learned[op.name].delete
    door = learned["move"].variables[3]
    assert Atom("locked", (door,)) in learned["move"].delete  # the key's trick, as seen


def test_docs_example_runs() -> None:
    text = (REPO / "docs" / "worlds.md").read_text(encoding="utf-8")
    section = text[text.index("# The rooms world") :]
    code = section[section.index("```python") + len("```python") : section.index("```\n\n")]
    exec(compile(code, "worlds.md", "exec"), {})


def test_keyed_oracle_uses_only_known_operators_and_is_valid_symbolically() -> None:
    world = RoomsWorld("keyed")
    state = world.detector()(world.make_env().reset(seed=0)[0])
    for ex in world.oracle_plan():
        assert ex.action is not None
        op = ground_operator(world.known_domain, ex.action)
        assert op.applicable(state), ex.name
        state = op.apply(state)
    assert world.task.goal.satisfied(state)


# ---------------------------------------------------------------------------------- no bypass
Move = np.ndarray | tuple[float, float, float]
"""An action, or ``(x, y, hand)``: drive straight there first (at most 60 steps)."""


def _pushes(door_x: float, door_y: float, side: float, hand: float) -> Iterator[list[Move]]:
    """Yield scripted attempts at a door from the ``side`` of it (-1: west of it)."""
    for dy in np.linspace(-0.3, 0.3, 11):
        for vy in (-1.0, -0.5, 0.0, 0.5, 1.0):
            yield [(door_x + side * 0.15, door_y + dy, hand), *[_act(-side, vy, hand)] * 30]
    for y0, vy in ((R, 1.0), (1 - R, -1.0)):  # crawl along the wall, pressed against it
        yield [(door_x + side * (WALL + R + 0.01), y0, hand), *[_act(-side, vy, hand)] * 40]


def _drive(
    env: RoomsEnv, attempt: list[Move], watch: Callable[[np.ndarray], None] = lambda o: None
) -> np.ndarray:
    """Play ``attempt``, calling ``watch`` on every observation; return the last one."""
    obs = env.restore(env.snapshot())
    for move in attempt:
        if isinstance(move, tuple):
            x, y, hand = move
            for _ in range(60):
                rx, ry = env.robot_position
                if (rx, ry) == (x, y):
                    break
                step = env.config.max_step
                vx, vy = min(max((x - rx) / step, -1), 1), min(max((y - ry) / step, -1), 1)
                obs = env.step(_act(vx, vy, hand))[0]
                watch(obs)
        else:
            obs = env.step(move)[0]
            watch(obs)
    return obs


@pytest.mark.parametrize(
    ("novelty", "door", "side"), [("locked", "d2", -1.0), ("keyed", "d1", -1.0)]
)
def test_a_locked_door_cannot_be_bypassed(novelty: str, door: str, side: float) -> None:
    """Pushing a locked door anywhere, at any angle, along the walls, hand open or closed,
    never gets the robot into its doorway while the door is locked."""
    world = RoomsWorld(novelty)
    env, obs = _failure(world, 3)
    snap = env.snapshot()
    wall_x, door_y = (float(v) for v in obs[field_slice(f"{door}_pos")])
    locked = field_slice(f"{door}_locked").start

    def watch(o: np.ndarray) -> None:
        if o[locked] > 0.5:
            assert side * (o[0] - wall_x) >= WALL + R - 1e-6, "the robot is in the doorway"

    tried = 0
    for hand in (-1.0, 1.0):
        for attempt in _pushes(wall_x, door_y, side, hand):
            env.restore(snap)
            _drive(env, attempt, watch)
            tried += 1
    for seed in range(2):  # and random walks from s_f (a walk that unlocks it may pass)
        env.restore(snap)
        rng = np.random.default_rng(seed)
        for _ in range(1000):
            watch(env.step(rng.uniform(-1, 1, 3).astype(np.float32))[0])
    assert tried == 2 * (11 * 5 + 2)


def test_the_parcel_cannot_be_grasped_in_the_dark() -> None:
    """Closing the hand over every point of mid, and over the parcel's true position, grasps
    nothing while mid is dark (the switch taken away, so that the sweep cannot touch it)."""
    world = RoomsWorld("dark")
    env, _ = _failure(world, 4)
    snap = env.snapshot()
    env.restore(replace(snap, layout=replace(snap.layout, pads=())))
    truth = env.item_position("parcel")
    assert truth is not None
    points = [(x, y) for x in np.arange(1.1, 1.92, 0.04) for y in np.arange(R, 1 - R, 0.04)]
    held = field_slice("parcel_held").start
    for x, y in [truth, *points]:
        _drive(env, [(x, y, -1.0), _act(0, 0, 1), _act(0, 0, -1), _act(0, 0, 1)])
        o = env.step(_act(0, 0, 1))[0]
        assert o[field_slice("light")][1] == 0 and o[held] == 0 and env.held is None


@dataclass(frozen=True, slots=True)
class _Sealed(RoomsNovelty):
    """A user's novelty: door d2 locked for good (nothing unlocks it)."""

    name: ClassVar[str] = "sealed"
    breaks: ClassVar[str] = "(move robot mid east d2)"
    status: ClassVar[str] = "timeout"
    trick: ClassVar[tuple[str, ...]] = ()
    summary: ClassVar[str] = "d2 is locked and nothing unlocks it"

    def apply(self, layout: RoomsLayout, cfg: RoomsConfig, rng: np.random.Generator) -> RoomsLayout:
        return layout.with_door(replace(layout.door("d2"), locked=True))


def test_a_users_novelty_and_oracle_register_by_name(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(NOVELTIES, "_by_name", dict(NOVELTIES._by_name))
    monkeypatch.setattr(oracles, "_ORACLES", dict(oracles._ORACLES))
    NOVELTIES.register(_Sealed())
    world = RoomsWorld("sealed+dark")
    result = run_plan(
        world.make_env("sealed"), world.base_plan(), world.detector(), goal=GOAL, seed=0
    )
    assert result.failed is not None and result.failed.name == "(move robot mid east d2)"
    with pytest.raises(InputError, match="no rooms oracle for novelty 'sealed'"):
        world.oracle_plan()
    register_oracle("sealed", lambda plan, ex, c: plan)
    assert len(world.oracle_plan()) == 6  # the base plan and the light switch
    with pytest.raises(InputError, match="already registered"):
        register_oracle("sealed", lambda plan, ex, c: plan)
    with pytest.raises(InputError, match="already registered"):
        NOVELTIES.register(_Sealed())
    with pytest.raises(InputError, match="cannot register"):
        NOVELTIES.register(type("Base", (_Sealed,), {"name": "base"})())


# ---------------------------------------------------------------------------------- the seam
def test_rooms_world_implements_the_world_protocol() -> None:
    world = RoomsWorld("locked")
    assert isinstance(world, World) and world.name == "rooms" and world.novelty == "locked"
    env = world.make_env()
    assert isinstance(env, SnapshotEnv) and env.novelty_name == "locked"
    assert world.make_env("base").novelty_name == "base"
    assert isinstance(world.known_domain, Domain) and isinstance(world.task, Problem)
    assert world.task.goal.positive == {Atom("at", ("parcel", "east"))}
    frames = world.frames
    assert all(isinstance(f, Frame) for f in frames) and len({len(f.columns) for f in frames}) == 1
    assert all(0 <= c < DYNAMIC_DIM for f in frames for c in f.columns)
    assert all(o in OBJECT_TYPES for f in frames for o in f.objects)
    assert set(OBJECT_TYPES.values()) <= {t for t, _ in world.known_domain.types}
    assert all(isinstance(ex, Executor) for ex in world.executors().values())


@pytest.mark.parametrize("novelty", ["base", "keyed+locked+dark"])
def test_object_types_cover_every_object_the_detector_reports(novelty: str) -> None:
    world = RoomsWorld(novelty)
    det = world.detector(fluents=True)
    env = world.make_env()
    seen: set[str] = set()
    for obs in _random_obs(env, 0, 500):
        seen |= det(obs).objects()
    plan = world.oracle_plan() if novelty != "base" else world.base_plan()
    result = run_plan(env, plan, det, goal=GOAL, seed=1)
    for r in result.results:
        seen |= r.end.objects()
    assert seen <= set(OBJECT_TYPES)


@pytest.mark.parametrize(("novelty", "trick"), [("locked", "not locked(d2)"),
                                               ("dark", "light_on(mid)"),
                                               ("keyed", "holding(robot,key)")])  # fmt: skip
def test_a_landmark_poke_from_the_failure_state_finds_the_trick(novelty: str, trick: str) -> None:
    world = RoomsWorld(novelty)
    env, obs = _failure(world, 5)
    snap, det = env.snapshot(), world.detector()
    positive = not trick.startswith("not ")
    atom = parse_atom(trick.removeprefix("not "))
    found = []
    pokes = world.pokes(obs)
    assert pokes and all(callable(p) and isinstance(p.done, bool) for p in pokes)  # Poke's shape
    for poke in pokes:
        o = env.restore(snap)
        steps = 0
        while not poke.done:
            o = env.step(poke(o))[0]
            steps += 1
        assert steps <= poke.budget  # type: ignore[attr-defined]
        if (atom in det(o).facts) == positive:
            found.append(poke)
    assert found and len(found) < len(pokes)


def test_registered_as_a_world_and_a_gymnasium_id() -> None:
    assert "rooms" in world_names()
    env = make_world("rooms", "locked")
    assert isinstance(env.unwrapped, RoomsEnv) and env.unwrapped.novelty_name == "locked"
    env.reset(seed=0)
    ends = [env.step(_act(0, 0, 0))[3] for _ in range(200)]
    assert ends == [False] * 199 + [True]  # truncated at the horizon, never terminated
    env = gym.make(ROOMS_GYM_ID, novelty="dark")
    assert isinstance(env.unwrapped, RoomsEnv) and env.unwrapped.novelty_name == "dark"
    assert env.spec is not None and env.spec.max_episode_steps == 200
    with pytest.raises(InputError, match="max_episode_steps"):
        make_rooms(max_episode_steps=0)
    assert NOVELTIES.names() == ("base", "dark", "keyed", "locked")
    assert isinstance(RoomsWorld().make_env().snapshot(), RoomsSnapshot)
