"""T_k and waypoints: segments, entries, frames; buffers and wrappers that change machines."""

from __future__ import annotations

import numpy as np
import pytest
from gymnasium import spaces

from cdi_plan.model import State, parse_atom
from cdi_rl.cdi.experience import Entry, Experience, Waypoints
from cdi_rl.configs import RewardsConfig
from cdi_rl.envs import Detector, make_world, run_plan
from cdi_rl.envs.perception import Perceive
from cdi_rl.envs.pickplace.detector import DetectorConfig
from cdi_rl.envs.pickplace.operators import TASK_GOAL
from cdi_rl.envs.pickplace.oracles import base_plan, oracle_plan
from cdi_rl.envs.pickplace.world import FRAMES
from cdi_rl.learning.buffer import MachineReplayBuffer
from cdi_rl.learning.rewards import DenseWaypoints, SampleRewards
from cdi_rl.rm.machine import RewardMachine
from cdi_rl.rm.wrapper import MACHINE_STEP, MachineStep, RewardMachineWrapper, machine_step

FACTS = Detector(config=DetectorConfig(fluents=False))


def test_segments_chain_and_costs_add_up() -> None:
    env = Experience(Perceive(make_world("tabletop", "base").unwrapped, FACTS))
    result = run_plan(env, base_plan(), FACTS, goal=TASK_GOAL, seed=3)
    (episode,) = env.pop(close=True)
    assert result.success
    assert episode.steps == result.steps
    assert sum(t.cost for t in episode.transitions) == episode.times[-1]  # type: ignore[misc]
    for a, b in zip(episode.transitions, episode.transitions[1:], strict=False):
        assert a.next_state == b.state  # segments chain
    assert all(t.added or t.deleted for t in episode.transitions)
    assert not any(t.state.fluents for t in episode.transitions)  # facts only
    assert len(env.entries) == len(episode.transitions)


def test_waypoint_of_the_lock_is_where_the_oracle_unlocked() -> None:
    env = Experience(Perceive(make_world("tabletop", "locked").unwrapped, FACTS))
    run_plan(env, oracle_plan("locked"), FACTS, goal=TASK_GOAL, seed=0)
    lock = parse_atom("locked(door)")
    found = Waypoints.of(FRAMES).waypoint(env.entries, frozenset(), frozenset({lock}))
    assert found is not None
    frame, point = found
    obs, _ = env.reset(seed=0)
    zone = obs[33:36]  # lock_zone centre
    assert frame == "gripper"
    assert np.max(np.abs(point - zone)) <= 0.031 + 1e-6  # on the zone's surface
    opened = frozenset({parse_atom("open(door)")}) | {lock}
    assert Waypoints.of(FRAMES).waypoint(env.entries, opened, frozenset()) is None


def test_waypoint_picks_the_tightest_frame() -> None:
    near = parse_atom("near(gripper,can)")
    rng = np.random.default_rng(0)
    entries = []
    for _ in range(5):
        obs = np.zeros(40)
        obs[0:3] = rng.uniform(-0.3, 0.3, 3)  # the can is somewhere else each time
        obs[8:11] = (0.0, 0.0, -0.01)  # but always right under the gripper
        entries.append(Entry(frozenset(), frozenset({near}), obs))
    frame, point = Waypoints.of(FRAMES).waypoint(entries, frozenset({near}), frozenset())  # type: ignore[misc]
    assert frame == "can-gripper"
    np.testing.assert_allclose(point, [0.0, 0.0, -0.01])
    pts, legs, cols = Waypoints.of(FRAMES).for_steps(entries, [(frozenset({near}), frozenset()),
                                                      (frozenset({parse_atom("p")}), frozenset())],
                                            np.zeros(40))  # fmt: skip
    assert cols[0] == (8, 9, 10) and np.isnan(pts[1]).all() and legs[1] == 1.0


def test_dense_fraction_is_constant_without_a_waypoint_and_per_frame() -> None:
    points = np.array([[0.0, 0.0, 0.0], [np.nan] * 3])
    dense = DenseWaypoints(points, np.array([1.0, 1.0]), (0, 1, 2), ((3, 4, 5), (0, 1, 2)))
    obs = np.zeros((2, 6))
    obs[:, 3] = 0.5
    np.testing.assert_allclose(dense.fraction(obs, np.array([0, 1])), [0.5, 1.0])


def chain(*names: str) -> RewardMachine:
    trace = [State(frozenset())]
    for n in names:
        trace.append(State(trace[-1].facts | {parse_atom(n)}))
    return RewardMachine.from_plan(trace, numeric="none", invariant="none")


