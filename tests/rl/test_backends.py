"""``[sac] backend``: SB3's SAC or SBX's behind one factory, one buffer, one knowledge folder."""

from __future__ import annotations

import csv
import json
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

from cdi_plan.exceptions import InputError
from cdi_plan.model import parse_atom
from cdi_plan.problem import Goal
from cdi_rl.configs import config_from_dict
from cdi_rl.learning.agent import make_agent
from cdi_rl.learning.backends import backend_of, sac_class
from cdi_rl.learning.buffer import MachineReplayBuffer
from cdi_rl.learning.task import make_task, make_task_env, task_machine

TINY = {
    "sac": {"net_arch": [16, 16], "batch_size": 16, "learning_starts": 50},
    "icm": {"feature_dim": 8, "encoder_hidden": [16], "model_hidden": [16]},
}


def test_an_unknown_backend_is_refused_with_the_choices() -> None:
    with pytest.raises(InputError, match=r"'sac\.backend' must be one of 'sb3', 'sbx', not 'jax'"):
        config_from_dict({"sac": {"backend": "jax"}})


def test_sbx_missing_gives_the_install_line(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "sbx", None)  # an import of sbx now fails
    with pytest.raises(InputError, match=r"pip install 'cdi\[sbx\]'"):
        sac_class("sbx")


def _agent(backend: str, train_freq: int = 1):  # type: ignore[no-untyped-def]
    sac = {**TINY["sac"], "backend": backend, "train_freq": train_freq,
           "gradient_steps": train_freq}  # fmt: skip
    cfg = config_from_dict({**TINY, "sac": sac}, method="bimodel", steps=200)
    task = make_task(cfg.task)
    rm = task_machine(task, cfg.rewards)
    env = make_task_env(task, rm, terminate_on_dead=cfg.rewards.terminate_on_dead)
    return make_agent(cfg, env, rm, task.dense_waypoints()), rm


@pytest.mark.parametrize("backend", ["sb3", "sbx"])
def test_each_backend_learns_from_the_machine_buffer(backend: str) -> None:
    if backend == "sbx":
        pytest.importorskip("sbx", reason="the sbx backend needs sbx-rl: pip install 'cdi[sbx]'")
    agent, _ = _agent(backend, train_freq=4)
    assert backend_of(agent.model) == backend
    agent.model.learn(120)
    assert isinstance(agent.model.replay_buffer, MachineReplayBuffer)
    assert agent.buffer.size() == 120
    assert agent.model._n_updates > 0  # gradient steps ran on the sampled, relabelled batches
    assert agent.curiosity is not None and agent.curiosity.updates > 0


def test_an_sbx_policy_survives_the_knowledge_folder(tmp_path: Path) -> None:
    pytest.importorskip("sbx", reason="the sbx backend needs sbx-rl: pip install 'cdi[sbx]'")
    from cdi_plan.io.pddl_read import read_domain
    from cdi_rl.cdi.knowledge import Knowledge
    from cdi_rl.cdi.values import LearnedPolicy
    from cdi_rl.envs.executors import Executor
    from cdi_rl.envs.pickplace.operators import OBJECT_TYPES
    from cdi_rl.envs.pickplace.world import DOMAIN_FILE
    from cdi_rl.envs.registry import load_world

    agent, rm = _agent("sbx")
    agent.model.learn(80)
    detector = load_world("tabletop", "locked").detector()
    policy = LearnedPolicy(agent.model, rm, rm.n_states, detector)
    knowledge = Knowledge(read_domain(DOMAIN_FILE))
    op = knowledge.domain.operator("drop")
    goal = Goal(frozenset({parse_atom("at(can,drop_bin)")}))
    knowledge.add(None, op, Executor("drop", goal, policy, goal, 10, None, policy.start),
                  OBJECT_TYPES)  # fmt: skip
    knowledge.save(tmp_path)
    loaded = Knowledge.load(tmp_path, detector).learned["drop"].policy
    assert isinstance(loaded, LearnedPolicy) and backend_of(loaded.model) == "sbx"
    obs = np.asarray(agent.model.observation_space.sample())[: -rm.n_states]
    policy.start()
    loaded.start()
    np.testing.assert_allclose(loaded(obs), policy(obs), rtol=1e-6)


def test_the_fast_sbx_policy_draws_what_sbx_draws() -> None:
    sbx = pytest.importorskip("sbx", reason="the sbx backend needs sbx-rl: pip install 'cdi[sbx]'")
    from cdi_rl.learning.sbx_sac import FastSACPolicy

    actions = []
    for cls in (sbx.SAC, sac_class("sbx")):  # one after the other: SB3 seeds numpy globally
        agent, _ = _agent("sbx", train_freq=2)
        model = cls("MlpPolicy", agent.model.env, replay_buffer_class=MachineReplayBuffer,
                    replay_buffer_kwargs=agent.model.replay_buffer_kwargs, learning_starts=50,
                    policy_kwargs={"net_arch": [16, 16]}, batch_size=16, train_freq=2,
                    gradient_steps=2, seed=3)  # fmt: skip
        model.learn(150)
        actions.append(np.array(model.replay_buffer.actions[:150]))
    assert isinstance(model.policy, FastSACPolicy)
    np.testing.assert_array_equal(actions[0], actions[1])  # the same keys, the same draws
    assert np.abs(actions[1][60:]).sum() > 0


