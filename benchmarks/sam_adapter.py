"""Run SAM / N-SAM (the ``n-sam`` package, ``sam_learning`` + ``pddl_plus_parser``) on cdi's walks.

This module has two halves:

- **Conversion** (imported by ``bench_vs_sam.py`` in cdi's environment; standard library only):
  :func:`jsonl_to_trajectories` turns a ``cdi-walk`` JSONL file (``docs/transitions.md``) into
  pddl-plus-parser trajectory files, one per episode::

      (
      (:init (clear b2) (handempty) (on b2 b1) ...)
      (operator: (unstack b2 b1))
      (:state (clear b1) (holding b2) ...)
      ...
      )

  This is the format ``pddl_plus_parser.lisp_parsers.TrajectoryParser`` reads (and what AMLGym's
  SAM adapter produces from its own traces): the first state is labelled ``:init``, each step is
  ``(operator: (NAME ARGS...))`` followed by ``(:state ...)``; atoms are written as in the JSONL
  (lower case, as ``cdi-walk`` writes them); numeric fluents as ``(= (f a b) 3)``.

- **Runner** (``python sam_adapter.py learn ...``), run with the separate venv's interpreter
  (``/tmp/probe/bin/python``) in a subprocess, so that cdi's environment never imports SAM. It
  parses the true domain with ``DomainParser(partial_parsing=True)`` (types, predicates and action
  signatures, no preconditions or effects: SAM's standard input, as in AMLGym), parses the
  trajectories with ``TrajectoryParser(partial_domain)`` (no problem file: objects are deduced from
  the initial state, as AMLGym does), runs ``SAMLearner`` or ``NumericSAMLearner``, writes
  ``learned_model.to_pddl()`` and prints one JSON line with the timings.

Nothing here is part of ``cdi_plan``; n-sam is not a dependency of cdi.
"""

from __future__ import annotations

import argparse
import json
import re
import sys
import time
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any

DEFAULT_PYTHON = "/tmp/probe/bin/python"

_FUNCTIONAL = re.compile(r"^\s*([^\s(),]+)\s*(?:\((.*)\))?\s*$")


def atom_sexpr(key: str) -> str:
    """``"(on a b)"`` or ``"on(a,b)"`` → ``"(on a b)"``."""
    key = key.strip()
    if key.startswith("("):
        return "(" + " ".join(key[1:-1].split()) + ")"
    m = _FUNCTIONAL.match(key)
    if m is None:
        raise ValueError(f"cannot read atom {key!r}")
    name, args = m.group(1), m.group(2)
    parts = [name] + ([a.strip() for a in args.split(",") if a.strip()] if args else [])
    return "(" + " ".join(parts) + ")"


def _number(value: Any) -> str:
    if isinstance(value, bool):
        raise TypeError("not a number")
    return repr(value) if isinstance(value, float) else str(value)


def state_sexpr(state: Mapping[str, Any] | list[str]) -> str:
    """The body of a trajectory state: true atoms, then ``(= (f ...) v)`` for numeric fluents."""
    if isinstance(state, list):
        items = {k: True for k in state}
    else:
        items = state
    atoms: list[str] = []
    fluents: list[str] = []
    for key, value in items.items():
        if value is True:
            atoms.append(atom_sexpr(key))
        elif value is False or value is None:
            continue
        else:
            fluents.append(f"(= {atom_sexpr(key)} {_number(value)})")
    return " ".join(sorted(atoms) + sorted(fluents))


def _episodes(path: Path) -> Iterator[list[dict[str, Any]]]:
    """Group the JSONL lines into runs of one episode whose states chain (``s'_i == s_{i+1}``)."""
    current: list[dict[str, Any]] = []
    last_episode: object = object()
    with path.open(encoding="utf-8") as stream:
        for line in stream:
            if not line.strip():
                continue
            rec = json.loads(line)
            if "action" not in rec or rec.get("success", True) is False:
                raise ValueError(f"{path}: SAM needs labelled, successful transitions")
            episode = rec.get("episode")
            chained = bool(current) and state_sexpr(current[-1]["next_state"]) == state_sexpr(
                rec["state"]
            )
            if current and (episode != last_episode or not chained):
                yield current
                current = []
            current.append(rec)
            last_episode = episode
    if current:
        yield current