def test_buffer_relabels_stored_states_with_a_new_machine() -> None:
    slots = 5
    first, second = chain("p"), chain("q", "p")
    cfg = RewardsConfig(combine="extrinsic", curiosity=False, crm=False, shaping="none")
    obs_space = spaces.Box(-1.0, 1.0, (2 + slots,), np.float32)
    buf = MachineReplayBuffer(
        16, obs_space, spaces.Box(-1.0, 1.0, (1,), np.float32), "cpu",
        rewards=SampleRewards(first, cfg, 0.9), feature_dim=2, slots=slots,
    )  # fmt: skip
    q = State(frozenset({parse_atom("q")}))
    info = {MACHINE_STEP: MachineStep(before=0, after=0, mask=0, reward=0.0, accepting=False,
                                      env_reward=0.0, state=q, version=0, relabel=True,
                                      machine=first)}  # fmt: skip
    o = np.zeros((1, 2 + slots), np.float32)
    buf.add(o, o, np.zeros((1, 1)), np.zeros(1), np.zeros(1), [info])
    assert buf._get_samples(np.array([0])).rewards.item() == 0.0  # q means nothing to "p"
    buf.set_rewards(SampleRewards(second, cfg, 0.9))
    # stored under machine 0, replayed from the new machine's live state 0 (the only one that
    # q moves on from): q is the new machine's first checkpoint
    for _ in range(5):
        sample = buf._get_samples(np.array([0]))
        u = int(np.argmax(sample.observations.numpy()[0, 2:]))
        expected = 1.0 if u == 0 else 0.0
        assert sample.rewards.item() == expected
    with pytest.raises(ValueError, match="slots"):
        buf.set_rewards(SampleRewards(chain("a", "b", "c", "d", "e"), cfg, 0.9))


def test_wrapper_keeps_its_observation_space_when_the_machine_changes() -> None:
    env = RewardMachineWrapper(
        make_world("tabletop", "base"), chain("p"), lambda o, i: FACTS(o), slots=6
    )
    space = env.observation_space
    obs, _ = env.reset(seed=0)
    assert obs.shape == (46,) and obs[40] == 1.0
    env.set_machine(chain("q", "p"))
    assert env.observation_space == space
    obs, _ = env.reset(seed=0)
    _, _, _, _, info = env.step(np.zeros(4))
    done = machine_step(info)
    assert done.version == 1 and done.relabel and isinstance(done.state, State)
    with pytest.raises(ValueError, match="slots"):
        env.set_machine(chain("a", "b", "c", "d", "e", "f"))


@pytest.mark.parametrize(
    ("novelty", "marks"),
    [("locked", {"lock"}), ("lightoff", {"switch"}), ("hole", {"hole"}), ("base", set())],
)
def test_landmarks_are_the_perceived_objects(novelty: str, marks: set[str]) -> None:
    from cdi_rl.envs.pickplace.pokes import landmarks

    obs, _ = make_world("tabletop", novelty).reset(seed=0)
    assert set(landmarks(obs)) == marks | {"pick_bin", "drop_bin"}


def test_a_poke_of_the_lock_zone_unlocks_the_door_and_the_same_pokes_everywhere() -> None:
    from cdi_rl.envs import Controllers
    from cdi_rl.envs.pickplace.pokes import pokes

    env = make_world("tabletop", "locked").unwrapped
    failed = run_plan(env, base_plan(), FACTS, goal=TASK_GOAL, seed=0).failed
    assert failed is not None
    obs, _ = env.reset(options={"snapshot": failed.snapshot})
    all_pokes = list(pokes(obs))
    assert len(all_pokes) == 3 * 4  # lock, pick_bin, drop_bin x 2 approaches x toggle or not
    lock = next(p for p in all_pokes if p.landmark == "lock" and not p.toggle)
    policy = lock.policy(Controllers(), 1.0)
    for _ in range(60):
        obs, *_ = env.step(policy(obs))
        if policy.waited >= 0:
            break
    facts = FACTS(obs).facts
    assert parse_atom("locked(door)") not in facts and parse_atom("grasped(can)") in facts


def test_a_tie_between_frames_goes_to_the_one_about_the_checkpoint() -> None:
    at = parse_atom("at(can,drop_bin)")
    obs = np.zeros(40)
    obs[0:3] = (0.3, 0.05, 0.16)  # one poke: the gripper here ...
    obs[4:7] = (0.3, 0.05, 0.04)  # ... the can fell through the hole below it
    entries = [Entry(frozenset(), frozenset({at}), obs)] * 2
    frame, point = Waypoints.of(FRAMES).waypoint(entries, frozenset({at}), frozenset())  # type: ignore[misc]
    assert frame == "can"
    np.testing.assert_allclose(point, [0.3, 0.05, 0.04])
