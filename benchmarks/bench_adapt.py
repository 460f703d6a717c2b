"""CDI end to end: ``T_adapt`` per novelty and seed, the imagined plan, the re-run without learning.

::

    python benchmarks/bench_adapt.py [--novelties hole elevated obstacle locked lightoff]
        [--seeds 0 1 2] [--steps 100000] [--world tabletop] [--workers 2] [--out runs/bench-adapt]
        [--config cfg.toml]

Each (novelty, seed) is one ``cdi_rl.cdi.adapt.adapt`` run in its own process (one torch thread):
the hybrid agent runs the task, fails, runs CDI (budget ``--steps``), executes the discovered
operator, finishes the task, then runs the same episode again with learning off. A finished run
(its ``adapt.json`` exists) is read back, not re-run, so the benchmark can be completed across
sittings. Prints one row per run and a summary per novelty (runs that reached ``eta`` within
the budget, and whose task then succeeded).
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import sys
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

NOVELTIES = ("hole", "elevated", "obstacle", "locked", "lightoff")


def _one(args: tuple[str, str, int, int, str, str | None]) -> dict[str, Any]:
    world, novelty, seed, steps, out, config_path = args
    import torch

    torch.set_num_threads(1)
    from cdi_rl.cdi.adapt import adapt
    from cdi_rl.configs import config_from_dict, load_config

    overrides = {"world": world, "novelty": novelty, "steps": steps, "seed": seed}
    config = (
        load_config(config_path, **overrides) if config_path else config_from_dict({}, **overrides)
    )
    config = replace(config, task=replace(config.task, failure_seed=seed))
    folder = Path(out) / f"{novelty}-s{seed}"
    done = folder / "adapt.json"
    t0 = time.perf_counter()
    if not done.exists():
        adapt(config, folder, overwrite=True)  # an interrupted run starts again
    data = json.loads(done.read_text())["novelties"][0]
    data["seed"] = seed
    data["wall_s"] = round(time.perf_counter() - t0, 1)
    return data


def _read(out: Path, novelty: str, seed: int) -> dict[str, Any] | None:
    done = out / f"{novelty}-s{seed}" / "adapt.json"
    if not done.exists():
        return None
    data: dict[str, Any] = json.loads(done.read_text())["novelties"][0]
    data["seed"] = seed
    return data


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--novelties", nargs="+", default=list(NOVELTIES))
    ap.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2])
    ap.add_argument("--steps", type=int, default=100_000)
    ap.add_argument("--world", default="tabletop")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", default="runs/bench-adapt")
    ap.add_argument("--config", default=None)
    ap.add_argument(
        "--report-only", action="store_true", help="print the finished runs; run nothing"
    )
    a = ap.parse_args()
    jobs = [(a.world, n, s, a.steps, a.out, a.config) for n in a.novelties for s in a.seeds]
    if a.report_only:
        rows = [_read(Path(a.out), n, s) for (_, n, s, *_rest) in jobs]
        rows = [r for r in rows if r is not None]
    else:
        ctx = mp.get_context("spawn")
        with ctx.Pool(a.workers) as pool:
            rows = pool.map(_one, jobs, chunksize=1)
    print(f"world {a.world}, budget {a.steps} steps per CDI run\n")
    print("| novelty | seed | T_adapt | task | re-run w/o learning | imagined plan at the end |")
    print("|---|---:|---:|---|---|---|")
    for r in rows:
        t = r["t_adapt"]
        adapted = r["discovered"] is not None
        shown = f"{t:,}" if adapted else f">= {a.steps:,}"
        task = "success" if r["success"] else "fail"
        rerun = {True: "success", False: "fail", None: "-"}[r["rerun_success"]]
        plan = " -> ".join(r["imaginary_plan"]) or "(none)"
        print(f"| {r['novelty']} | {r['seed']} | {shown} | {task} | {rerun} | {plan} |")
    print("\n| novelty | adapted within budget | task completed |")
    print("|---|---:|---:|")
    for n in a.novelties:
        mine = [r for r in rows if r["novelty"] == n]
        if not mine:
            continue
        ok = sum(r["discovered"] is not None for r in mine)
        task = sum(bool(r["success"]) for r in mine)
        print(f"| {n} | {ok}/{len(mine)} | {task}/{len(mine)} |")


if __name__ == "__main__":
    main()
