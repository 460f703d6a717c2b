"""The sample-time reward buffer: reward arithmetic against hand calculations, CRM, dones."""

from __future__ import annotations

import copy
from collections.abc import Callable
from dataclasses import replace
from typing import Any

import numpy as np
import pytest
import torch
from gymnasium import spaces

from cdi_plan.model import Atom, State
from cdi_rl.configs import ICMConfig, RewardsConfig
from cdi_rl.learning.buffer import MachineReplayBuffer, PendingStep
from cdi_rl.learning.icm import Curiosity
from cdi_rl.learning.rewards import DenseWaypoints, SampleRewards
from cdi_rl.rm.machine import RewardConfig, RewardMachine
from cdi_rl.rm.wrapper import MACHINE_STEP, MachineStep

torch.set_num_threads(1)  # small nets: one thread is faster, and fair to the load

P, Q, R = Atom("p", ()), Atom("q", ()), Atom("r", ())
F = 3  # env features: a 3-D "gripper position"
GAMMA = 0.9
EXTRINSIC = RewardsConfig(
    combine="extrinsic", curiosity=False, crm=False, shaping="none", shaping_gamma=0.0
)  # shaping_gamma 0: SAC's gamma, GAMMA below


def machine() -> RewardMachine:
    """Checkpoints p then q, invariant r: states 0 (need p), 1 (need q), 2 accept, 3 dead."""
    trace = [State(frozenset({R})), State(frozenset({R, P})), State(frozenset({R, P, Q}))]
    return RewardMachine.from_plan(trace, config=RewardConfig(checkpoint=1.0, goal=1.0))


RM = machine()
ACCEPT = next(iter(RM.accepting))
DEAD = next(iter(RM.dead))


def bits(*facts: Atom) -> np.ndarray:
    return RM.labels.bits(State(frozenset(facts)))


def make_buffer(
    config: RewardsConfig,
    curiosity: Curiosity | None = None,
    waypoints: DenseWaypoints | None = None,
) -> MachineReplayBuffer:
    n = F + RM.n_states
    obs_space = spaces.Box(-10.0, 10.0, (n,), np.float32)
    act_space = spaces.Box(-1.0, 1.0, (2,), np.float32)
    spec = SampleRewards(RM, config, GAMMA, waypoints)
    return MachineReplayBuffer(
        64, obs_space, act_space, "cpu", rewards=spec, curiosity=curiosity, feature_dim=F
    )


def step(u: int, u2: int, mask: int) -> MachineStep:
    """The wrapper's record of one step of RM (never relabelled)."""
    return MachineStep(
        before=u, after=u2, mask=mask, reward=0.0, accepting=u2 in RM.accepting,
        env_reward=0.0, state=State(), version=0, relabel=False, machine=RM,
    )  # fmt: skip


def put(
    buf: MachineReplayBuffer,
    u: int,
    label: np.ndarray,
    pos: tuple[float, float, float] = (0.0, 0.0, 0.0),
    next_pos: tuple[float, float, float] = (0.0, 0.0, 0.0),
    *,
    truncated: bool = False,
    env_terminated: bool = False,
    action: tuple[float, float] = (0.5, -0.5),
) -> None:
    mask = int(RM.masks(label[None, :])[0])
    u2, _ = RM.step_mask(u, mask)
    obs = np.concatenate([pos, RM.one_hot(u)]).astype(np.float32)[None, :]
    nxt = np.concatenate([next_pos, RM.one_hot(u2)]).astype(np.float32)[None, :]
    done = truncated or env_terminated or u2 in RM.terminal
    info = {
        MACHINE_STEP: step(u, u2, mask),
        "env_terminated": env_terminated,
        "TimeLimit.truncated": truncated and not (env_terminated or u2 in RM.terminal),
    }
    buf.add(obs, nxt, np.array([action]), np.array([123.0]), np.array([done]), [info])


