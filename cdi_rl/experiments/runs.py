"""One run of a grid: its folder, its state (done, to resume, new) and its execution.

A finished run has ``result.json`` in its folder (written last, atomically): the run's key, its
evaluation rows, ``T_adapt``, ``SR_post`` and wall time (the metrics are recomputed from the
rows when read). :func:`execute` skips such a run,
resumes one whose folder holds a checkpoint (``checkpoint/state.pt``), and starts any other
afresh (removing what an interrupted run left). A folder whose ``config.toml`` differs from the
run's configuration (but for the budget: an interrupted run may be resumed to a larger one)
is refused. The same :func:`execute` runs in every backend.
"""

from __future__ import annotations

import dataclasses
import json
import os
import shutil
import time
import traceback
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

from cdi_plan.exceptions import CdiError, InputError
from cdi_rl.configs import load_config
from cdi_rl.experiments.methods import Method
from cdi_rl.experiments.metrics import sr_post, t_adapt
from cdi_rl.experiments.spec import RunSpec
from cdi_rl.learning.eval_log import Row
from cdi_rl.learning.run_folder import find_checkpoint

__all__ = [
    "RESULT_FILE",
    "RunFailure",
    "RunResult",
    "check_folder",
    "execute",
    "read_result",
    "run_status",
    "write_result",
]

RESULT_FILE = "result.json"
"""The file that marks a finished run."""
Status = Literal["done", "resume", "new"]


@dataclass(frozen=True, slots=True)
class RunResult:
    """A finished run.

    :ivar spec: the run.
    :ivar rows: its evaluations, in step order.
    :ivar t_adapt: the first step with success ``>= spec.threshold``, ``None`` if censored
        (none within ``spec.budget``).
    :ivar sr_post: the last evaluation's success rate (within ``spec.budget``).
    :ivar steps: the last evaluation's step.
    :ivar wall_s: seconds the run's last sitting took.
    :ivar out: the run folder.
    """

    spec: RunSpec
    rows: tuple[Row, ...]
    t_adapt: int | None
    sr_post: float
    steps: int
    wall_s: float
    out: Path


@dataclass(frozen=True, slots=True)
class RunFailure:
    """A run that raised.

    :ivar spec: the run.
    :ivar message: ``Type: message`` of the exception.
    :ivar detail: the traceback, for a log.
    """

    spec: RunSpec
    message: str
    detail: str = ""


Outcome = RunResult | RunFailure


def run_status(spec: RunSpec, root: str | Path) -> Status:
    """Return ``"done"``, ``"resume"`` (a checkpoint is there) or ``"new"``."""
    out = spec.folder(root)
    if (out / RESULT_FILE).is_file():
        return "done"
    if find_checkpoint(out) is not None:
        return "resume"
    return "new"


def execute(spec: RunSpec, root: str | Path, method: Method) -> Outcome:
    """Run ``spec`` with ``method`` under ``root`` unless it is done; never raises.

    :return: the result, or a :class:`RunFailure` naming the exception.
    """
    try:
        return _execute(spec, Path(root), method)
    except Exception as e:  # a failed run must not stop the others
        return RunFailure(spec, f"{type(e).__name__}: {e}", traceback.format_exc())


def _execute(spec: RunSpec, root: Path, method: Method) -> RunResult:
    out = spec.folder(root)
    _check_config(spec, out)
    done = read_result(spec, root)
    if done is not None:
        return done
    if run_status(spec, root) == "new" and out.exists():
        shutil.rmtree(out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    rows = sorted(method.run(spec, out), key=lambda r: r["step"])
    wall = time.perf_counter() - t0
    result = _result(spec, rows, int(rows[-1]["step"]) if rows else 0, wall, out)
    write_result(result)
    return result


def check_folder(spec: RunSpec, root: str | Path) -> None:
    """Refuse a run folder holding another run (config or result of another grid).

    :raises InputError: the folder's ``config.toml`` or ``result.json`` is not this run's.
    """
    _check_config(spec, spec.folder(root))
    read_result(spec, root)


def _check_config(spec: RunSpec, out: Path) -> None:
    path = out / "config.toml"
    if not path.is_file():
        return
    try:
        saved = load_config(path)
    except CdiError:
        saved = None
    if saved is None or dataclasses.replace(saved, steps=spec.budget) != spec.config:
        raise InputError(
            f"{out} holds a run with another configuration; remove it or choose another --out"
        )


def result_data(result: RunResult) -> dict[str, Any]:
    """Return the JSON content of ``result.json``."""
    s = result.spec
    return {
        "world": s.world,
        "novelty": s.novelty,
        "method": s.method,
        "seed": s.seed,
        "budget": s.budget,
        "threshold": s.threshold,
        "t_adapt": result.t_adapt,
        "sr_post": result.sr_post,
        "steps": result.steps,
        "wall_s": round(result.wall_s, 3),
        "rows": list(result.rows),
    }


def write_result(result: RunResult) -> None:
    """Write ``result.json`` atomically (a temporary file renamed)."""
    path = result.out / RESULT_FILE
    tmp = path.with_name(path.name + f".{os.getpid()}.tmp")
    tmp.write_text(json.dumps(result_data(result), indent=1) + "\n", encoding="utf-8")
    tmp.replace(path)


def read_result(spec: RunSpec, root: str | Path) -> RunResult | None:
    """Return the finished result of ``spec`` under ``root``, or ``None`` if not finished.

    :raises InputError: ``result.json`` is unreadable or belongs to another run.
    """
    out = spec.folder(root)
    path = out / RESULT_FILE
    if not path.is_file():
        return None
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
        key = (data["world"], data["novelty"], data["method"], data["seed"])
        budget, rows = data["budget"], [dict(r) for r in data["rows"]]
    except (OSError, ValueError, KeyError, TypeError) as e:
        message = f"unreadable result: {e}; remove the file to re-run"
        raise InputError(message, path=str(path)) from e
    if key != spec.key or budget != spec.budget:
        raise InputError(
            f"holds another run ({'/'.join(map(str, key))}, budget {budget}); "
            "remove the folder or choose another --out", path=str(path),
        )  # fmt: skip
    return _result(spec, rows, int(data["steps"]), float(data["wall_s"]), out)


def _result(spec: RunSpec, rows: list[Row], steps: int, wall_s: float, out: Path) -> RunResult:
    """Return the result of ``rows``, its metrics computed over the evaluations in the budget."""
    return RunResult(
        spec, tuple(rows), t_adapt(rows, spec.threshold, spec.budget), sr_post(rows, spec.budget),
        steps, wall_s, out,
    )  # fmt: skip
