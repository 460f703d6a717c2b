"""``cdi-world``: run episodes of a world with its base or oracle executors; print the trace.

::

    cdi-world [--world tabletop] [--novelty NAME] [--oracle] [--seed 0] [--episodes 1]
              [--render out.png] [--record t.jsonl [--labelled]] [--fluents] [--grid 1/100]

``--record`` and ``--render`` files are written atomically at the end (an earlier file is kept
until the run is over, and kept as it was when it fails or is interrupted).
"""

from __future__ import annotations

import contextlib
import tempfile
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path
from typing import IO, TYPE_CHECKING, Any, SupportsFloat

import click
import gymnasium as gym
import numpy as np

from cdi_plan.cli.common import Failure, check_outputs, command, progress, progress_option
from cdi_plan.exceptions import InputError
from cdi_plan.io.files import atomic_output
from cdi_plan.model import State
from cdi_rl.cli.options import SEED, dependency_failure
from cdi_rl.configs import MAX_SEED
from cdi_rl.envs import (
    Detector,
    DetectorConfig,
    TabletopEnv,
    TransitionRecorder,
    WorldConfig,
    base_plan,
    make_world,
    novelty_names,
    oracle_plan,
    run_plan,
)
from cdi_rl.envs.executors import ExecutionResult, PlanRun
from cdi_rl.envs.pickplace.operators import OBJECT_TYPES, TASK_GOAL

__all__ = ["main"]

_EXIT = (
    "0 every episode reached the goal; 1 one did not; 2 bad input (an unknown world or "
    "novelty, an output that cannot be written, a missing dependency); 130 interrupted (a "
    "--record or --render file is left as it was)."
)


class _Trail(gym.Wrapper[np.ndarray, np.ndarray, np.ndarray, np.ndarray]):
    """Remember the gripper's positions for the picture."""

    def __init__(self, env: gym.Env[np.ndarray, np.ndarray]) -> None:
        super().__init__(env)
        self.points: list[tuple[float, float, float]] = []

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        obs, info = self.env.reset(seed=seed, options=options)
        self.points = [(float(obs[0]), float(obs[1]), float(obs[2]))]
        return obs, info

    def step(
        self, action: np.ndarray
    ) -> tuple[np.ndarray, SupportsFloat, bool, bool, dict[str, Any]]:
        out = self.env.step(action)
        obs = out[0]
        self.points.append((float(obs[0]), float(obs[1]), float(obs[2])))
        return out


def _facts(state: State) -> str:
    return " ".join(str(a) for a in sorted(state.facts))


def _change(result: ExecutionResult, fluents: bool) -> str:
    added = sorted(result.end.facts - result.start.facts)
    deleted = sorted(result.start.facts - result.end.facts)
    parts = [f"+{a}" for a in added] + [f"-{a}" for a in deleted]
    if fluents:
        parts += [f"(= {f} {v})" for f, v in sorted(result.end.fluents.items())]
    return " ".join(parts) if parts else "(no change)"


def _print_episode(index: int, seed: int, plan: PlanRun, start: State, o: _Options) -> None:
    o.say(f"episode {index} (seed {seed})")
    o.say(f"  {'start':<20} {_facts(start)}")
    for r in plan.results:
        o.say(f"  {r.name:<20} {r.status:<14} {r.steps:>3} steps  {_change(r, o.fluents)}")
    verdict = (
        "goal reached"
        if plan.success
        else f"FAILED at {plan.failed.name if plan.failed else 'goal'}"
    )
    o.say(f"  -> {verdict} in {plan.steps} steps")


if TYPE_CHECKING:
    _SizeParam = click.ParamType[Fraction | None]
else:  # click < 8.2 has no generic ParamType
    _SizeParam = click.ParamType


_LOW, _HIGH = Fraction(1, 10**9), Fraction(10**9)


class _Grid(_SizeParam):
    """A cell size: a positive number such as ``1/100``, or ``none``."""

    name = "size"

    def convert(
        self, value: Any, param: click.Parameter | None, ctx: click.Context | None
    ) -> Fraction | None:
        """Return the cell size (``None`` for ``none``), or fail with the usage error."""
        if isinstance(value, Fraction) or value is None:
            return value
        if str(value).lower() == "none":
            return None
        try:
            size = Fraction(str(value))
        except (ValueError, ZeroDivisionError):
            self.fail(f"{value!r} is not a number such as 1/100, nor 'none'", param, ctx)
        if size <= 0:
            self.fail(f"{value!r} is not positive", param, ctx)
        if not _LOW <= size <= _HIGH:  # cells beyond a double's range: a grid of 0 or inf
            self.fail(f"{value!r} is out of range: a cell size is in [1e-9, 1e9] m", param, ctx)
        return size


@dataclass(frozen=True, slots=True)
class _Options:
    """What to run and how to show it."""

    world: str
    novelty: str
    oracle: bool
    fluents: bool
    grid: Fraction | None
    progress: bool
    trace_on_stderr: bool
    """``--record -`` or ``--render -``: standard output holds that file, so the trace goes to
    standard error."""

    def say(self, text: str) -> None:
        """Print a line of the trace."""
        click.echo(text, err=self.trace_on_stderr)


