"""Learning throughput and peak memory of ``cdi-learn-ops``'s pipeline (file read included).

Generates blocksworld random walks (``--blocks`` blocks, a fresh random tower layout every 50
steps, so that most states are distinct: the worst case for memory), writes them as JSONL, then
runs the reader + incremental learner + PDDL output in a fresh process per size and reports
transitions/s and peak RSS. Usage::

    python benchmarks/bench_learner.py --sizes 1000 10000 100000 1000000

``--wide 2000 8000 ...`` measures instead how the time grows with the atoms per line: 20
lines whose states hold that many atoms, learned by ``cdi-learn-ops`` end to end in a fresh
process (CPU and wall seconds, peak RSS); ``--shape static`` (labelled lines that each move one
object) or ``moving`` (unlabelled lines in which every atom changes: one effect over all the
objects); ``--checkout DIR`` runs another copy of the code side by side (``git archive`` of an
older commit), so both columns come from one run.
"""

from __future__ import annotations

import argparse
import itertools
import json
import os
import random
import subprocess
import sys
import tempfile
from pathlib import Path


def _state(towers: list[list[str]], holding: str | None) -> dict[str, bool]:
    facts = {"(handempty)": True} if holding is None else {f"(holding {holding})": True}
    for tower in towers:
        facts[f"(ontable {tower[0]})"] = True
        facts[f"(clear {tower[-1]})"] = True
        for below, above in itertools.pairwise(tower):
            facts[f"(on {above} {below})"] = True
    return facts


def _random_layout(rng: random.Random, blocks: list[str]) -> list[list[str]]:
    order = blocks[:]
    rng.shuffle(order)
    towers: list[list[str]] = []
    for b in order:
        if towers and rng.random() < 0.6:
            rng.choice(towers).append(b)
        else:
            towers.append([b])
    return towers


def _step(rng: random.Random, towers: list[list[str]], holding: str | None):
    if holding is None:
        tower = rng.choice(towers)
        block = tower.pop()
        action = f"(pick_up {block})" if not tower else f"(unstack {block} {tower[-1]})"
        if not tower:
            towers.remove(tower)
        return action, block
    if towers and rng.random() < 0.7:
        tower = rng.choice(towers)
        action = f"(stack {holding} {tower[-1]})"
        tower.append(holding)
    else:
        action = f"(put_down {holding})"
        towers.append([holding])
    return action, None


def generate(path: Path, n: int, blocks: int, seed: int = 0) -> None:
    rng = random.Random(seed)
    names = [f"b{i}" for i in range(blocks)]
    objects = json.dumps({b: "block" for b in names})
    with open(path, "w") as f:
        towers, holding = _random_layout(rng, names), None
        for i in range(n):
            if i % 50 == 0:
                towers, holding = _random_layout(rng, names), None
            before = json.dumps(_state(towers, holding))
            action, holding = _step(rng, towers, holding)
            after = json.dumps(_state(towers, holding))
            extra = f', "objects": {objects}' if i % 50 == 0 else ""
            f.write(f'{{"state": {before}, "next_state": {after}, "action": "{action}"{extra}}}\n')


CHILD = """
import resource, sys, time
t0 = time.perf_counter()
from cdi_plan.io.transitions import iter_records
from cdi_plan.learn import OperatorLearner
from cdi_plan.io.pddl_write import domain_to_text
learner = OperatorLearner()
with open(sys.argv[1]) as f:
    for r in iter_records(f, sys.argv[1]):
        learner.declare_objects(r.objects)
        learner.add(r.transition)
text = domain_to_text(learner.domain())
dt = time.perf_counter() - t0
print(dt, resource.getrusage(resource.RUSAGE_SELF).ru_maxrss, len(learner.domain().operators))
"""


def measure(path: Path) -> tuple[float, int, int]:
    out = subprocess.run(
        [sys.executable, "-c", CHILD, str(path)], check=True, capture_output=True, text=True
    ).stdout.split()
    return float(out[0]), int(out[1]), int(out[2])


