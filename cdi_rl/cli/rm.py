"""``cdi-rm``: build a reward machine from a plan, and show one.

``cdi-plan domain.pddl problem.pddl --json > plan.json`` then ``cdi-rm --from-plan plan.json -o
rm.json`` writes the plan's machine (``cdi_plan`` never imports ``cdi_rl``, so the planner's CLI
writes plans and this one turns them into machines). ``cdi-rm rm.json --dot`` (DOT on standard
output or ``-o``) or ``--png out.png`` (needs Graphviz's ``dot`` program) draws a machine. Exit
codes: 0 done, 1 Graphviz missing or failed, 2 bad input.
"""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import click

from cdi_plan.exceptions import InputError
from cdi_rl.rm.io import read_json, read_plan_json, to_dict, to_dot, write_json
from cdi_rl.rm.machine import RewardMachine

__all__ = ["main"]


@click.command(name="cdi-rm")
@click.argument("machine", type=click.Path(dir_okay=False, path_type=Path))
@click.option("--dot", "as_dot", is_flag=True, help="Write Graphviz DOT (the default).")
@click.option("--png", type=click.Path(dir_okay=False, path_type=Path), help="Render to PNG.")
@click.option(
    "-o", "--output", type=click.Path(dir_okay=False, path_type=Path), help="DOT (or JSON) file."
)
@click.option(
    "--from-plan",
    is_flag=True,
    help="MACHINE is a plan from 'cdi-plan --json': build its reward machine and write it as "
    "JSON (to -o, or standard output).",
)
def main(
    machine: Path, as_dot: bool, png: Path | None, output: Path | None, from_plan: bool
) -> None:
    """Draw the reward machine in MACHINE (a JSON file), or build one from a plan."""
    try:
        if from_plan:
            states, actions = read_plan_json(machine)
            built = RewardMachine.from_plan(states, actions)
            if output is None:
                click.echo(json.dumps(to_dict(built), indent=2))
            else:
                write_json(output, built)
            return
        rm = read_json(machine)
    except InputError as e:
        click.echo(f"cdi-rm: {e}", err=True)
        sys.exit(2)
    dot = to_dot(rm, machine.stem)
    if png is not None:
        _render_png(dot, png)
    if as_dot or png is None:
        if output is None:
            click.echo(dot, nl=False)
        else:
            output.write_text(dot, encoding="utf-8")


def _render_png(dot: str, png: Path) -> None:
    program = shutil.which("dot")
    if program is None:
        click.echo("cdi-rm: --png needs Graphviz's 'dot' program (apt install graphviz)", err=True)
        sys.exit(1)
    done = subprocess.run(
        [program, "-Tpng", "-o", str(png)], input=dot, text=True, capture_output=True, check=False
    )
    if done.returncode != 0:
        click.echo(f"cdi-rm: dot failed: {done.stderr.strip()}", err=True)
        sys.exit(1)


if __name__ == "__main__":  # pragma: no cover
    main()