@command("cdi-world", exit_status=_EXIT)
@click.option("--world", default="tabletop", help="The world to run.")
@click.option("--novelty", default="base",
              help=f"Novelty: {', '.join(novelty_names())}; combine with '+'.")  # fmt: skip
@click.option("--oracle", is_flag=True, help="Run the novelty's oracle plan, not the base plan.")
@click.option("--seed", type=SEED, default=0, help="Seed of the first episode.")
@click.option("--episodes", type=click.IntRange(min=1), default=1, help="Episodes to run.")
@click.option("--render", "render_path", metavar="FILE",
              help="Save a top and side view of the last episode's end here (PNG; '-': "
                   "standard output, the trace then on standard error).")  # fmt: skip
@click.option("--record", "record_path", metavar="FILE",
              help="Write the symbolic transitions here (JSON lines; '-': standard output, "
                   "the trace then on standard error).")  # fmt: skip
@click.option("--labelled", is_flag=True, help="With --record: one labelled line per executor.")
@click.option("--fluents", is_flag=True, help="Also print the numeric fluents after each step.")
@click.option("--grid", type=_Grid(), default="1/100",
              help="Cell size (m) of the numeric fluents, or 'none'.")  # fmt: skip
@progress_option
def main(
    world: str,
    novelty: str,
    oracle: bool,
    seed: int,
    episodes: int,
    render_path: str | None,
    record_path: str | None,
    labelled: bool,
    fluents: bool,
    grid: Fraction | None,
    no_progress: bool,
) -> int:
    """Run episodes of a pick-and-place world and print their symbolic traces."""
    check_outputs({"--render": render_path, "--record": record_path})
    if seed + episodes - 1 > MAX_SEED:
        raise Failure(f"--seed {seed} with --episodes {episodes} goes past seed {MAX_SEED}")
    to_stdout = "-" in (record_path, render_path)
    options = _Options(world, novelty, oracle, fluents, grid, not no_progress, to_stdout)
    try:
        with contextlib.ExitStack() as stack:
            sink = _sink(stack, record_path)
            ok = _run(options, seed, episodes, sink, labelled, render_path)
    except ImportError as e:
        raise dependency_failure(e) from None
    return 0 if ok else 1


def _run(
    o: _Options,
    seed: int,
    episodes: int,
    sink: IO[str] | None,
    labelled: bool,
    render_path: str | None,
) -> bool:
    trail = _Trail(make_world(o.world, o.novelty))
    # a world other than the tabletop brings its detector constants and scripted controllers
    base = trail.unwrapped
    world_config = getattr(base, "world_config", None) or WorldConfig()
    controllers = base.controllers() if hasattr(base, "controllers") else None
    detector = Detector(world=world_config, config=DetectorConfig(grid=o.grid))
    plan = oracle_plan(o.novelty, controllers) if o.oracle else base_plan(controllers)
    env: gym.Env[np.ndarray, np.ndarray] = trail
    recorder = None
    if sink is not None:
        recorder = env = TransitionRecorder(trail, sink, detector, object_types=OBJECT_TYPES)
    kind = "oracle" if o.oracle else "base"
    o.say(f"world {o.world}, novelty {o.novelty}, {kind} plan: {' -> '.join(e.name for e in plan)}")
    successes = 0
    try:
        for i in progress(range(episodes), enabled=o.progress, total=episodes, unit="episode"):
            obs, _ = env.reset(seed=seed + i)
            result = run_plan(env, plan, detector, goal=TASK_GOAL, obs=obs,
                              recorder=recorder if labelled else None)  # fmt: skip
            _print_episode(i, seed + i, result, detector(obs), o)
            successes += result.success
        o.say(f"success: {successes}/{episodes} episodes")
        if render_path is not None:  # before close: a MuJoCo world renders from its live state
            title = f"{o.world}: {o.novelty} ({kind} plan, seed {seed + episodes - 1})"
            _render(trail, render_path, title, o)
    finally:
        env.close()
    return successes == episodes


def _sink(stack: contextlib.ExitStack, record_path: str | None) -> IO[str] | None:
    """Return where the transitions go: an atomic file, standard output (``-``) or nowhere."""
    if record_path is None:
        return None
    if record_path == "-":
        return click.get_text_stream("stdout")
    return stack.enter_context(atomic_output(record_path))


def _render(trail: _Trail, render_path: str, title: str, o: _Options) -> None:
    """Draw the world's state into a temporary file, then move its bytes to ``render_path``.

    ``-`` is standard output.
    """
    path = Path("picture.png" if render_path == "-" else render_path)
    from cdi_rl.envs.tabletop.render import render_world

    base = trail.unwrapped
    with tempfile.TemporaryDirectory() as folder:
        draft = Path(folder) / path.name
        if hasattr(base, "save_picture"):
            base.save_picture(draft, title)
        elif isinstance(base, TabletopEnv):
            render_world(base, draft, trail.points, title)
        else:
            raise InputError(f"--render cannot draw the world {type(base).__name__}")
        (drawn,) = Path(folder).iterdir()  # the drawer may add a suffix (.png)
        if render_path == "-":
            click.get_binary_stream("stdout").write(drawn.read_bytes())
            return
        target = path.with_name(drawn.name)
        with atomic_output(target) as f:
            f.buffer.write(drawn.read_bytes())
    o.say(f"picture: {target}")


if __name__ == "__main__":
    main()
