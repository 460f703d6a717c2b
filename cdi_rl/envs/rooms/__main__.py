"""``python -m cdi_rl.envs.rooms``: measure the rooms world; print tables.

- ``check``: the base plan and each novelty's oracle over seeded episodes (success, where and
  how the base plan fails, steps);
- ``explore``: how often uniformly random actions from the failure state ``s_f`` make the
  novelty's trick literal true within a horizon (how hard the repair is to stumble on);
- ``speed``: environment steps per second with random actions, raw and time-limited, and
  detector calls per second, beside the tabletop world's raw steps per second (the baseline).

Exit status: 0, or 2 on bad input.
"""

from __future__ import annotations

import sys
import time
from collections import Counter
from collections.abc import Callable

import click
import gymnasium as gym
import numpy as np

from cdi_plan.exceptions import InputError
from cdi_plan.model import Atom, parse_atom
from cdi_rl.envs.executors import run_plan
from cdi_rl.envs.rooms.detector import RoomsDetector
from cdi_rl.envs.rooms.env import RoomsEnv
from cdi_rl.envs.rooms.executors import BASE_PLAN, GOAL
from cdi_rl.envs.rooms.layout import RoomsSnapshot
from cdi_rl.envs.rooms.novelties import NOVELTIES
from cdi_rl.envs.rooms.observation import field_slice
from cdi_rl.envs.rooms.world import RoomsWorld, make_rooms
from cdi_rl.envs.tabletop import TabletopEnv

NOVELTY_NAMES = tuple(n.name for n in NOVELTIES)


@click.group()
def main() -> None:
    """Measure the rooms world (see the subcommands)."""


@main.command()
@click.option("--episodes", default=50, show_default=True, help="Seeds 0..N-1 per world.")
@click.option("--novelty", "novelties", multiple=True, help="Worlds to check (default: all).")
def check(episodes: int, novelties: tuple[str, ...]) -> None:
    """Run the base plan and the oracle under each novelty."""
    worlds = [RoomsWorld(novelty) for novelty in novelties or ("base", *NOVELTY_NAMES)]
    click.echo("| world | base plan succeeds | base plan fails at (status) | oracle succeeds | "
               "steps: base mean / max, oracle mean / max |")  # fmt: skip
    click.echo("|---|---:|---|---:|---:|")
    for world in worlds:
        novelty = world.novelty
        env, det = world.make_env(), world.detector()
        fails: Counter[str] = Counter()
        wins = {"base": 0, "oracle": 0}
        steps: dict[str, list[int]] = {"base": [], "oracle": []}
        plans = {"base": world.base_plan()}
        if novelty != "base":
            plans["oracle"] = world.oracle_plan()
        for seed in range(episodes):
            for kind, plan in plans.items():
                result = run_plan(env, plan, det, goal=GOAL, seed=seed)
                wins[kind] += world.solved(result)
                steps[kind].append(result.steps)
                if kind == "base" and result.failed is not None:
                    fails[f"`{result.failed.name}` ({result.failed.status})"] += 1
        where = ", ".join(f"{k} x{v}" for k, v in fails.items()) or "-"
        oracle = f"{wins['oracle']}/{episodes}" if "oracle" in plans else "-"
        spans = [f"{sum(v) / len(v):.0f} / {max(v)}" if v else "-" for v in steps.values()]
        click.echo(f"| `{novelty}` | {wins['base']}/{episodes} | {where} | {oracle} | "
                   f"{', '.join(spans)} |")  # fmt: skip


def _literal(text: str) -> tuple[Atom, bool]:
    """Return ``(atom, True)`` for ``(p a)``, ``(atom, False)`` for ``(not (p a))``."""
    if text.startswith("(not "):
        return parse_atom(text[5:-1]), False
    return parse_atom(text), True


def _stages(world: RoomsWorld, env: RoomsEnv, seed: int) -> list[RoomsSnapshot] | None:
    """Return ``s_f`` and the states where the oracle first reaches each earlier checkpoint.

    The oracle runs from ``s_f`` (its steps from the one the base plan failed at); the last
    checkpoint gets no stage. ``None`` when the base plan did not fail.
    """
    novelty = NOVELTIES[world.novelty]
    det = world.detector()
    failed = run_plan(env, world.base_plan(), det, goal=GOAL, seed=seed).failed
    if failed is None:
        return None
    obs, _ = env.reset(options={"snapshot": failed.snapshot})
    stages = [env.snapshot()]
    pending = [_literal(t) for t in novelty.trick[:-1]]
    plan = iter(world.oracle_plan()[[str(a) for a in BASE_PLAN].index(novelty.breaks) :])
    ex = next(plan, None)
    for _ in range(world.config.max_episode_steps):
        if not pending or ex is None:
            break
        state = det(obs)
        if (pending[0][0] in state.facts) == pending[0][1]:
            stages.append(env.snapshot())
            pending.pop(0)
        elif ex.termination(state):
            ex = next(plan, None)
        else:
            obs = env.step(ex.policy(obs))[0]
    return stages


