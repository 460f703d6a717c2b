"""Steps/s of SB3 SAC on the tabletop `locked` task: plain vs. reward machine vs. + ICM.

Same network, same task, same process, methods interleaved (A B C A B C ...) so that the load
of the machine hits them alike. Usage:

    python benchmarks/bench_learning.py [--steps 2000] [--repeats 3] [--net 64,64] [--icm-every 1]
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


def one_run(method: str, steps: int, net: list[int], batch: int, icm_every: int) -> float:
    cfg = config_from_dict(
        {
            "sac": {"learning_starts": 100, "net_arch": net, "batch_size": batch},
            "icm": {"update_every": icm_every},
        },
        method=method,
        steps=steps,
    )
    task = make_task(cfg.task)
    rm = task_machine(task, cfg.rewards)
    env = make_task_env(task, rm, terminate_on_dead=cfg.rewards.terminate_on_dead)
    agent = make_agent(cfg, env, rm, task.dense_waypoints())
    agent.model.learn(100)  # warm-up: fill learning_starts, first gradient steps
    t0 = time.perf_counter()
    agent.model.learn(steps, reset_num_timesteps=False)
    return steps / (time.perf_counter() - t0)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=2000)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--net", default="64,64")
    ap.add_argument("--batch", type=int, default=128)
    ap.add_argument("--icm-every", type=int, default=2, help="icm.update_every")
    args = ap.parse_args()
    torch.set_num_threads(1)
    net = [int(x) for x in args.net.split(",")]
    rates: dict[str, list[float]] = {m: [] for m in METHODS}
    for _ in range(args.repeats):
        for m in METHODS:
            rates[m].append(one_run(m, args.steps, net, args.batch, args.icm_every))
    base = statistics.median(rates["sac"])
    print(
        f"net {net}, batch {args.batch}, icm.update_every {args.icm_every}, "
        f"{args.steps} steps x {args.repeats} (median)"
    )
    for m in METHODS:
        med = statistics.median(rates[m])
        runs = ", ".join(f"{r:.0f}" for r in rates[m])
        print(f"{m:8s} {med:7.1f} steps/s  time/step {base / med:5.2f}x sac   ({runs})")


if __name__ == "__main__":
    main()