def sample_all(buf: MachineReplayBuffer) -> tuple[np.ndarray, ...]:
    out = buf._get_samples(np.arange(buf.pos))
    return tuple(t.numpy() for t in (out.observations, out.next_observations, out.rewards,
                                     out.dones))  # fmt: skip


def test_machine_structure_used_below() -> None:
    assert RM.n_states == 4 and RM.initial == 0
    assert RM.step(0, State(frozenset({R, P}))) == (1, 1.0)
    assert RM.step(1, State(frozenset({R, Q}))) == (ACCEPT, 2.0)
    assert RM.step(0, State(frozenset({P})))[0] == DEAD


def test_extrinsic_rewards_are_the_machine_rewards_not_the_stored_ones() -> None:
    buf = make_buffer(EXTRINSIC)
    put(buf, 0, bits(R))  # no progress
    put(buf, 0, bits(R, P))  # checkpoint 1
    put(buf, 1, bits(R, P, Q))  # goal: 1 + 1
    put(buf, 1, bits(P))  # invariant broken: dead
    _, _, rew, done = sample_all(buf)
    np.testing.assert_allclose(rew[:, 0], [0.0, 1.0, 2.0, 0.0])
    np.testing.assert_array_equal(done[:, 0], [0, 0, 1, 1])


def test_paper_combination_pays_machine_on_progress_and_curiosity_elsewhere() -> None:
    torch.manual_seed(0)
    icm = ICMConfig(feature_dim=4, encoder_hidden=(8,), model_hidden=(8,), normalise=False, clip=0)
    cur = Curiosity(F, 2, icm)
    twin = copy.deepcopy(cur)
    cfg = replace(EXTRINSIC, combine="paper", curiosity=True, intrinsic_weight=0.5)
    buf = make_buffer(cfg, cur)
    put(buf, 0, bits(R), (0.1, 0.2, 0.3), (0.2, 0.2, 0.3))
    put(buf, 0, bits(R, P), (0.2, 0.2, 0.3), (0.3, 0.1, 0.3))
    obs, nxt, rew, _ = sample_all(buf)
    bonus = twin.raw_bonus(
        torch.as_tensor(obs[:, :F]), torch.tensor([[0.5, -0.5]] * 2), torch.as_tensor(nxt[:, :F])
    ).numpy()
    assert rew[0, 0] == pytest.approx(0.5 * bonus[0], rel=1e-5)  # no progress: w * R_int
    assert rew[1, 0] == pytest.approx(1.0)  # progress: R_m only
    assert cur.updates == 1  # the ICM learned on the batch


@pytest.mark.parametrize(
    ("combine", "expected"),
    [("sum", lambda m, b: m + 0.5 * b), ("intrinsic", lambda m, b: 0.5 * b)],
)
def test_other_combinations(combine: Any, expected: Callable[..., np.ndarray]) -> None:
    torch.manual_seed(1)
    icm = ICMConfig(feature_dim=4, encoder_hidden=(8,), model_hidden=(8,), normalise=False, clip=0)
    cur = Curiosity(F, 2, icm)
    twin = copy.deepcopy(cur)
    buf = make_buffer(
        replace(EXTRINSIC, combine=combine, curiosity=True, intrinsic_weight=0.5), cur
    )
    put(buf, 0, bits(R), (0.1, 0.0, 0.0), (0.0, 0.3, 0.0))
    put(buf, 0, bits(R, P), (0.0, 0.3, 0.0), (0.4, 0.3, 0.1))
    obs, nxt, rew, _ = sample_all(buf)
    b = twin.raw_bonus(
        torch.as_tensor(obs[:, :F]), torch.tensor([[0.5, -0.5]] * 2), torch.as_tensor(nxt[:, :F])
    ).numpy()
    np.testing.assert_allclose(rew[:, 0], expected(np.array([0.0, 1.0]), b), rtol=1e-5)


