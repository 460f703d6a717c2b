"""``cdi-train``: learn a novelty's failed operator with SAC (+ curiosity, + reward machine).

::

    cdi-train --world tabletop --novelty locked --method bimodel --steps 50000 [--seed 0]
              [--config cfg.toml] [--out runs/locked-bimodel-s0] [--resume]

Exit status: 0 the run finished (its success rate is printed and in ``summary.json``), 2 bad
input (unknown method, novelty, config key; an existing run folder without ``--resume``).
``python -m cdi_rl.cli.train`` works without the console script.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

import click

from cdi_plan.exceptions import InputError
from cdi_rl.configs import METHODS, config_from_dict, load_config

__all__ = ["main"]


@click.command(context_settings={"help_option_names": ["-h", "--help"]})
@click.option("--world", default=None, help="World name (default: tabletop).")
@click.option("--novelty", default=None, help="Novelty whose failed operator is learned.")
@click.option("--method", type=click.Choice(METHODS), default=None, help="Learning method.")
@click.option("--steps", type=int, default=None, help="Env steps in all.")
@click.option("--seed", type=int, default=None, help="Seed of SAC, the ICM and the env.")
@click.option(
    "--config", "config_path", type=click.Path(dir_okay=False), default=None,
    help="TOML file with [task], [sac], [icm], [rewards], [eval] sections.",
)  # fmt: skip
@click.option("--out", type=click.Path(file_okay=False), default=None, help="Run folder.")
@click.option("--resume", is_flag=True, help="Continue the run in --out from its checkpoint.")
@click.option("--progress/--no-progress", default=True, help="Progress bar on stderr.")
@click.option("--tensorboard/--no-tensorboard", default=True, help="TensorBoard if installed.")
def main(
    world: str | None,
    novelty: str | None,
    method: str | None,
    steps: int | None,
    seed: int | None,
    config_path: str | None,
    out: str | None,
    resume: bool,
    progress: bool,
    tensorboard: bool,
) -> None:
    """Train a policy for the operator a novelty breaks, starting in its failure state."""
    overrides: dict[str, Any] = {
        "world": world, "novelty": novelty, "method": method, "steps": steps, "seed": seed
    }  # fmt: skip
    try:
        if (
            resume
            and out is not None
            and config_path is None
            and (Path(out) / "config.toml").exists()
        ):
            config_path = str(Path(out) / "config.toml")
        if config_path is not None:
            config = load_config(config_path, **overrides)
        else:
            config = config_from_dict({}, **overrides)
        run = Path(out) if out else _default_out(config.task.novelty, config.method, config.seed)
        from cdi_rl.learning.train import train  # torch and SB3 load only here

        result = train(
            config, run, resume=resume, progress=sys.stderr if progress else None,
            tensorboard=tensorboard,
        )  # fmt: skip
    except InputError as e:
        click.echo(f"cdi-train: error: {e}", err=True)
        sys.exit(2)
    resumed = "" if result.resumed_from is None else f" (resumed from step {result.resumed_from})"
    click.echo(
        f"{config.method} on {config.task.novelty}: {result.steps} steps{resumed}, "
        f"success rate {result.success_rate:.2f}; run folder {result.out}"
    )


def _default_out(novelty: str, method: str, seed: int) -> Path:
    return Path("runs") / f"{novelty}-{method}-s{seed}"


if __name__ == "__main__":  # pragma: no cover
    main()
