"""Steps/s of SAC on the tabletop task when SB3 deep-copies each step's ``info``: shared vs copied.

SB3's ``DummyVecEnv`` deep-copies every step's ``info``. The reward-machine wrapper's
``MachineStep`` (``info["rm_step"]``) holds the machine, whose labelling cache grows with the
states seen, and ``info["percept"]`` a symbolic state; both are immutable and now return
themselves from ``__deepcopy__`` (*shared*). The anchor (*copied*) restores a real deep copy of
both, as before. Same task, process and network, the two interleaved (A B A B ...) so that the
machine's load hits them alike; steps/s over the learning steps after a warm-up. Usage::

    python benchmarks/bench_info_copy.py [--steps 2000] [--repeats 2] [--method prm]
        [--novelty locked] [--pool 0]
"""

from __future__ import annotations

import argparse
import copy
import dataclasses
import statistics
import time
from collections.abc import Iterator
from contextlib import contextmanager

import torch

from cdi_plan.model import State
from cdi_rl.configs import config_from_dict
from cdi_rl.learning.agent import make_agent
from cdi_rl.learning.task import make_task, make_task_env, task_machine
from cdi_rl.rm.wrapper import MachineStep


@contextmanager
def copied() -> Iterator[None]:
    """Deep-copy ``MachineStep`` and ``State`` for real (the behaviour before the fix)."""
    saved = MachineStep.__deepcopy__, State.__deepcopy__

    def step_copy(self: MachineStep, memo: dict[int, object]) -> MachineStep:
        return dataclasses.replace(
            self, machine=copy.deepcopy(self.machine, memo), state=copy.deepcopy(self.state, memo)
        )

    def state_copy(self: State, memo: dict[int, object]) -> State:
        return State(frozenset(copy.deepcopy(set(self.facts), memo)), self.fluents)

    MachineStep.__deepcopy__ = step_copy  # type: ignore[method-assign]
    State.__deepcopy__ = state_copy  # type: ignore[method-assign]
    try:
        yield
    finally:
        MachineStep.__deepcopy__, State.__deepcopy__ = saved  # type: ignore[method-assign]


def one_run(method: str, novelty: str, steps: int, pool: int) -> float:
    """Return the steps/s of one learning run."""
    task_section = {"pool": pool, "held_out": 0} if pool else {}
    cfg = config_from_dict(
        {"sac": {"learning_starts": 100}, "task": task_section}, method=method, novelty=novelty,
        steps=steps,
    )  # fmt: skip
    task = make_task(cfg.task)
    rm = task_machine(task, cfg.rewards)
    env = make_task_env(task, rm, terminate_on_dead=cfg.rewards.terminate_on_dead)
    waypoints = task.dense_waypoints() if cfg.rewards.shaping == "dense" else None
    agent = make_agent(cfg, env, rm, waypoints)
    agent.model.learn(100)  # warm-up: fill learning_starts, first gradient steps
    t0 = time.perf_counter()
    agent.model.learn(steps, reset_num_timesteps=False)
    return steps / (time.perf_counter() - t0)


def main() -> None:
    """Print the table."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=2000)
    ap.add_argument("--repeats", type=int, default=2)
    ap.add_argument("--method", default="prm")
    ap.add_argument("--novelty", default="locked")
    ap.add_argument("--pool", type=int, default=0)
    a = ap.parse_args()
    torch.set_num_threads(1)
    rates: dict[str, list[float]] = {"copied (anchor)": [], "shared": []}
    for _ in range(a.repeats):
        with copied():
            rates["copied (anchor)"].append(one_run(a.method, a.novelty, a.steps, a.pool))
        rates["shared"].append(one_run(a.method, a.novelty, a.steps, a.pool))
    base = statistics.median(rates["copied (anchor)"])
    print(f"{a.method} on {a.novelty}, pool {a.pool}, {a.steps} steps x {a.repeats} (median)")
    print("| info copy | steps/s | speed-up | runs |\n|---|---:|---:|---|")
    for name, values in rates.items():
        med = statistics.median(values)
        runs = ", ".join(f"{v:.0f}" for v in values)
        print(f"| {name} | {med:.1f} | {med / base:.2f}x | {runs} |")


if __name__ == "__main__":
    main()