def test_machine_shaping_by_hand() -> None:
    # Phi(u) = -0.5 d(u): d = 2, 1, 0 (accept); dead: -0.5 (2 + 2) = -2
    buf = make_buffer(replace(EXTRINSIC, shaping="machine", shaping_scale=0.5))
    put(buf, 0, bits(R))  # 0 -> 0: 0.9(-1) - (-1) = 0.1
    put(buf, 0, bits(R, P))  # 0 -> 1: 1 + 0.9(-0.5) - (-1) = 1.55
    put(buf, 1, bits(R, Q))  # 1 -> accept: 2 + 0 - (-0.5) = 2.5
    put(buf, 1, bits(Q))  # 1 -> dead: 0 + 0.9(-2) - (-0.5) = -1.3
    _, _, rew, _ = sample_all(buf)
    np.testing.assert_allclose(rew[:, 0], [0.1, 1.55, 2.5, -1.3], rtol=1e-6)


def test_dense_shaping_by_hand() -> None:
    # waypoints: checkpoint 0 at (1,0,0) with leg 1, checkpoint 1 at (1,2,0) with leg 2
    wp = DenseWaypoints(np.array([[1.0, 0, 0], [1.0, 2, 0]]), np.array([1.0, 2.0]))
    buf = make_buffer(replace(EXTRINSIC, shaping="dense", shaping_scale=1.0), waypoints=wp)
    # u=0: Phi = -(d(0) - 1 + dist/leg) = -(1 + dist)
    put(buf, 0, bits(R), (0.0, 0, 0), (0.5, 0, 0))  # 0.9(-(1.5)) + 2 = 0.65
    # u=0 -> 1 at (1,0,0): Phi' = -(0 + 2/2) = -1; Phi = -(1 + 0.5) -> 1 + 0.9(-1) + 1.5 = 1.6
    put(buf, 0, bits(R, P), (0.5, 0, 0), (1.0, 0, 0))
    # u=1 -> accept: 2 + 0 - (-(0 + 1/2)) = 2.5 from (1,1,0)
    put(buf, 1, bits(R, P, Q), (1.0, 1, 0), (1.0, 2, 0))
    # far away: the fraction is clipped at 2: Phi = -(1 + 2) = -3 both sides: 0.9(-3) + 3 = 0.3
    put(buf, 0, bits(R), (9.0, 9, 9), (9.0, 9, 8))
    _, _, rew, _ = sample_all(buf)
    np.testing.assert_allclose(rew[:, 0], [0.65, 1.6, 2.5, 0.3], rtol=1e-5)


def test_dense_shaping_needs_waypoints() -> None:
    with pytest.raises(ValueError, match="waypoints"):
        SampleRewards(RM, replace(EXTRINSIC, shaping="dense"), GAMMA)


def test_crm_replays_from_live_states_and_rewrites_the_one_hot() -> None:
    np.random.seed(0)
    buf = make_buffer(replace(EXTRINSIC, crm=True))
    labels = [bits(R), bits(R, P), bits(R, P, Q), bits(P), bits(R, Q)]
    for label in labels * 6:
        put(buf, 0, label)
    obs, nxt, rew, done = sample_all(buf)
    u = obs[:, F:].argmax(axis=1)
    u2 = nxt[:, F:].argmax(axis=1)
    assert set(u) == {0, 1}  # the live states, both drawn
    np.testing.assert_array_equal(obs[:, F:].sum(axis=1), 1.0)
    masks = buf.label_masks[: buf.pos, 0]
    for i in range(buf.pos):
        want_u2, want_r = RM.step_mask(int(u[i]), int(masks[i]))
        assert (u2[i], rew[i, 0]) == (want_u2, pytest.approx(want_r))
        assert done[i, 0] == float(want_u2 in RM.terminal)


