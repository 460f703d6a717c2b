"""Learn a domain with N-SAM from cdi's transitions JSONL (run with the N-SAM venv's Python).

    /tmp/probe/bin/python benchmarks/nsam_runner.py TRUE_DOMAIN TRANSITIONS.jsonl OUT.pddl

This file never imports cdi: it runs in the separate environment that holds ``n-sam`` and
``pddl-plus-parser`` (neither may be a dependency of cdi). It prints one JSON line on stdout:
``{"seconds": learning time, "status": {action: N-SAM's learning status}, "error": ...}``.

Conversion: N-SAM learns from ``Observation`` objects (``pddl_plus_parser.models``), one per
trajectory, each a list of ``(previous state, action call, next state)`` components. Every JSONL
line becomes one component: its ``state`` and ``next_state`` become ``State`` objects through
``TrajectoryParser.parse_state`` (the parser N-SAM uses for its own ``.trajectory`` files, fed the
expressions ``(p a b)`` and ``(= (f a) v)`` that such a file holds), its ``action`` an
``ActionCall``. Lines are grouped into one observation per ``episode``; the objects and their
types come from the line's ``objects`` map. A domain declaring ``(total-cost)`` gets it in every
state, summed from the lines' ``cost`` from 0 at each episode's start. Unsuccessful lines are
passed as unsuccessful components (N-SAM skips them). The partial domain is the true domain read
with ``partial_parsing=True`` (types, predicates, functions; no preconditions or effects).
"""

from __future__ import annotations

import json
import logging
import os
import re
import sys
import time
from pathlib import Path
from types import SimpleNamespace
from typing import Any

_ATOM = re.compile(r"^\(\s*([^\s()]+)((?:\s+[^\s()]+)*)\s*\)$")


def _parts(text: str) -> list[str]:
    m = _ATOM.match(text.strip())
    if m is None:
        raise ValueError(f"not an atom: {text!r}")
    return [m.group(1).lower(), *m.group(2).lower().split()]


def _state_ast(state: dict[str, Any]) -> list[Any]:
    ast: list[Any] = []
    for key, value in state.items():
        parts = _parts(key)
        if isinstance(value, bool):
            if value:
                ast.append(parts)
        else:
            ast.append(["=", parts, str(value)])
    return ast


def _add_total_cost(rec: dict[str, Any], before: float) -> None:
    """Put ``(total-cost)`` into the record's states: the episode's sum of ``cost`` so far.

    cdi-walk writes action costs as each step's ``cost`` (absent: 0), not as a state fluent, and
    N-SAM needs every declared fluent in every state.
    """
    rec["state"]["(total-cost)"] = before
    rec["next_state"]["(total-cost)"] = round(before + rec.get("cost", 0), 9)


def _observations(domain: Any, path: Path) -> list[Any]:
    from pddl_plus_parser.lisp_parsers import TrajectoryParser
    from pddl_plus_parser.models import ActionCall, Observation, PDDLObject

    by_episode: dict[str, Any] = {}
    parsers: dict[str, Any] = {}
    costs: dict[str, float] = {}
    for line in path.read_text(encoding="utf-8").splitlines():
        if not line.strip():
            continue
        rec = json.loads(line)
        episode = str(rec.get("episode", "0"))
        if "total-cost" in domain.functions:
            _add_total_cost(rec, costs.setdefault(episode, 0.0))
            costs[episode] = rec["next_state"]["(total-cost)"]
        if episode not in by_episode:
            objects = {
                name.lower(): PDDLObject(name.lower(), domain.types[t.lower()])
                for name, t in rec.get("objects", {}).items()
            }
            obs = Observation()
            obs.add_problem_objects(objects)
            by_episode[episode] = obs
            parsers[episode] = TrajectoryParser(domain, SimpleNamespace(objects=objects))
        parser = parsers[episode]
        name, *args = _parts(rec["action"])
        by_episode[episode].add_component(
            parser.parse_state(_state_ast(rec["state"])),
            ActionCall(name, args),
            parser.parse_state(_state_ast(rec["next_state"])),
            is_successful_transition=bool(rec.get("success", True)),
        )
    return list(by_episode.values())


def main(argv: list[str]) -> int:
    logging.disable(logging.CRITICAL)
    # N-SAM's convex-hull learner reads this variable and appends its failures to that file.
    os.environ.setdefault("CONVEX_HULL_ERROR_PATH", str(Path(argv[3]).with_suffix(".qhull.log")))
    true_domain, transitions, out = (Path(a) for a in argv[1:4])
    from pddl_plus_parser.lisp_parsers import DomainParser
    from sam_learning.learners import NumericSAMLearner

    domain = DomainParser(true_domain, partial_parsing=True).parse_domain()
    observations = _observations(domain, transitions)
    start = time.process_time()
    wall = time.perf_counter()
    learner = NumericSAMLearner(partial_domain=domain)
    learned, metadata = learner.learn_action_model(observations)
    cpu = time.process_time() - start
    seconds = time.perf_counter() - wall
    out.write_text(learned.to_pddl(), encoding="utf-8")
    status = {k: v for k, v in metadata.items() if k != "learning_time"}
    print(json.dumps({"seconds": seconds, "cpu": cpu, "status": status}))
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main(sys.argv))
    except Exception as e:  # report any N-SAM failure as data, for the benchmark's table
        print(json.dumps({"error": f"{type(e).__name__}: {str(e).strip()[:300]}"}))
        sys.exit(1)
