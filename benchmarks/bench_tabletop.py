"""Throughput and executor success of the tabletop world (one process, one core).

    python benchmarks/bench_tabletop.py                 # 20,000 steps per world, 200 episodes
    python benchmarks/bench_tabletop.py --steps 5000 --episodes 50

Prints, per world: steps/s of the raw env, through ``make_tabletop`` (TimeLimit) and through
``gym.make`` (adds the passive checker and order enforcing), each the median of 3 runs after a
warm-up run; detector calls/s; then the base plan's success rate and the oracle's, with which
executor fails under each novelty.
"""

from __future__ import annotations

import argparse
import collections
import functools
import statistics
import time
from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np

from cdi_rl.envs import (
    GYM_ID,
    Detector,
    TabletopEnv,
    base_plan,
    make_tabletop,
    oracle_plan,
    run_plan,
)
from cdi_rl.envs.pickplace.operators import TASK_GOAL

WORLDS = ("base", "hole", "elevated", "obstacle", "locked", "lightoff")


def steps_per_second(env: gym.Env[Any, Any], steps: int, repeats: int = 3) -> float:
    """Return the median over ``repeats`` timed runs of ``steps`` random steps (after a warm-up)."""
    actions = np.random.default_rng(0).uniform(-1, 1, (steps, 4)).astype(np.float32)
    rates = []
    for r in range(repeats + 1):
        env.reset(seed=r)
        start = time.perf_counter()
        for a in actions:
            _, _, terminated, truncated, _ = env.step(a)
            if terminated or truncated:
                env.reset()
        rates.append(steps / (time.perf_counter() - start))
    return statistics.median(rates[1:])


def detector_per_second(novelty: str, calls: int) -> float:
    env = TabletopEnv(novelty)
    rng = np.random.default_rng(0)
    env.reset(seed=0)
    observations = [env.step(rng.uniform(-1, 1, 4).astype(np.float32))[0] for _ in range(calls)]
    detector = Detector()
    start = time.perf_counter()
    for obs in observations:
        detector(obs)
    return calls / (time.perf_counter() - start)


def plan_outcomes(novelty: str, episodes: int, make_plan: Callable[[], list[Any]]) -> str:
    env, detector, plan = make_tabletop(novelty), Detector(), make_plan()
    outcomes: collections.Counter[str] = collections.Counter()
    for seed in range(episodes):
        result = run_plan(env, plan, detector, goal=TASK_GOAL, seed=seed)
        failed = result.failed
        if result.success or failed is None:
            outcomes["ok" if result.success else "goal not reached"] += 1
        else:
            outcomes[f"{failed.name}:{failed.status}"] += 1
    ok = outcomes.pop("ok", 0)
    rest = ", ".join(f"{k} {v}" for k, v in outcomes.most_common())
    return f"{ok / episodes:6.1%}" + (f" ({rest})" if rest else "")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=20_000, help="steps per world and wrapper")
    parser.add_argument("--episodes", type=int, default=200, help="episodes per plan and world")
    args = parser.parse_args()
    print(
        f"{'world':<10} {'raw steps/s':>12} {'TimeLimit':>10} {'gym.make':>10} {'detector/s':>11}"
    )
    for name in WORLDS:
        raw = steps_per_second(TabletopEnv(name), args.steps)
        limited = steps_per_second(make_tabletop(name), args.steps)
        made = steps_per_second(gym.make(GYM_ID, novelty=name), args.steps)
        det = detector_per_second(name, min(args.steps, 5000))
        print(f"{name:<10} {raw:>12,.0f} {limited:>10,.0f} {made:>10,.0f} {det:>11,.0f}")
    print()
    print(f"{'world':<10} base plan success ({args.episodes} seeded episodes) | oracle success")
    for name in WORLDS:
        base = plan_outcomes(name, args.episodes, base_plan)
        oracle = plan_outcomes(name, args.episodes, functools.partial(oracle_plan, name))
        print(f"{name:<10} {base:<45} | {oracle}")


if __name__ == "__main__":
    main()
