"""Exploration before learning: the world's pokes, run from ``s_f`` into ``T_k`` and the buffer.

A world offers scripted *pokes* (:meth:`cdi_rl.envs.world.World.pokes`: in pick-and-place, go to
each perceived landmark, keep or toggle the gripper there). :func:`run_pokes` runs each once from
the failure state, as ordinary episodes of the modified MDP: their symbolic transitions go to
``T_k`` and ``sigma_im``, their steps to the replay buffer and to the step count. The pokes and
the repair tests together take at most half of the budget (``[cdi] explore = "landmarks"``).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm

from cdi_rl.cdi.environment import IPTEnv
from cdi_rl.cdi.loop import Loop
from cdi_rl.envs.world import Poke
from cdi_rl.learning.buffer import MachineReplayBuffer

__all__ = ["run_pokes"]


def run_pokes(
    env: IPTEnv,
    model: OffPolicyAlgorithm,
    loop: Loop,
    pokes: Callable[[np.ndarray], Sequence[Poke]],
    *,
    horizon: int,
    budget: int,
) -> int:
    """Run the pokes ``pokes(obs)`` offers; return the env steps they took.

    Each poke is an episode of the training env; with a pool of failure states it starts in a
    draw from the pool, and its policy is the one the world offers for that draw's observation
    (landmarks move with the layout).

    :param env: the training env (its machine and ``β`` follow the loop's plan).
    :param model: SAC (its replay buffer gets the pokes' steps).
    :param loop: the run's loop (it digests each poke as an episode).
    :param pokes: the world's pokes for the start observation (without the machine one-hot).
    :param horizon: the longest poke.
    :param budget: the run's budget (pokes and repair tests take half at most).
    """
    wrapper = env.env
    obs, _ = wrapper.reset()
    steps = 0
    buf = model.replay_buffer
    if not isinstance(buf, MachineReplayBuffer):
        raise TypeError("CDI needs SAC with a MachineReplayBuffer")
    count = len(pokes(np.asarray(obs[: len(obs) - wrapper.slots])))
    for k in range(count):
        obs, _ = wrapper.reset()
        offered = pokes(np.asarray(obs[: len(obs) - wrapper.slots]))  # this episode's start
        if k >= len(offered):
            continue
        policy = offered[k]
        length = 0
        for _ in range(horizon):
            if steps + (loop.tests.total if loop.tests is not None else 0) >= budget // 2:
                break  # the pokes and the repair tests take half at most
            action = policy(obs[: len(obs) - wrapper.slots])
            nxt, reward, terminated, truncated, info = wrapper.step(action)
            steps += 1
            length += 1
            loop.poke_steps = steps
            info = {**info, "TimeLimit.truncated": truncated and not terminated}
            done = np.array([terminated or truncated])
            buf.add(obs[None], nxt[None], action[None], np.array([reward]), done, [info])
            obs = nxt
            if terminated or truncated or policy.done:
                break
        wrapper.reset()  # closes the episode in T_k
        if loop.end_episodes([buf.episode_return(length)]):
            env.install(loop.plan.machine, loop.ipt.goal)
    loop.replan()
    loop.cost_from = loop.steps + model.learning_starts
    return steps
