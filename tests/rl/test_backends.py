"""``[sac] backend``: SB3's SAC or SBX's behind one factory, one buffer, one knowledge folder."""

from __future__ import annotations

import sys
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
