"""The files of a hybrid run: one folder per CDI run, ``cdi-<n>/``, under the run's folder.

::

    cdi-<n>/
      eval.csv             the evaluation rows (kept up to date while learning)
      transitions.jsonl    T_k: the symbolic transitions experienced (cdi-learn-ops reads it)
      imaginary.pddl       sigma_im at the end
      machine.json         the last imaginary plan's reward machine
      discovery.json       o_f, s_f, β, the imagined plan, the log, hypotheses, o_discovery
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path
from typing import IO

from cdi_plan.domain import Domain
from cdi_plan.io.pddl_write import domain_to_text
from cdi_rl.cdi.knowledge import goal_to_json
from cdi_rl.cdi.observe import LiveCurve, Observer, Observers, ProgressLine, TransitionLog
from cdi_rl.cdi.values import Discovery, StretchIPT
from cdi_rl.learning.eval_log import write_rows
from cdi_rl.rm.io import write_json

__all__ = ["RunFiles"]


class RunFiles:
    """Where a hybrid run keeps its CDI runs' files.

    :param out: the run's folder (``cdi-<n>/`` are made under it), or ``None`` for no files.
    :param progress: a stream for the live display, or ``None``.
    """

    def __init__(self, out: Path | None, progress: IO[str] | None = None) -> None:
        self.out, self.progress = out, progress

    def folder(self, n: int) -> Path | None:
        """Return CDI run ``n``'s folder (``None`` without files)."""
        return None if self.out is None else self.out / f"cdi-{n}"

    def observer(self, n: int) -> Observer | None:
        """Start CDI run ``n``'s folder afresh; return what reports into it."""
        parts: list[Observer] = []
        if self.progress is not None:
            parts.append(ProgressLine(self.progress))
        folder = self.folder(n)
        if folder is not None:
            if folder.exists():
                shutil.rmtree(folder)
            folder.mkdir(parents=True)
            (folder / "transitions.jsonl").touch()
            parts += [LiveCurve(folder / "eval.csv"), TransitionLog(folder / "transitions.jsonl")]
        return Observers(*parts) if parts else None

    def write_discovery(self, n: int, ipt: StretchIPT, d: Discovery) -> None:
        """Write CDI run ``n``'s outcome: rows, ``sigma_im``, machine and ``discovery.json``."""
        folder = self.folder(n)
        if folder is None:
            return
        write_rows(folder / "eval.csv", d.rows)
        d.imaginary.write(folder / "imaginary.pddl")
        write_json(folder / "machine.json", d.plan.machine)
        info: dict[str, object] = {
            "failed": str(ipt.failed),
            "status": ipt.status,
            "failure_state": sorted(map(str, ipt.start.facts)),
            "beta": goal_to_json(ipt.goal),
            "found": d.found,
            "steps": d.steps,
            "success_rate": d.success_rate,
            "imaginary_plan": [str(a) for a in d.plan.steps],
            "log": list(d.log),
            "hypotheses": [
                {
                    "literal": ("" if h.literal[1] else "not ") + str(h.literal[0]),
                    "confirmed": h.confirmed,
                }
                for h in d.imaginary.hypotheses()
            ],
        }
        for key, op in (("operator", d.operator), ("repair", d.repair)):
            if op is not None:
                info[key] = domain_to_text(Domain("discovered", (), (), (), (), (op,)))
        (folder / "discovery.json").write_text(json.dumps(info, indent=1) + "\n", "utf-8")