def test_time_limit_truncation_bootstraps_unless_the_machine_ends() -> None:
    buf = make_buffer(EXTRINSIC)
    put(buf, 0, bits(R), truncated=True)  # cut by the time limit: not terminal
    put(buf, 1, bits(R, Q), truncated=True)  # the machine accepts on the last step: terminal
    put(buf, 0, bits(R), env_terminated=True)  # the world itself ended
    assert list(buf.timeouts[:3, 0]) == [1.0, 0.0, 0.0]
    _, _, _, done = sample_all(buf)
    np.testing.assert_array_equal(done[:, 0], [0.0, 1.0, 1.0])


def test_crm_makes_a_truncated_transition_terminal_when_relabelled_into_acceptance() -> None:
    np.random.seed(3)
    buf = make_buffer(replace(EXTRINSIC, crm=True))
    for _ in range(40):
        put(buf, 0, bits(R, Q), truncated=True)  # from 0: no progress; from 1: accept
    obs, _, rew, done = sample_all(buf)
    from_one = obs[:, F + 1] == 1.0
    assert from_one.any() and (~from_one).any()
    np.testing.assert_array_equal(done[from_one, 0], 1.0)
    np.testing.assert_array_equal(done[~from_one, 0], 0.0)
    np.testing.assert_allclose(rew[from_one, 0], 2.0)


def test_env_termination_falls_back_to_done_without_the_info_key() -> None:
    buf = make_buffer(EXTRINSIC)
    obs = np.concatenate([[0, 0, 0], RM.one_hot(0)]).astype(np.float32)[None, :]
    info = {MACHINE_STEP: step(0, 0, int(RM.masks(bits(R)[None, :])[0]))}
    buf.add(obs, obs, np.zeros((1, 2)), np.zeros(1), np.array([True]), [info])
    assert buf.env_terminated[0, 0]


def test_buffer_rejects_mismatched_spaces_and_missing_curiosity() -> None:
    spec = SampleRewards(RM, EXTRINSIC, GAMMA)
    box = spaces.Box(-1.0, 1.0, (2,), np.float32)
    with pytest.raises(ValueError, match="one-hot"):
        MachineReplayBuffer(8, spaces.Box(-1.0, 1.0, (5,)), box, rewards=spec, feature_dim=F)
    paper = SampleRewards(RM, replace(EXTRINSIC, combine="paper", curiosity=True), GAMMA)
    obs = spaces.Box(-1.0, 1.0, (F + RM.n_states,))
    with pytest.raises(ValueError, match="Curiosity"):
        MachineReplayBuffer(8, obs, box, rewards=paper, feature_dim=F)


def test_infos_without_machine_labels_are_rejected() -> None:
    buf = make_buffer(EXTRINSIC)
    obs = np.zeros((1, F + RM.n_states), np.float32)
    with pytest.raises(KeyError, match="RewardMachineWrapper"):
        buf.add(obs, obs, np.zeros((1, 2)), np.zeros(1), np.array([False]), [{}])


def test_sac_trains_with_the_buffer_on_the_locked_task() -> None:
    from cdi_rl.configs import config_from_dict
    from cdi_rl.learning.agent import make_agent
    from cdi_rl.learning.task import make_task, make_task_env, task_machine

    cfg = config_from_dict(
        {
            "sac": {"learning_starts": 50, "batch_size": 16, "net_arch": [8], "buffer_size": 500},
            "icm": {"feature_dim": 4, "encoder_hidden": [8], "model_hidden": [8]},
            "task": {"horizon": 30},
        },
        method="bimodel",
    )
    task = make_task(cfg.task)
    rm = task_machine(task, cfg.rewards)
    env = make_task_env(task, rm)
    agent = make_agent(cfg, env, rm, task.dense_waypoints())
    agent.model.learn(120)
    # 70 gradient steps (120 - learning_starts), the ICM updated on every second batch
    assert agent.curiosity is not None and agent.curiosity.updates == 35
    assert agent.buffer.pos == 120
    stats = agent.buffer.stats.pop()
    assert stats["intrinsic"] > 0 and set(stats) >= {"machine", "shaping", "progress"}


