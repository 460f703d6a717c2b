"""``cdi-experiment``: run a grid of methods x novelties x seeds and report the paper's metrics.

::

    cdi-experiment experiments/small.toml [--out DIR] [--backend local|ray] [--workers N]
                   [--address ADDR] [--reference METHOD] [--dry-run | --report-only]

Runs go to ``DIR/<world>/<novelty>/<method>/s<seed>/`` (default ``DIR``: ``runs/<name>``);
finished ones are not re-run, interrupted ones resume from their checkpoint. At the end
``DIR/results.csv``, ``DIR/summary.md``, ``DIR/km.csv``, ``DIR/curves.png`` and ``DIR/km.png``
are written from every finished run (the tests compare ``--reference``, default ``bimodel``,
with every other method); ``--report-only`` writes them from the runs finished so far and runs
nothing. Pending runs
start seed by seed (every world x novelty x method of the first seed, then the next seed), so a
grid stopped part-way has the same seeds in every cell. A line on standard error reports each
run as it ends.
"""

from __future__ import annotations

from pathlib import Path

import click

from cdi_plan.cli.common import NO_RESULT, Failure, command, on_interrupt
from cdi_plan.io.files import write_text_atomic
from cdi_rl.cli.options import dependency_failure, nonempty
from cdi_rl.experiments.backends import BACKENDS, run_specs
from cdi_rl.experiments.cells import reference_method
from cdi_rl.experiments.grid import Experiment, load_experiment
from cdi_rl.experiments.report import write_report
from cdi_rl.experiments.runs import (
    Outcome,
    RunFailure,
    RunResult,
    check_folder,
    read_result,
    run_status,
)
from cdi_rl.experiments.spec import RunSpec
from cdi_rl.learning.run_folder import ADAPT_MARKS, TRAIN_MARKS, holds_run

__all__ = ["main", "pending_runs"]


_EXIT = (
    "0 every run finished; 1 some run failed (DIR/failures.log has the tracebacks); 2 bad "
    "input (the file, a key, a name; a missing optional dependency); 130 interrupted (run the "
    "same command again to resume); 143 terminated (likewise)."
)


@command("cdi-experiment", exit_status=_EXIT)
@click.argument("experiment", type=click.Path(dir_okay=False))
@click.option("--out", type=click.Path(file_okay=False), default=None, callback=nonempty,
              help="Output folder (default: runs/NAME).")  # fmt: skip
@click.option("--backend", type=click.Choice(BACKENDS), default="local",
              help="local processes, or Ray tasks.")  # fmt: skip
@click.option("--workers", type=click.IntRange(min=1), default=None,
              help="Parallel runs (default: the usable cores).")  # fmt: skip
@click.option("--address", default=None, help="Ray cluster address (default: RAY_ADDRESS).")
@click.option("--reference", default=None, metavar="METHOD",
              help="The method the report tests against the others (default: bimodel if in "
                   "the grid, else its first method).")  # fmt: skip
@click.option("--dry-run", is_flag=True, help="List the runs and their state; run nothing.")
@click.option("--report-only", is_flag=True,
              help="Write the report of the runs finished so far; run nothing.")  # fmt: skip
def main(
    experiment: str,
    out: str | None,
    backend: str,
    workers: int | None,
    address: str | None,
    reference: str | None,
    dry_run: bool,
    report_only: bool,
) -> int | None:
    """Run the grid of EXPERIMENT (a TOML file) and write results.csv, summary.md, curves.png."""
    exp = load_experiment(experiment)
    ref = reference_method(exp, reference)  # a bad name fails before anything runs
    root = Path(out) if out else Path("runs") / exp.name
    if dry_run:
        _list(exp, root)
        return None
    if holds_run(root, (*TRAIN_MARKS, *ADAPT_MARKS)):  # its report files would mix with it
        raise Failure(
            f"{root}: the folder holds a cdi-train or cdi-adapt run, not an experiment: choose "
            "another --out"
        )
    with on_interrupt(lambda: "run the same command again to resume"):
        try:
            failures = [] if report_only else _run(exp, root, backend, workers, address)
            results = [r for r in (read_result(s, root) for s in exp.runs) if r is not None]
            paths = write_report(exp, results, root, ref)
        except ImportError as e:
            raise dependency_failure(e) from None
    click.echo(f"{len(results)} of {len(exp.runs)} runs finished; wrote "
               + ", ".join(str(p) for p in paths))  # fmt: skip
    if failures:
        click.echo(f"cdi-experiment: {len(failures)} run(s) failed; see {root / 'failures.log'}",
                   err=True)  # fmt: skip
        return NO_RESULT
    return None


def _list(exp: Experiment, root: Path) -> None:
    states = [run_status(s, root) for s in exp.runs]
    for spec, state in zip(exp.runs, states, strict=True):
        click.echo(f"{state:6}  {spec.label()}  ({spec.folder(root)})")
    counts = {k: states.count(k) for k in ("done", "resume", "new")}
    click.echo(f"{len(exp.runs)} runs: {counts['done']} done, {counts['resume']} to resume, "
               f"{counts['new']} new; budget {exp.budget:,} steps each")  # fmt: skip


def pending_runs(exp: Experiment, root: Path) -> list[RunSpec]:
    """Return the runs not finished under ``root``, seed by seed (grid order within a seed)."""
    todo = [s for s in exp.runs if run_status(s, root) != "done"]
    return sorted(todo, key=lambda s: exp.seeds.index(s.seed))  # a stable sort


def _run(
    exp: Experiment, root: Path, backend: str, workers: int | None, address: str | None
) -> list[RunFailure]:
    todo = pending_runs(exp, root)
    for s in exp.runs:  # a folder of another grid is refused before anything runs
        check_folder(s, root)
    count = [0]

    def report(outcome: Outcome) -> None:
        count[0] += 1
        label = outcome.spec.label()
        if isinstance(outcome, RunResult):
            t = "≥ budget" if outcome.t_adapt is None else f"{outcome.t_adapt:,}"
            text = f"T_adapt {t}, SR_post {outcome.sr_post:.2f} ({outcome.wall_s:.0f} s)"
        else:
            text = f"failed: {outcome.message}"
        click.echo(f"[{count[0]}/{len(todo)}] {label}: {text}", err=True)

    click.echo(f"{len(exp.runs) - len(todo)} of {len(exp.runs)} runs already done; "
               f"running {len(todo)} on {backend}", err=True)  # fmt: skip
    outcomes = run_specs(
        todo, root, backend=backend, workers=workers, address=address, on_done=report
    ) if todo else []  # fmt: skip
    failures = [o for o in outcomes if isinstance(o, RunFailure)]
    if failures:
        root.mkdir(parents=True, exist_ok=True)
        text = "\n".join(f"== {f.spec.label()}: {f.message}\n{f.detail}" for f in failures)
        write_text_atomic(root / "failures.log", text + "\n")
    return failures


if __name__ == "__main__":  # pragma: no cover
    main()
