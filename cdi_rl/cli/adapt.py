"""``cdi-adapt``: plan, fail, imagine, learn, and finish the task under novelties.

::

    cdi-adapt [--world tabletop] [--novelty locked[,lightoff,...]] [--method bimodel]
              [--steps 100000] [--seed 0] [--episode 0] [--config cfg.toml] [--out DIR]
              [--knowledge DIR] [--reset-knowledge] [--no-progress]

Runs :func:`cdi_rl.cdi.adapt.adapt`: under each novelty (comma-separated: injected one after
another, the knowledge kept unless ``--reset-knowledge``) the hybrid agent plans the task,
detects the failed operator, runs Curiosity-Driven Imagination, executes the discovered operator,
finishes the task, then runs the same episode again with learning off. ``--knowledge DIR``
starts from a knowledge folder an earlier run wrote (``OUT/<novelty>/knowledge``).

Exit status: 0 the task was completed under every novelty, 1 it was not (the reason is
printed, e.g. no operator discovered within the budget, or ``β`` unreachable even in
imagination: the imaginary domain is in the run folder), 2 bad input (unknown world, novelty,
method, config key; an unreadable knowledge folder; no Java for the planner).
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

import click

from cdi_plan.exceptions import CdiError, InputError
from cdi_rl.configs import METHODS, config_from_dict, load_config

__all__ = ["main"]


@click.command(context_settings={"help_option_names": ["-h", "--help"]})
@click.option("--world", default=None, help="World name (default: tabletop).")
@click.option(
    "--novelty", default=None,
    help="Novelty, or several separated by commas (injected one after another). Default: locked.",
)  # fmt: skip
@click.option("--method", type=click.Choice(METHODS), default=None, help="Reward preset.")
@click.option("--steps", type=int, default=None, help="Env-step budget of each CDI run.")
@click.option("--seed", type=int, default=None, help="Seed of SAC and the ICM.")
@click.option("--episode", type=int, default=None, help="The task episode's seed (failure seed).")
@click.option(
    "--config", "config_path", type=click.Path(dir_okay=False), default=None,
    help="TOML file with [task], [sac], [icm], [rewards], [eval], [cdi] sections.",
)  # fmt: skip
@click.option("--out", type=click.Path(file_okay=False), default=None, help="Run folder.")
@click.option(
    "--knowledge", "knowledge_dir", type=click.Path(file_okay=False), default=None,
    help="Start from this knowledge folder (written by an earlier run).",
)  # fmt: skip
@click.option("--reset-knowledge", is_flag=True, help="Base knowledge for every novelty.")
@click.option("--progress/--no-progress", default=True, help="Live display on stderr.")
def main(
    world: str | None,
    novelty: str | None,
    method: str | None,
    steps: int | None,
    seed: int | None,
    episode: int | None,
    config_path: str | None,
    out: str | None,
    knowledge_dir: str | None,
    reset_knowledge: bool,
    progress: bool,
) -> None:
    """Adapt to novelties: discover the missing operator and the policy that executes it."""
    names = [n.strip() for n in novelty.split(",") if n.strip()] if novelty else None
    overrides: dict[str, Any] = {
        "world": world, "method": method, "steps": steps, "seed": seed,
        "novelty": names[0] if names else None,
    }  # fmt: skip
    if steps is None and config_path is None:
        overrides["steps"] = 100_000
    try:
        if config_path is not None:
            config = load_config(config_path, **overrides)
        else:
            config = config_from_dict({}, **overrides)
        run = (
            Path(out) if out else Path("runs") / f"adapt-{'-'.join(names or [config.task.novelty])}"
        )
        from cdi_rl.cdi.adapt import adapt  # torch, SB3 and unified-planning load only here
        from cdi_rl.cdi.knowledge import Knowledge
        from cdi_rl.envs.registry import load_world

        knowledge = None
        if knowledge_dir is not None:
            world_view = load_world(config.task.world, config.task.novelty)
            knowledge = Knowledge.load(Path(knowledge_dir), world_view.detector())
        report = adapt(
            config, run, names, knowledge=knowledge, reset_between=reset_knowledge,
            progress=sys.stderr if progress else None, seed=episode,
        )  # fmt: skip
    except InputError as e:
        click.echo(f"cdi-adapt: error: {e}", err=True)
        sys.exit(2)
    except CdiError as e:
        click.echo(f"cdi-adapt: error: {e}", err=True)
        sys.exit(2)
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
    click.echo(f"run folder {run}")
    sys.exit(0 if report.success else 1)


if __name__ == "__main__":  # pragma: no cover
    main()
