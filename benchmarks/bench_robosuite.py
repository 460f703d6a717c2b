"""Benchmark the robosuite world: throughput against bare robosuite, and executor success rates.

    python benchmarks/bench_robosuite.py speed [--steps 1000] [--timestep 0.002 0.005]
    python benchmarks/bench_robosuite.py success [--episodes 50] [--novelty base hole ...]

``speed`` steps the wrapped world (``make_world("robosuite")``: TimeLimit, observation, lock and
switch triggers, grasp contacts) and bare robosuite ``PickPlaceCan`` with the same settings
(Panda, the same OSC_POSITION config, no renderer, ``hard_reset=False``, ``ignore_done=True``)
with the same random actions, side by side, for each simulation timestep; it prints steps/s and
the wrapper's overhead. ``success`` runs the base plan on every world and each novelty's oracle,
with seeds 0..N-1, and prints the success rate and the first failing executor.
"""

from __future__ import annotations

import argparse
import time
from collections import Counter
from typing import Any

import numpy as np

from cdi_rl.envs import Detector, base_plan, make_world, oracle_plan, run_plan
from cdi_rl.envs.pickplace.operators import TASK_GOAL
from cdi_rl.envs.robosuite import env as robosuite_env
from cdi_rl.envs.robosuite.controllers import RobosuiteControllers
from cdi_rl.envs.robosuite.layout import ROBOSUITE_WORLD, RobosuiteConfig

NOVELTIES = ("base", "hole", "elevated", "obstacle", "locked", "lightoff")


def _bare(cfg: RobosuiteConfig) -> Any:
    import robosuite as suite  # after robosuite_env, which quiets robosuite's import advice

    with robosuite_env._timestep(cfg.sim_timestep):
        return suite.make("PickPlaceCan", **robosuite_env.env_kwargs(cfg))


def _rate(step: Any, actions: np.ndarray) -> float:
    start = time.perf_counter()
    for a in actions:
        step(a)
    return len(actions) / (time.perf_counter() - start)


def speed(steps: int, timesteps: list[float], rounds: int) -> None:
    print(f"{steps} random steps per run, median of {rounds} runs, interleaved")
    print(f"{'timestep':>9} {'bare robosuite':>15} {'cdi world':>10} {'overhead':>9}")
    for dt in timesteps:
        cfg = RobosuiteConfig(sim_timestep=dt)
        bare, world = _bare(cfg), make_world("robosuite", "base", config=cfg,
                                             max_episode_steps=10**9)  # fmt: skip
        actions = np.random.default_rng(0).uniform(-1, 1, (steps, 4)).astype(np.float32)
        bare_rates, world_rates = [], []
        for _ in range(rounds):
            bare.reset()
            bare_rates.append(_rate(bare.step, actions))
            world.reset(seed=0)
            world_rates.append(_rate(world.step, actions))
        b, w = float(np.median(bare_rates)), float(np.median(world_rates))
        print(f"{dt:>9} {b:>15.1f} {w:>10.1f} {100 * (b - w) / b:>8.1f}%")
        bare.close()
        world.close()


def success(episodes: int, novelties: list[str], timestep: float) -> None:
    detector = Detector(world=ROBOSUITE_WORLD)
    controllers = RobosuiteControllers()
    cfg = RobosuiteConfig(sim_timestep=timestep)
    print(f"{episodes} episodes each (seeds 0..{episodes - 1}), simulation timestep {timestep}")
    print(f"{'world':<10} {'plan':<7} {'success':>8} {'steps':>6} {'steps/s':>8}  first failure")
    for novelty in novelties:
        env = make_world("robosuite", novelty, config=cfg)
        plans = [("base", base_plan(controllers))]
        if novelty != "base":
            plans.append(("oracle", oracle_plan(novelty, controllers)))
        for kind, plan in plans:
            ok, steps, failures = 0, 0, Counter[str]()
            start = time.perf_counter()
            for seed in range(episodes):
                result = run_plan(env, plan, detector, goal=TASK_GOAL, seed=seed)
                ok += result.success
                steps += result.steps
                if result.failed is not None:
                    failures[f"{result.failed.name}:{result.failed.status}"] += 1
            rate = steps / (time.perf_counter() - start)
            worst = ", ".join(f"{k} x{v}" for k, v in failures.most_common()) or "-"
            print(f"{novelty:<10} {kind:<7} {ok:>4}/{episodes:<3} {steps / episodes:>6.0f} "
                  f"{rate:>8.1f}  {worst}", flush=True)  # fmt: skip
        env.close()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    sub = parser.add_subparsers(dest="what", required=True)
    p = sub.add_parser("speed")
    p.add_argument("--steps", type=int, default=1000)
    p.add_argument("--rounds", type=int, default=3)
    p.add_argument("--timestep", type=float, nargs="+", default=[0.002, 0.005])
    s = sub.add_parser("success")
    s.add_argument("--episodes", type=int, default=50)
    s.add_argument("--novelty", nargs="+", default=list(NOVELTIES))
    s.add_argument("--timestep", type=float, default=RobosuiteConfig().sim_timestep)
    args = parser.parse_args()
    if args.what == "speed":
        speed(args.steps, args.timestep, args.rounds)
    else:
        success(args.episodes, args.novelty, args.timestep)


if __name__ == "__main__":
    main()
