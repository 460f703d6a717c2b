"""``cdi-world``: run episodes of a world with its base or oracle executors; print the trace.

Exit status: 0 every episode reached the goal, 1 one did not, 2 bad input.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any, SupportsFloat

import click
import gymnasium as gym
import numpy as np

from cdi_plan.exceptions import CdiError, InputError
from cdi_plan.model import State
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


def _print_episode(index: int, seed: int, plan: PlanRun, start: State, fluents: bool) -> None:
    click.echo(f"episode {index} (seed {seed})")
    click.echo(f"  {'start':<20} {_facts(start)}")
    for r in plan.results:
        click.echo(f"  {r.name:<20} {r.status:<14} {r.steps:>3} steps  {_change(r, fluents)}")
    verdict = (
        "goal reached"
        if plan.success
        else f"FAILED at {plan.failed.name if plan.failed else 'goal'}"
    )
    click.echo(f"  -> {verdict} in {plan.steps} steps")


@click.command(context_settings={"help_option_names": ["-h", "--help"]})
@click.option("--world", default="tabletop", show_default=True, help="The world to run.")
@click.option(
    "--novelty",
    default="base",
    show_default=True,
    help=f"Novelty to inject: {', '.join(novelty_names())}; combine with '+'.",
)
@click.option("--oracle", is_flag=True, help="Run the novelty's oracle plan, not the base plan.")
@click.option("--seed", type=int, default=0, show_default=True, help="Seed of the first episode.")
@click.option("--episodes", type=click.IntRange(min=1), default=1, show_default=True)
@click.option("--render", "render_path", type=click.Path(dir_okay=False, path_type=Path),
              help="Save a top and side view of the last episode's end here (PNG).")  # fmt: skip
@click.option("--record", "record_path", type=click.Path(dir_okay=False, path_type=Path),
              help="Write the symbolic transitions here (JSON lines).")  # fmt: skip
@click.option("--labelled", is_flag=True, help="With --record: one labelled line per executor.")
@click.option("--fluents", is_flag=True, help="Also print the numeric fluents after each step.")
@click.option("--grid", default="1/100", show_default=True,
              help="Cell size (m) of the numeric fluents, or 'none'.")  # fmt: skip
def main(
    world: str,
    novelty: str,
    oracle: bool,
    seed: int,
    episodes: int,
    render_path: Path | None,
    record_path: Path | None,
    labelled: bool,
    fluents: bool,
    grid: str,
) -> None:
    """Run episodes of a pick-and-place world and print their symbolic traces."""
    try:
        ok = _run(world, novelty, oracle, seed, episodes, render_path, record_path, labelled,
                  fluents, grid)  # fmt: skip
    except (InputError, ValueError) as e:
        click.echo(f"cdi-world: error: {e}", err=True)
        sys.exit(2)
    except (CdiError, ImportError, OSError) as e:
        click.echo(f"cdi-world: error: {e}", err=True)
        sys.exit(1)
    sys.exit(0 if ok else 1)


def _grid(text: str) -> Any:
    from fractions import Fraction

    if text.lower() == "none":
        return None
    try:
        value = Fraction(text)
    except ValueError:
        raise InputError(f"--grid must be a number such as 1/100 or 'none', not {text!r}") from None
    if value <= 0:
        raise InputError(f"--grid must be positive, got {text}")
    return value


def _run(
    world: str,
    novelty: str,
    oracle: bool,
    seed: int,
    episodes: int,
    render_path: Path | None,
    record_path: Path | None,
    labelled: bool,
    fluents: bool,
    grid: str,
) -> bool:
    trail = _Trail(make_world(world, novelty))
    # a world other than the tabletop brings its detector constants and scripted controllers
    base = trail.unwrapped
    world_config = getattr(base, "world_config", None) or WorldConfig()
    controllers = base.controllers() if hasattr(base, "controllers") else None
    detector = Detector(world=world_config, config=DetectorConfig(grid=_grid(grid)))
    plan = oracle_plan(novelty, controllers) if oracle else base_plan(controllers)
    env: gym.Env[np.ndarray, np.ndarray] = trail
    recorder = None
    if record_path is not None:
        recorder = env = TransitionRecorder(trail, record_path, detector, object_types=OBJECT_TYPES)
    kind = "oracle" if oracle else "base"
    click.echo(
        f"world {world}, novelty {novelty}, {kind} plan: {' -> '.join(e.name for e in plan)}"
    )
    successes = 0
    try:
        for i in range(episodes):
            obs, _ = env.reset(seed=seed + i)
            result = run_plan(env, plan, detector, goal=TASK_GOAL, obs=obs,
                              recorder=recorder if labelled else None)  # fmt: skip
            _print_episode(i, seed + i, result, detector(obs), fluents)
            successes += result.success
        click.echo(f"success: {successes}/{episodes} episodes")
        if render_path is not None:  # before close: a MuJoCo world renders from its live state
            title = f"{world}: {novelty} ({kind} plan, seed {seed + episodes - 1})"
            _render(trail, render_path, title)
    finally:
        env.close()
    return successes == episodes


def _render(trail: _Trail, path: Path, title: str) -> None:
    from cdi_rl.envs.tabletop.render import render_world

    base = trail.unwrapped
    if hasattr(base, "save_picture"):
        click.echo(f"picture: {base.save_picture(path, title)}")
        return
    if not isinstance(base, TabletopEnv):
        raise InputError(f"--render cannot draw the world {type(base).__name__}")
    click.echo(f"picture: {render_world(base, path, trail.points, title)}")


if __name__ == "__main__":
    main()