def wide(path: Path, atoms: int, lines: int = 20, moving: bool = False) -> None:
    """Write ``lines`` transitions whose states hold ``atoms`` atoms each.

    Each line moves one object (``static``); with ``moving``, every atom of a line changes
    and the line has no action (effects mode: an effect over ``atoms`` objects).
    """
    with open(path, "w") as f:
        for k in range(lines):
            if moving:
                state = {f"(p o{i} o{(i + k) % atoms})": True for i in range(atoms)}
                after = {f"(q o{i} o{(i + k) % atoms})": True for i in range(atoms)}
                record: dict[str, object] = {"state": state, "next_state": after}
            else:
                state = {f"(p o{i})": True for i in range(atoms)}
                after = dict(state)
                del after[f"(p o{k})"]
                after[f"(q o{k})"] = True
                record = {"state": state, "next_state": after, "action": f"(a o{k})"}
            f.write(json.dumps(record) + "\n")


def measure_cli(path: Path, checkout: str, timeout: float) -> tuple[float | None, float, int]:
    """Return the wall and CPU seconds and peak RSS (KB) of ``cdi-learn-ops PATH``.

    The wall time is ``None`` when the run was stopped at ``timeout``.
    """
    code = (
        "import resource, sys, time; t = time.perf_counter(); sys.argv[0] = 'cdi-learn-ops'\n"
        "from cdi_plan.cli.learn_ops import main\n"
        "try:\n    main()\nexcept SystemExit:\n    pass\n"
        "u = resource.getrusage(resource.RUSAGE_SELF)\n"
        "print(time.perf_counter() - t, u.ru_utime + u.ru_stime, u.ru_maxrss)"
    )
    env = {**os.environ, "PYTHONPATH": checkout}
    cmd = [sys.executable, "-c", code, str(path), "-o", str(path.with_suffix(".pddl"))]
    try:
        # from the data's folder: ``python -c`` puts the working folder first on sys.path,
        # which would shadow ``checkout`` when run from a repository root
        out = subprocess.run(
            cmd, capture_output=True, text=True, env=env, timeout=timeout, cwd=path.parent
        )
    except subprocess.TimeoutExpired:
        return None, timeout, 0
    wall, cpu, rss = out.stdout.split()[-3:]
    return float(wall), float(cpu), int(rss)


def main_wide(args: argparse.Namespace) -> None:
    here = str(Path(__file__).resolve().parent.parent)
    columns = [("this code", here)] + ([("--checkout", args.checkout)] if args.checkout else [])
    head = " ".join(f"{name + ' CPU s':>16} {'wall s':>7} {'MB':>5}" for name, _ in columns)
    print(f"{'atoms/line':>10} {head}   (20 lines, {args.shape}, cdi-learn-ops end to end)")
    with tempfile.TemporaryDirectory() as tmp:
        for atoms in args.wide:
            path = Path(tmp) / f"wide-{atoms}.jsonl"
            wide(path, atoms, moving=args.shape == "moving")
            cells = []
            for _, checkout in columns:
                wall, cpu, rss = measure_cli(path, checkout, args.timeout)
                shown = f"> {args.timeout:.0f}" if wall is None else f"{cpu:.2f}"
                walls = "-" if wall is None else f"{wall:.2f}"
                cells.append(f"{shown:>16} {walls:>7} {rss / 1024:>5.0f}")
            print(f"{atoms:>10} {' '.join(cells)}", flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[1000, 10000, 100000])
    parser.add_argument("--blocks", type=int, default=8)
    parser.add_argument("--wide", type=int, nargs="+", help="atoms per line (see above)")
    parser.add_argument("--checkout", help="another copy of the code to time side by side")
    parser.add_argument("--timeout", type=float, default=120.0, help="seconds per run (--wide)")
    parser.add_argument(
        "--shape", choices=["static", "moving"], default="static", help="lines of --wide"
    )
    args = parser.parse_args()
    if args.wide:
        main_wide(args)
        return
    print(f"blocksworld, {args.blocks} blocks, labelled mode; time includes the JSONL read")
    print(f"{'transitions':>12} {'MB file':>8} {'seconds':>8} {'trans/s':>9} {'peak MB':>8} ops")
    with tempfile.TemporaryDirectory() as tmp:
        for n in args.sizes:
            path = Path(tmp) / f"bw-{n}.jsonl"
            generate(path, n, args.blocks)
            seconds, rss_kb, ops = measure(path)
            size_mb = path.stat().st_size / 1e6
            print(
                f"{n:>12} {size_mb:>8.1f} {seconds:>8.2f} {n / seconds:>9.0f} "
                f"{rss_kb / 1024:>8.0f} {ops}"
            )
            path.unlink()


if __name__ == "__main__":
    main()
