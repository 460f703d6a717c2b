"""``cdi-rm``: build a reward machine from a plan, and show one.

::

    cdi-rm MACHINE.json [-o FILE] [--dot] [--png FILE]
    cdi-rm --from-plan PLAN.json [-o FILE] [--dot] [--png FILE]

``cdi-plan domain.pddl problem.pddl --json > plan.json`` then ``cdi-rm --from-plan plan.json -o
rm.json`` writes the plan's machine as JSON (``cdi_plan`` never imports ``cdi_rl``, so the
planner's CLI writes plans and this one turns them into machines). ``cdi-rm rm.json`` writes a
machine as Graphviz DOT; ``--png out.png`` draws it (needs Graphviz's ``dot`` program). What is
written goes to ``-o`` (``-``, the default: standard output), atomically; an output that is an
input, a folder or a device is refused.
"""

from __future__ import annotations

import json
import shutil
import subprocess
from pathlib import Path

import click

from cdi_plan.cli.common import NO_RESULT, check_outputs, command, write_output
from cdi_plan.io.files import atomic_output
from cdi_rl.rm.io import read_json, read_plan_json, to_dict, to_dot
from cdi_rl.rm.machine import RewardMachine

__all__ = ["main"]

_EXIT = "0 done; 1 Graphviz's dot is missing or failed; 2 bad input; 130 interrupted."


@command("cdi-rm", exit_status=_EXIT)
@click.argument("machine", type=click.Path(dir_okay=False))
@click.option(
    "-o", "--output", default="-", metavar="FILE",
    help="Where to write the DOT text (or the JSON machine of --from-plan); '-': standard "
    "output.",
)  # fmt: skip
@click.option(
    "--dot", "as_dot", is_flag=True,
    help="Write DOT: the default for a machine; with --from-plan, DOT instead of the JSON "
    "machine; with --png, DOT as well.",
)  # fmt: skip
@click.option("--png", default=None, metavar="FILE",
              help="Also draw the machine to this PNG file ('-': standard output).")  # fmt: skip
@click.option(
    "--from-plan", is_flag=True,
    help="MACHINE is a plan from 'cdi-plan --json': build its reward machine.",
)  # fmt: skip
def main(machine: str, output: str, as_dot: bool, png: str | None, from_plan: bool) -> int | None:
    """Draw the reward machine in MACHINE (a JSON file), or build one from a plan."""
    outputs = {"-o": output if as_dot or from_plan or png is None else None, "--png": png}
    check_outputs(outputs, [machine])
    if from_plan:
        states, actions = read_plan_json(machine)
        rm = RewardMachine.from_plan(states, actions)
    else:
        rm = read_json(machine)
    dot = to_dot(rm, Path(machine).stem)
    if png is not None:
        picture = _render_png(dot)
        if picture is None:
            return NO_RESULT
        _write_bytes(png, picture)
    if from_plan and not as_dot:
        write_output(output, json.dumps(to_dict(rm), indent=2) + "\n")
    elif as_dot or png is None:
        write_output(output, dot)
    return None


def _write_bytes(path: str, data: bytes) -> None:
    if path == "-":
        click.get_binary_stream("stdout").write(data)
        return
    with atomic_output(path) as f:
        f.buffer.write(data)


def _render_png(dot: str) -> bytes | None:
    """Return the PNG Graphviz draws of ``dot``; ``None`` (after one line) when it cannot."""
    program = shutil.which("dot")
    if program is None:
        click.echo("cdi-rm: --png needs Graphviz's 'dot' program (apt install graphviz)", err=True)
        return None
    done = subprocess.run(
        [program, "-Tpng"], input=dot.encode("utf-8"), capture_output=True, check=False
    )
    if done.returncode != 0 or not done.stdout:
        why = " ".join(done.stderr.decode("utf-8", "replace").split()) or "no picture"
        click.echo(f"cdi-rm: Graphviz's dot failed: {why}", err=True)
        return None
    return done.stdout


if __name__ == "__main__":  # pragma: no cover
    main()
