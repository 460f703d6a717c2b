"""``cdi-adapt``: plan, fail, imagine, learn, and finish the task under novelties.

::

    cdi-adapt [--world tabletop] [--novelty locked[,lightoff,...]] [--method bimodel]
              [--steps 100000] [--seed 0] [--episode 0] [--config cfg.toml] [--out DIR]
              [--overwrite] [--knowledge DIR] [--reset-knowledge] [--no-progress]

Runs :func:`cdi_rl.cdi.adapt.adapt`: under each novelty (comma-separated: injected one after
another, the knowledge kept unless ``--reset-knowledge``) the hybrid agent plans the task,
detects the failed operator, runs Curiosity-Driven Imagination, executes the discovered operator,
finishes the task, then runs the same episode again with learning off. ``--knowledge DIR``
starts from a knowledge folder an earlier run wrote (``OUT/<novelty>/knowledge``).

Options, the config file, the world and novelty names and the run folder are checked before
torch, SB3 and unified-planning load. A folder holding an earlier run is refused unless
``--overwrite`` (a CDI run cannot be resumed part-way).
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import click

from cdi_plan.cli.common import NO_RESULT, OK, Failure, command, on_interrupt, progress_option
from cdi_rl.cli.options import (
    SEED,
    STEPS,
    check_worlds,
    config_option,
    dependency_failure,
    given,
    nonempty,
    progress_stream,
    read_config,
    refuse_earlier_run,
)
from cdi_rl.configs import CDI_METHODS, TrainConfig
from cdi_rl.learning.run_folder import ADAPT_MARKS

if TYPE_CHECKING:
    from cdi_rl.cdi.adapt import AdaptReport

__all__ = ["main"]

_EXIT = (
    "0 the task was completed under every novelty; 1 it was not (the reason is printed, e.g. "
    "no operator discovered within the budget, or β unreachable even in imagination: the "
    "imaginary domain is in the run folder); 2 bad input (an unknown world, novelty or method; "
    "a config key or value; an earlier run in --out without --overwrite; an unreadable "
    "knowledge folder; no Java for the planner; a missing dependency); 130 interrupted; 143 "
    "terminated."
)
_DEFAULT = TrainConfig()
_BUDGET = 100_000


@command("cdi-adapt", exit_status=_EXIT)
@click.option("--world", default=_DEFAULT.task.world, help="World name.")
@click.option("--novelty", default=_DEFAULT.task.novelty,
              help="Novelty, or several joined by commas (injected in turn).")  # fmt: skip
@click.option("--method", type=click.Choice(CDI_METHODS), default=_DEFAULT.method,
              help="Reward preset.")  # fmt: skip
@click.option("--steps", type=STEPS, default=_BUDGET, help="Env-step budget of each CDI run.")
@click.option("--seed", type=SEED, default=_DEFAULT.seed, help="Seed of SAC and the ICM.")
@click.option("--episode", type=SEED, default=_DEFAULT.task.failure_seed,
              help="The task episode's seed (failure seed).")  # fmt: skip
@config_option("[task], [sac], [icm], [rewards], [eval], [cdi]")
@click.option("--out", type=click.Path(file_okay=False), default=None, callback=nonempty,
              help="Run folder (default: runs/adapt-NOVELTIES).")  # fmt: skip
@click.option("--overwrite", is_flag=True, help="Replace an earlier run in --out.")
@click.option(
    "--knowledge", "knowledge_dir", type=click.Path(exists=True, file_okay=False), default=None,
    help="Start from this knowledge folder (written by an earlier run).",
)  # fmt: skip
@click.option("--reset-knowledge", is_flag=True, help="Base knowledge for every novelty.")
@click.option("--resume", is_flag=True, hidden=True)  # refused, with the reason and the way on
@progress_option
def main(
    world: str,
    novelty: str,
    method: str,
    steps: int,
    seed: int,
    episode: int,
    config_path: str | None,
    out: str | None,
    overwrite: bool,
    knowledge_dir: str | None,
    reset_knowledge: bool,
    resume: bool,
    no_progress: bool,
) -> int:
    """Adapt to novelties: discover the missing operator and the policy that executes it.

    An option not given takes the value of the --config file, else its default.
    """
    if resume:
        raise Failure(_NO_RESUME)
    options = given(world=world, method=method, steps=steps, seed=seed, novelty=novelty)
    names = [n.strip() for n in options.pop("novelty", "").split(",") if n.strip()]
    if names:
        options["novelty"] = names[0]
    elif "novelty" in given(novelty=novelty):
        raise Failure(f"--novelty {novelty!r} names no novelty")
    config = read_config(config_path, options, {"steps": _BUDGET})
    names = names or [config.task.novelty]
    check_worlds(config.task.world, names)
    run = Path(out) if out else Path("runs") / f"adapt-{'-'.join(names)}"
    if not overwrite:
        refuse_earlier_run(run, ADAPT_MARKS, "pass --overwrite")
    with on_interrupt(lambda: _how_to_go_on(run, names, reset_knowledge)):
        report = _adapt(config, run, names, knowledge_dir, reset_knowledge, no_progress,
                        given(episode=episode).get("episode"), overwrite)  # fmt: skip
    _print(report)
    click.echo(f"run folder {run}")
    return OK if report.success else NO_RESULT


def _adapt(
    config: TrainConfig,
    run: Path,
    names: list[str],
    knowledge_dir: str | None,
    reset_knowledge: bool,
    no_progress: bool,
    episode: int | None,
    overwrite: bool,
) -> AdaptReport:
    """Load the learning stack and the starting knowledge, and run :func:`adapt`."""
    try:  # torch, SB3 and unified-planning load here
        from cdi_rl.cdi.adapt import adapt
        from cdi_rl.cdi.knowledge import Knowledge
        from cdi_rl.envs.registry import load_world

        knowledge = None
        if knowledge_dir is not None:
            world_view = load_world(config.task.world, config.task.novelty)
            knowledge = Knowledge.load(Path(knowledge_dir), world_view.detector())
        return adapt(
            config, run, names, knowledge=knowledge, reset_between=reset_knowledge,
            progress=progress_stream(no_progress), seed=episode, overwrite=overwrite,
        )  # fmt: skip
    except ImportError as e:
        raise dependency_failure(e) from None


_NO_RESUME = (
    "--resume: a CDI run cannot be resumed part-way (the hybrid agent, the imaginary domain and "
    "the learner are not checkpointed, and T_adapt counts from the failure); go on from the "
    "knowledge of a finished novelty: cdi-adapt --knowledge OUT/NOVELTY/knowledge --novelty "
    "THE-REST --out NEW, or run again with --overwrite (docs/adapt.md)"
)


def _how_to_go_on(run: Path, names: list[str], reset_knowledge: bool) -> str:
    """Return what a stopped run left in ``run`` and how to go on from it."""
    done = [n for n in names if (run / n / "knowledge").is_dir()]  # saved once a novelty ends
    rest = names[len(done) :]
    if not done or not rest:
        return f"{run} holds an incomplete run: run it again with --overwrite"
    start = (
        "--reset-knowledge" if reset_knowledge else f"--knowledge {run / done[-1] / 'knowledge'}"
    )
    return (
        f"{run} holds the finished {', '.join(done)}; go on with: cdi-adapt {start} --novelty "
        f"{','.join(rest)} --out NEW"
    )


def _print(report: AdaptReport) -> None:
    for n in report.novelties:
        r = n.result
        d = r.discoveries[-1] if r.discoveries else None
        how = "with its knowledge, no learning" if d is None else (
            f"discovered {d.operator.name} in {d.steps} steps" if d.operator is not None
            else f"no operator discovered in {d.steps} steps"
        )  # fmt: skip
        plan = f"; imaginary plan: {d.plan.text()}" if d is not None else ""
        rerun = "" if n.rerun is None else (
            "; re-run without learning: " + ("success" if n.rerun.success else "FAILED")
        )  # fmt: skip
        status = "completed" if r.success else f"FAILED ({r.message})"
        click.echo(f"{n.novelty}: task {status}, {how}{plan}{rerun}")


if __name__ == "__main__":  # pragma: no cover
    main()