@main.command()
@click.option("--episodes", default=200, show_default=True, help="Failure states (seeds).")
@click.option("--horizon", default=100, show_default=True, help="Random steps from each.")
@click.option("--keep-hand", is_flag=True, help="Random motion only; the hand stays as it is.")
def explore(episodes: int, horizon: int, keep_hand: bool) -> None:
    """Act at random: how often each checkpoint of a trick comes true within the horizon.

    The first checkpoint from ``s_f``; each later one from where the oracle reached the one
    before (what a learner guided by the trick's checkpoints faces).
    """
    click.echo(f"| novelty | trick checkpoint | random episodes of {horizon} steps reaching it "
               "| mean steps when they do |")  # fmt: skip
    click.echo("|---|---|---:|---:|")
    for novelty in NOVELTIES:
        world = RoomsWorld(novelty.name)
        env, det = world.make_env(), world.detector()
        hits: list[list[int]] = [[] for _ in novelty.trick]
        tried = 0
        for seed in range(episodes):
            stages = _stages(world, env, seed)
            if stages is None:  # a novelty that did not break the base plan: nothing to repair
                continue
            tried += 1
            for i, (snap, text) in enumerate(zip(stages, novelty.trick, strict=False)):
                atom, positive = _literal(text)
                obs, _ = env.reset(options={"snapshot": snap})
                rng = np.random.default_rng(seed)
                for t in range(1, horizon + 1):
                    action = rng.uniform(-1, 1, 3).astype(np.float32)
                    if keep_hand:
                        action[2] = 1.0 if obs[field_slice("hand_closed").start] > 0.5 else -1.0
                    obs = env.step(action)[0]
                    facts = det(obs).facts
                    if (atom in facts) == positive:
                        hits[i].append(t)
                        break
        for text, times in zip(novelty.trick, hits, strict=True):
            mean = f"{sum(times) / len(times):.0f}" if times else "-"
            share = f"{len(times)}/{tried} ({100 * len(times) / max(tried, 1):.0f}%)"
            click.echo(f"| `{novelty.name}` | `{text}` | {share} | {mean} |")


def _median_rate(run: Callable[[], int], rounds: int) -> float:
    rates = []
    for _ in range(rounds):
        start = time.perf_counter()
        n = run()
        rates.append(n / (time.perf_counter() - start))
    return sorted(rates)[len(rates) // 2]


def _stepper(env: gym.Env[np.ndarray, np.ndarray], actions: np.ndarray) -> Callable[[], int]:
    def run() -> int:
        env.reset(seed=0)
        for a in actions:
            _, _, terminated, truncated, _ = env.step(a)
            if terminated or truncated:
                env.reset()
        return len(actions)

    return run


@main.command()
@click.option("--steps", default=20_000, show_default=True, help="Steps per measurement.")
@click.option("--rounds", default=3, show_default=True, help="Repeats (the median is shown).")
def speed(steps: int, rounds: int) -> None:
    """Measure steps per second with random actions (raw env, make_rooms), detector calls."""
    click.echo("| world | raw env steps/s | `make_rooms` (TimeLimit) steps/s | detector calls/s |")
    click.echo("|---|---:|---:|---:|")
    rng = np.random.default_rng(0)
    tabletop = TabletopEnv()  # the baseline, measured in the same run: speeds vary by machine
    base = _median_rate(
        _stepper(tabletop, rng.uniform(-1, 1, (steps, 4)).astype(np.float32)), rounds
    )
    click.echo(f"| tabletop `base` (baseline) | {base:,.0f} | - | - |")
    actions = rng.uniform(-1, 1, (steps, 3)).astype(np.float32)
    for novelty in ("base", *NOVELTY_NAMES):
        world = RoomsWorld(novelty)
        raw = _median_rate(_stepper(world.make_env(), actions), rounds)
        limited = _median_rate(_stepper(make_rooms(novelty), actions), rounds)
        env, det = world.make_env(), world.detector()
        env.reset(seed=0)
        observations = [env.step(a)[0] for a in actions]

        def detect(det: RoomsDetector = det, observations: list[np.ndarray] = observations) -> int:
            for obs in observations:
                det(obs)
            return len(observations)

        calls = _median_rate(detect, rounds)
        click.echo(f"| `{novelty}` | {raw:,.0f} | {limited:,.0f} | {calls:,.0f} |")


if __name__ == "__main__":
    try:
        main(standalone_mode=False)
    except InputError as e:
        click.echo(f"error: {e}", err=True)
        sys.exit(2)
    except click.ClickException as e:
        e.show()
        sys.exit(2)