def test_undiscounted_shaping_pays_exactly_the_progress() -> None:
    # shaping_gamma = 1: F = Phi' - Phi, no living bonus; Phi(u) = -0.5 d(u)
    buf = make_buffer(replace(EXTRINSIC, shaping="machine", shaping_scale=0.5, shaping_gamma=1.0))
    put(buf, 0, bits(R))  # 0 -> 0: 0
    put(buf, 0, bits(R, P))  # 0 -> 1: 1 + 0.5
    put(buf, 1, bits(R, Q))  # 1 -> accept: 2 + 0.5
    _, _, rew, _ = sample_all(buf)
    np.testing.assert_allclose(rew[:, 0], [0.0, 1.5, 2.5], rtol=1e-6)


def test_icm_update_every_k_batches_still_pays_the_bonus_on_each() -> None:
    torch.manual_seed(2)
    icm = ICMConfig(feature_dim=4, encoder_hidden=(8,), model_hidden=(8,), update_every=3)
    cur = Curiosity(F, 2, icm)
    buf = make_buffer(replace(EXTRINSIC, combine="intrinsic", curiosity=True), cur)
    put(buf, 0, bits(R), (0.1, 0.0, 0.0), (0.0, 0.3, 0.0))
    rewards = [sample_all(buf)[2][0, 0] for _ in range(7)]
    assert cur.updates == 3  # batches 1, 4 and 7
    assert all(r > 0 for r in rewards) and cur.scale.count == 7


def test_the_episode_return_is_the_reward_the_learner_gets_on_the_episode() -> None:
    torch.manual_seed(0)
    icm = ICMConfig(feature_dim=4, encoder_hidden=(8,), model_hidden=(8,), normalise=False, clip=0)
    cur = Curiosity(F, 2, icm)
    cfg = replace(EXTRINSIC, combine="paper", curiosity=True, intrinsic_weight=0.5)
    buf = make_buffer(cfg, cur)
    put(buf, 0, bits(R), (0.1, 0.2, 0.3), (0.2, 0.2, 0.3))  # an earlier episode's step
    put(buf, 0, bits(R), (0.1, 0.2, 0.3), (0.2, 0.2, 0.3))  # the episode: no progress,
    put(buf, 0, bits(R, P), (0.2, 0.2, 0.3), (0.3, 0.1, 0.3))  # checkpoint 1
    updates = cur.updates
    episode, everything = buf.episode_return(2), buf.episode_return(99)  # 99: cut to 3
    assert cur.updates == updates  # the returns leave the ICM as it is
    _, _, rew, _ = sample_all(buf)  # CRM is off: sampled from the stored machine states
    assert episode == pytest.approx(float(rew[1:, 0].sum()), rel=1e-5)
    assert everything == pytest.approx(float(rew[:, 0].sum()), rel=1e-5)
    # the episode's last step, not stored yet (what a callback's on_step sees)
    obs = np.concatenate([[0.3, 0.1, 0.3], RM.one_hot(1)]).astype(np.float32)
    nxt = np.concatenate([[0.3, 0.1, 0.4], RM.one_hot(ACCEPT)]).astype(np.float32)
    mask = int(RM.masks(bits(R, P, Q)[None, :])[0])
    done = MachineStep(
        before=1, after=ACCEPT, mask=mask, reward=2.0, accepting=True, env_reward=0.0,
        state=State(frozenset({R, P, Q})), version=0, relabel=False, machine=RM,
    )  # fmt: skip
    last = PendingStep(obs=obs, action=np.array([0.5, -0.5]), next_obs=nxt, step=done)
    assert buf.episode_return(2, last) == pytest.approx(buf.episode_return(2) + 2.0, rel=1e-5)
    assert make_buffer(EXTRINSIC).episode_return(5) == 0.0
