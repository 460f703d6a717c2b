"""The learner's two data-wide rules, switched off and on, on the walks of ``bench_ipc.py``.

For each domain folder under ``--work`` that ``bench_ipc.py`` left (``domain.pddl``, the true
domain, and ``walk.jsonl``, its labelled walk), learn in-process three times: as before the
rules (``inequalities=False, implied=False``), with the inequalities only, and with both (the
default); score each against the true domain (``cdi_plan.evaluate``: macro precision / recall)
and time the learning (CPU seconds, best of ``--repeats``, reading excluded). Usage::

    python benchmarks/bench_ipc.py ... --work /tmp/bench_ipc     # the walks (once)
    python benchmarks/bench_implied.py --work /tmp/bench_ipc [--domains goldminer ...]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from cdi_plan.evaluate import evaluate
from cdi_plan.io.pddl_read import parse_pddl_domain, read_text
from cdi_plan.io.pddl_write import domain_to_text
from cdi_plan.io.transitions import Record, iter_records
from cdi_plan.learn import LearnerConfig, OperatorLearner

VARIANTS = {
    "before": LearnerConfig(inequalities=False, implied=False),
    "inequalities": LearnerConfig(implied=False),
    "both (default)": LearnerConfig(),
}


def learn(records: list[Record], config: LearnerConfig) -> tuple[str, float]:
    """Return the learned domain's PDDL and the CPU seconds learning took."""
    start = time.process_time()
    learner = OperatorLearner(config)
    for r in records:
        learner.declare_objects(r.objects)
        learner.add(r.transition)
    domain = learner.domain()
    return domain_to_text(domain), time.process_time() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--work", default="/tmp/bench_ipc", help="bench_ipc.py's --work")
    parser.add_argument("--domains", nargs="*", help="default: every folder with a walk")
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    work = Path(args.work)
    names = args.domains or sorted(p.name for p in work.iterdir() if (p / "walk.jsonl").exists())
    head = " | ".join(f"{v} P/R | s" for v in VARIANTS)
    print(f"| domain | {head} | inequalities learned |")
    print("|---|" + "---|---:|" * len(VARIANTS) + "---:|")
    for name in names:
        folder = work / name
        true = parse_pddl_domain(read_text(folder / "domain.pddl"), str(folder / "domain.pddl"))
        with open(folder / "walk.jsonl", encoding="utf-8") as stream:
            records = list(iter_records(stream, str(folder / "walk.jsonl")))
        cells, count = [], 0
        for config in VARIANTS.values():
            runs = [learn(records, config) for _ in range(args.repeats)]
            text, seconds = runs[0][0], min(s for _, s in runs)
            rep = evaluate(parse_pddl_domain(text), true)
            p, r = rep.macro_precision(None), rep.macro_recall(None)
            cells.append(f"{p:.3f}/{r:.3f} | {seconds:.2f}")
            count = text.count("(not (= ?")
        print(f"| {name} | {' | '.join(cells)} | {count} |", flush=True)


if __name__ == "__main__":
    main()