def test_an_sbx_run_resumed_from_its_checkpoint_is_the_uninterrupted_run(tmp_path: Path) -> None:
    pytest.importorskip("sbx", reason="the sbx backend needs sbx-rl: pip install 'cdi[sbx]'")
    from cdi_rl.configs import load_config
    from cdi_rl.learning.train import train

    tiny = tmp_path / "tiny.toml"
    tiny.write_text(
        '[sac]\nbackend = "sbx"\nnet_arch = [16, 16]\nbatch_size = 16\nlearning_starts = 50\n'
        "[eval]\nevery = 100\ncheckpoint_every = 100\n"
        "[icm]\nfeature_dim = 8\nencoder_hidden = [16]\nmodel_hidden = [16]\n",
        encoding="utf-8",
    )
    full, cut = tmp_path / "full", tmp_path / "cut"
    train(load_config(tiny, method="bimodel", steps=330, seed=2), full, tensorboard=False)
    train(load_config(tiny, method="bimodel", steps=230, seed=2), cut, tensorboard=False)
    result = train(load_config(tiny, method="bimodel", steps=330, seed=2), cut, resume=True,
                   tensorboard=False)  # fmt: skip
    assert result.resumed_from is not None and result.steps == 330

    def rows(folder: Path) -> list[dict[str, str]]:  # all but the wall-clock columns
        with (folder / "eval.csv").open(encoding="utf-8") as f:
            return [{k: v for k, v in r.items() if k not in ("wall_s", "steps_per_s")}
                    for r in csv.DictReader(f)]  # fmt: skip

    assert rows(full) == rows(cut)  # the JAX keys are part of the checkpoint
    from cdi_rl.learning.train import load_policy

    assert backend_of(load_policy(full / "final_model.zip")) == "sbx"  # the run's config says


def test_the_icm_sees_a_multi_step_sample_one_gradient_batch_at_a_time() -> None:
    import copy

    import torch

    agent, _ = _agent("sb3")
    agent.model.learn(120)
    buf = agent.buffer
    assert buf.icm_batch == 16  # [sac] batch_size
    twin = copy.deepcopy(buf)  # the same transitions and counters
    twin.attach(buf.rewards_spec, copy.deepcopy(buf.curiosity))  # the same ICM and scale
    inds = np.random.default_rng(0).integers(0, 120, size=64)
    assert buf.curiosity is not None
    before = buf.curiosity.updates
    np.random.seed(1)
    whole = buf._get_samples(inds)  # one sample of four gradient steps (SBX)
    np.random.seed(1)
    parts = [twin._get_samples(inds[j : j + 16]) for j in range(0, 64, 16)]  # SB3: one each
    assert twin.curiosity is not None
    assert buf.curiosity.updates - before == twin.curiosity.updates - before == 2  # every 2nd
    pairs = zip(buf.curiosity.model.parameters(), twin.curiosity.model.parameters(), strict=True)
    for p, q in pairs:
        torch.testing.assert_close(p, q, rtol=0, atol=0)
    torch.testing.assert_close(whole.rewards, torch.cat([p.rewards for p in parts]))


def test_the_hygoal_and_bridge_baselines_learn_on_the_configured_backend(tmp_path: Path) -> None:
    pytest.importorskip("sbx", reason="the sbx backend needs sbx-rl: pip install 'cdi[sbx]'")
    from cdi_rl.experiments.her import train_her
    from cdi_rl.experiments.methods import get_method
    from cdi_rl.experiments.spec import RunSpec
    from cdi_rl.learning.backends import load_sac

    sac = {"learning_starts": 50, "batch_size": 16, "net_arch": [16], "backend": "sbx",
           "train_freq": 2, "gradient_steps": 2}  # fmt: skip
    small = {"task": {"pool": 2, "held_out": 1}, "eval": {"every": 100}, "sac": sac}
    bridge = config_from_dict(small, method="rapidlearn", novelty="elevated", steps=150)
    get_method("bridge").run(RunSpec("tabletop", "elevated", "bridge", 0, bridge), tmp_path / "b")
    her = config_from_dict(small, method="sac", novelty="elevated", steps=200)
    assert train_her(her, tmp_path / "h")[-1]["step"] >= 200
    assert backend_of(load_sac(tmp_path / "b" / "final_model.zip", "sbx")) == "sbx"
    with zipfile.ZipFile(tmp_path / "h" / "final_model.zip") as z:  # HER's loads with its env
        policy = json.loads(z.read("data"))["policy_class"]["__module__"]
    assert policy == "cdi_rl.learning.sbx_sac"  # FastSACPolicy, for Dict observations too