def jsonl_to_trajectories(jsonl: str | Path, out_dir: str | Path) -> tuple[list[Path], int]:
    """Write one pddl-plus-parser trajectory file per episode of ``jsonl`` into ``out_dir``.

    Returns the files (in episode order) and the number of transitions written. An episode is
    also split where a line's state is not the previous line's next state (the trajectory format
    can only say "the next state is the state the next action starts from").
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    files: list[Path] = []
    count = 0
    for i, episode in enumerate(_episodes(Path(jsonl))):
        parts = ["(", f"(:init {state_sexpr(episode[0]['state'])})"]
        for rec in episode:
            parts.append(f"(operator: {atom_sexpr(rec['action'])})")
            parts.append(f"(:state {state_sexpr(rec['next_state'])})")
            count += 1
        parts.append(")")
        path = out / f"{i:04d}.trajectory"
        path.write_text("\n".join(parts) + "\n", encoding="utf-8")
        files.append(path)
    return files, count


# ---------------------------------------------------------------------------------------------
# Runner: executed by /tmp/probe/bin/python, imports n-sam lazily.


def _learn(args: argparse.Namespace) -> dict[str, Any]:
    import logging
    import os

    # N-SAM's convex-hull learner reads this variable unconditionally (KeyError without it).
    os.environ.setdefault(
        "CONVEX_HULL_ERROR_PATH", str(Path(args.output).with_suffix(".convex_hull_errors.txt"))
    )
    logging.disable(logging.CRITICAL)  # SAM logs every predicate match at INFO
    t0 = time.perf_counter()
    from pddl_plus_parser.lisp_parsers import DomainParser, TrajectoryParser
    from sam_learning.learners import NumericSAMLearner, SAMLearner

    t_import = time.perf_counter() - t0
    t1 = time.perf_counter()
    partial = DomainParser(Path(args.domain), partial_parsing=True).parse_domain()
    observations = [TrajectoryParser(partial).parse_trajectory(Path(p)) for p in args.trajectories]
    t_parse = time.perf_counter() - t1
    n = sum(len(o.components) for o in observations)
    # SAM skips a step whose action repeats an object in its arguments ("not supported in SAM").
    duplicated = sum(
        len(c.grounded_action_call.parameters) != len(set(c.grounded_action_call.parameters))
        for o in observations
        for c in o.components
    )
    t2 = time.perf_counter()
    learner_cls = NumericSAMLearner if args.algorithm == "nsam" else SAMLearner
    learner = learner_cls(partial_domain=partial)
    model, report = learner.learn_action_model(observations)
    text = model.to_pddl()
    t_learn = time.perf_counter() - t2
    Path(args.output).write_text(text, encoding="utf-8")
    return {
        "algorithm": args.algorithm,
        "transitions": n,
        "skipped_duplicate_args": duplicated,
        "import_s": t_import,
        "parse_s": t_parse,
        "learn_s": t_learn,
        "report": {k: str(v) for k, v in report.items()},
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="cmd", required=True)
    learn = sub.add_parser("learn", help="learn a domain with SAM / N-SAM (n-sam's venv)")
    learn.add_argument("--domain", required=True, help="true domain (only signatures are used)")
    learn.add_argument("--output", required=True, help="learned domain file")
    learn.add_argument("--algorithm", choices=["sam", "nsam"], default="sam")
    learn.add_argument("trajectories", nargs="+")
    conv = sub.add_parser("convert", help="JSONL walk -> trajectory files (any Python)")
    conv.add_argument("jsonl")
    conv.add_argument("out_dir")
    args = parser.parse_args(argv)
    if args.cmd == "convert":
        files, n = jsonl_to_trajectories(args.jsonl, args.out_dir)
        print(json.dumps({"files": len(files), "transitions": n}))
        return 0
    print(json.dumps(_learn(args)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
