"""``cdi-train``: learn a novelty's failed operator with SAC (+ curiosity, + reward machine).

::

    cdi-train --world tabletop --novelty locked --method bimodel --steps 50000 [--seed 0]
              [--config cfg.toml] [--out runs/locked-bimodel-s0] [--resume] [--no-progress]

Options, the config file and the run folder are checked before torch and SB3 load. ``--resume``
continues the run in ``--out`` from its checkpoint (from scratch when it was stopped before its
first one) with the configuration saved there; Ctrl-C writes a checkpoint before it stops.
``python -m cdi_rl.cli.train`` works without the console script.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Any

import click

from cdi_plan.cli.common import Failure, command, on_interrupt, progress_option
from cdi_rl.cli.options import (
    SEED,
    STEPS,
    check_pickplace,
    config_option,
    dependency_failure,
    given,
    nonempty,
    progress_stream,
    read_config,
    refuse_earlier_run,
    resumable,
)
from cdi_rl.configs import METHODS, TrainConfig, config_to_dict
from cdi_rl.learning.run_folder import TRAIN_MARKS, checkpoint_step, find_checkpoint, holds_run

__all__ = ["main"]

_EXIT = (
    "0 the run finished (its success rate is printed and in summary.json); 2 bad input (an "
    "unknown world, novelty or method; a config key or value; a run folder that holds a run "
    "without --resume, or none with it; a missing dependency); 130 interrupted (a checkpoint "
    "was written: go on with --resume); 143 terminated (likewise)."
)
_DEFAULT = TrainConfig()


@command("cdi-train", exit_status=_EXIT)
@click.option("--world", default=_DEFAULT.task.world, help="World name.")
@click.option("--novelty", default=_DEFAULT.task.novelty,
              help="Novelty whose failed operator is learned.")  # fmt: skip
@click.option("--method", type=click.Choice(METHODS), default=_DEFAULT.method,
              help="Learning method.")  # fmt: skip
@click.option("--steps", type=STEPS, default=_DEFAULT.steps, help="Env steps in all.")
@click.option("--seed", type=SEED, default=_DEFAULT.seed, help="Seed of SAC, the ICM and the env.")
@config_option("[task], [sac], [icm], [rewards], [eval]")
@click.option("--out", type=click.Path(file_okay=False), default=None, callback=nonempty,
              help="Run folder (default: runs/NOVELTY-METHOD-sSEED).")  # fmt: skip
@click.option("--resume", is_flag=True,
              help="Continue the run in --out (its config.toml) from its checkpoint.")  # fmt: skip
@progress_option
@click.option("--tensorboard/--no-tensorboard", default=True, help="TensorBoard if installed.")
def main(
    world: str,
    novelty: str,
    method: str,
    steps: int,
    seed: int,
    config_path: str | None,
    out: str | None,
    resume: bool,
    no_progress: bool,
    tensorboard: bool,
) -> None:
    """Train a policy for the operator a novelty breaks, starting in its failure state.

    An option not given takes the value of the --config file, else its default.
    """
    overrides = given(world=world, novelty=novelty, method=method, steps=steps, seed=seed)
    if resume:
        config, run = _resumed(out, config_path, overrides)
    else:
        config = read_config(config_path, overrides)
        run = Path(out) if out else _default_out(config)
        refuse_earlier_run(run, TRAIN_MARKS, "go on with --resume")
    check_pickplace(config.task)
    with on_interrupt(lambda: _how_to_go_on(run)):
        try:
            from cdi_rl.learning.train import train  # torch and SB3 load here

            result = train(
                config, run, resume=resume, progress=progress_stream(no_progress),
                tensorboard=tensorboard,
            )  # fmt: skip
        except ImportError as e:
            raise dependency_failure(e) from None
    resumed = "" if result.resumed_from is None else f" (resumed from step {result.resumed_from})"
    click.echo(
        f"{config.method} on {config.task.novelty}: {result.steps} steps{resumed}, "
        f"success rate {result.success_rate:.2f}; run folder {result.out}"
    )


def _how_to_go_on(run: Path) -> str:
    """Return what a stopped run left in ``run``, and the command that goes on with it."""
    again = f"cdi-train --resume --out {run}"
    if not holds_run(run, TRAIN_MARKS):
        return "the run had not started"
    checkpoint = find_checkpoint(run)
    if checkpoint is None:
        return f"no checkpoint yet: {again} starts the run again"
    step = checkpoint_step(checkpoint)
    at = "" if step is None else f" at step {step}"
    return f"checkpoint{at} in {checkpoint}; go on with: {again}"


def _default_out(config: TrainConfig) -> Path:
    return Path("runs") / f"{config.task.novelty}-{config.method}-s{config.seed}"


def _resumed(
    out: str | None, config_path: str | None, overrides: dict[str, Any]
) -> tuple[TrainConfig, Path]:
    """Return the configuration and folder of the run to resume.

    The saved ``config.toml`` is the configuration; options and ``--config`` may repeat it,
    and change ``steps`` only.

    :raises Failure: there is no run to resume, or the options change it.
    """
    run = Path(out) if out else _default_out(read_config(config_path, overrides))
    saved_path = resumable(run)
    saved = read_config(str(saved_path), {})
    config = read_config(config_path or str(saved_path), overrides)
    changed = _changes(saved, replace(config, steps=saved.steps))
    if changed:
        raise Failure(
            f"{run}: --resume continues the saved run, whose {changed[0]} is "
            f"{changed[1]!r}, not {changed[2]!r}: only --steps may change"
        )
    return config, run


def _changes(saved: TrainConfig, given: TrainConfig) -> tuple[str, Any, Any] | None:
    """Return the first key whose value differs, with both values; ``None``: none."""
    a, b = config_to_dict(saved), config_to_dict(given)
    for key in a:
        if isinstance(a[key], dict):
            for sub in a[key]:
                if a[key][sub] != b[key][sub]:
                    return f"{key}.{sub}", a[key][sub], b[key][sub]
        elif a[key] != b[key]:
            return key, a[key], b[key]
    return None


if __name__ == "__main__":  # pragma: no cover
    main()
