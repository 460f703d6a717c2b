"""Env steps/s of SAC on the tabletop `locked` task: methods x SAC back-ends, side by side.

Same network, same task, same process; every (method, variant) pair is run once per repeat,
interleaved (A B C A B C ...) so that the load of the machine hits them alike. A *variant* is a
``[sac]`` back-end with its update cadence: ``sb3`` is today's default (SB3's SAC on torch, one
gradient step after every env step); ``sbx`` is SBX's SAC on JAX with the same cadence;
``sbx4`` is SBX with four env steps then four gradient steps (the same updates per env step,
one compiled call and one sampled batch for the four). Each run times ``--steps`` env steps
of ``learn`` after a warm-up that fills ``learning_starts`` and compiles (JAX). Usage::

    python benchmarks/bench_learning.py [--steps 2000] [--repeats 3] [--net 64,64]
        [--methods bimodel] [--variants sb3 sbx sbx4] [--icm-every 2]

The speed-up column is against the first variant of the same method.
"""

from __future__ import annotations

import argparse
import statistics
import time

import torch

from cdi_rl.configs import config_from_dict
from cdi_rl.learning.agent import make_agent
from cdi_rl.learning.task import make_task, make_task_env, task_machine

METHODS = ("sac", "prm", "bimodel")
VARIANTS = {  # name: ([sac] backend, train_freq = gradient_steps)
    "sb3": ("sb3", 1),
    "sb3-4": ("sb3", 4),
    "sbx": ("sbx", 1),
    "sbx4": ("sbx", 4),
    "sbx8": ("sbx", 8),
    "sbx16": ("sbx", 16),
}


def one_run(
    method: str, variant: str, steps: int, net: list[int], batch: int, icm_every: int
) -> float:
    """Return env steps/s of ``steps`` steps of ``learn`` (after a 300-step warm-up)."""
    backend, every = VARIANTS[variant]
    cfg = config_from_dict(
        {
            "sac": {
                "learning_starts": 100,
                "net_arch": net,
                "batch_size": batch,
                "backend": backend,
                "train_freq": every,
                "gradient_steps": every,
            },
            "icm": {"update_every": icm_every},
        },
        method=method,
        steps=steps,
    )
    task = make_task(cfg.task)
    rm = task_machine(task, cfg.rewards)
    env = make_task_env(task, rm, terminate_on_dead=cfg.rewards.terminate_on_dead)
    agent = make_agent(cfg, env, rm, task.dense_waypoints())
    agent.model.learn(300)  # warm-up: fill learning_starts, first gradient steps, JAX compiles
    t0 = time.perf_counter()
    agent.model.learn(steps, reset_num_timesteps=False)
    return steps / (time.perf_counter() - t0)


def main() -> None:
    """Print one row per method and variant: median steps/s, the runs, the speed-up."""
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=2000)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--net", default="64,64")
    ap.add_argument("--batch", type=int, default=128)
    ap.add_argument("--icm-every", type=int, default=2, help="icm.update_every")
    ap.add_argument("--methods", nargs="+", default=["bimodel"], choices=METHODS)
    ap.add_argument("--variants", nargs="+", default=["sb3", "sbx", "sbx4"], choices=VARIANTS)
    args = ap.parse_args()
    torch.set_num_threads(1)
    net = [int(x) for x in args.net.split(",")]
    pairs = [(m, v) for m in args.methods for v in args.variants]
    rates: dict[tuple[str, str], list[float]] = {p: [] for p in pairs}
    for _ in range(args.repeats):
        for m, v in pairs:
            rates[m, v].append(one_run(m, v, args.steps, net, args.batch, args.icm_every))
    print(
        f"net {net}, batch {args.batch}, icm.update_every {args.icm_every}, "
        f"{args.steps} steps x {args.repeats} (median)\n"
    )
    print("| method | variant | steps/s | runs | speed-up |")
    print("|---|---|---:|---|---:|")
    for m in args.methods:
        base = statistics.median(rates[m, args.variants[0]])
        for v in args.variants:
            med = statistics.median(rates[m, v])
            runs = ", ".join(f"{r:.0f}" for r in rates[m, v])
            print(f"| {m} | {v} | {med:.1f} | {runs} | {med / base:.2f}x |")


if __name__ == "__main__":
    main()
