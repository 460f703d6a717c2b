"""The toolkit's main job: adapt to novelties with hybrid planning, learning and CDI.

:func:`adapt` runs the task in a world under each novelty in turn (the paper's sequential
protocol): :class:`~cdi_rl.cdi.hybrid.HybridAgent` plans, executes, detects the failure, runs
Curiosity-Driven Imagination, executes the discovered operator and finishes the task; a second
run of the same episode with learning off checks that the agent's knowledge now solves it
without learning. The knowledge (the domain with the discovered operators, their executors) is
kept from one novelty to the next unless ``reset_between``. Everything goes to a run folder::

    config.toml            the configuration
    adapt.json            per novelty: success, steps, T_adapt, discovered operator, re-run
    <novelty>/
      knowledge/           domain.pddl (known + discovered), executors/<op>/ (policy, machine)
      cdi-0/               eval.csv, curve.png, imaginary.pddl (sigma_im at the end),
                           machine.json (the last imaginary plan's reward machine),
                           discovery.json (o_f, s_f, β, imagined plan, hypotheses, o_discovery),
                           transitions.jsonl (T_k: what the agent experienced)

A folder that holds an earlier run (``config.toml`` or ``adapt.json``) is refused unless
``overwrite``, which first removes that run's files (those above; nothing else).
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import IO, Any

from cdi_plan.exceptions import InputError
from cdi_plan.io.files import write_text_atomic
from cdi_rl.cdi.hybrid import HybridAgent, HybridResult
from cdi_rl.cdi.knowledge import Knowledge
from cdi_rl.cdi.run_files import RunFiles
from cdi_rl.configs import TrainConfig, config_to_dict
from cdi_rl.envs.registry import load_world
from cdi_rl.envs.world import World
from cdi_rl.learning.curves import plot_curve
from cdi_rl.learning.run_folder import ADAPT_MARKS, clear, holds_run

__all__ = ["AdaptReport", "NoveltyReport", "adapt", "adapt_run", "prepare_folder"]


@dataclass(frozen=True, slots=True)
class NoveltyReport:
    """What happened under one novelty.

    :ivar novelty: its name.
    :ivar result: the learning run.
    :ivar rerun: the same episode again with learning off (``None`` if the first run failed).
    :ivar t_adapt: env steps CDI took (``None``: no CDI run, the knowledge sufficed).
    :ivar folder: where its files are.
    """

    novelty: str
    result: HybridResult
    rerun: HybridResult | None
    t_adapt: int | None
    folder: Path

    def to_json(self) -> dict[str, Any]:
        """Return the report as plain data."""
        d = self.result.discoveries[-1] if self.result.discoveries else None
        return {
            "novelty": self.novelty,
            "success": self.result.success,
            "message": self.result.message,
            "steps": [[s.action, s.status, s.steps] for s in self.result.steps],
            "t_adapt": self.t_adapt,
            "discovered": d.operator.name if d is not None and d.operator is not None else None,
            "imaginary_plan": [str(a) for a in d.plan.steps] if d is not None else [],
            "rerun_success": None if self.rerun is None else self.rerun.success,
            "rerun_steps": [] if self.rerun is None else [
                [s.action, s.status, s.steps] for s in self.rerun.steps
            ],
        }  # fmt: skip


@dataclass(frozen=True, slots=True)
class AdaptReport:
    """One :class:`NoveltyReport` per novelty, in order."""

    novelties: tuple[NoveltyReport, ...]

    @property
    def success(self) -> bool:
        """Return whether the task was completed under every novelty."""
        return all(n.result.success for n in self.novelties)


def _worlds(world: str, novelties: Sequence[str]) -> list[World]:
    """Return the world under each novelty (an unknown world or novelty fails before any run)."""
    return [load_world(world, n) for n in novelties]


def adapt(
    config: TrainConfig,
    out: str | Path,
    novelties: Sequence[str] | None = None,
    *,
    knowledge: Knowledge | None = None,
    reset_between: bool = False,
    progress: IO[str] | None = None,
    seed: int | None = None,
    overwrite: bool = False,
) -> AdaptReport:
    """Adapt to each novelty in turn (see the module docstring).

    :param config: the configuration; ``task.novelty`` is the novelty when ``novelties`` is
        ``None``; ``task.failure_seed`` (or ``seed``) is the episode run.
    :param knowledge: the agent's starting knowledge (default: the known domain).
    :param reset_between: start every novelty from the starting knowledge.
    :param overwrite: replace an earlier run in ``out`` (else it is refused).
    :raises InputError: an unknown world or novelty; ``task.scope`` is not ``operator``;
        ``out`` holds an earlier run and ``overwrite`` is false.
    """
    if config.task.scope != "operator":
        raise InputError(
            f"task.scope = {config.task.scope!r} learns the whole task (cdi-train); the hybrid "
            'agent learns the failed operator: set task.scope = "operator"'
        )
    names = list(novelties) if novelties else [config.task.novelty]
    worlds = _worlds(config.task.world, names)
    folder = Path(out)
    prepare_folder(folder, overwrite)
    from cdi_rl.learning.train import write_toml

    write_toml(config_to_dict(config), folder / "config.toml")
    episode = config.task.failure_seed if seed is None else seed
    current = knowledge
    reports: list[NoveltyReport] = []
    for name, world in zip(names, worlds, strict=True):
        cfg = replace(config, task=replace(config.task, novelty=name))
        sub = folder / name
        mine = knowledge.copy() if reset_between and knowledge is not None else current
        if reset_between and knowledge is None:
            mine = None
        agent = HybridAgent(cfg, world, mine, files=RunFiles(sub, progress))
        result = agent.run(episode)
        rerun = agent.run(episode, learn=False) if result.success else None
        agent.knowledge.save(sub / "knowledge")
        for i, d in enumerate(result.discoveries):
            if d.rows:
                plot_curve(d.rows, sub / f"cdi-{i}" / "curve.png", f"{name}: {d.plan.text()}")
        t_adapt = sum(d.steps for d in result.discoveries) if result.discoveries else None
        reports.append(NoveltyReport(name, result, rerun, t_adapt, sub))
        current = agent.knowledge
        _write_result(folder / "adapt.json", reports)
    return AdaptReport(tuple(reports))


def prepare_folder(folder: Path, overwrite: bool = False) -> None:
    """Make ``folder`` ready for a run: created, or emptied of an earlier run if ``overwrite``.

    :raises InputError: it is not a folder, or holds an earlier run and ``overwrite`` is false.
    """
    if folder.exists() and not folder.is_dir():
        raise InputError("is a file, not a folder: a run needs a folder", str(folder))
    if holds_run(folder, ADAPT_MARKS):
        if not overwrite:
            raise InputError(
                "the folder holds an earlier run: overwrite it (cdi-adapt --overwrite), or "
                "choose another folder",
                str(folder),
            )
        novelties = [d.name for d in folder.iterdir() if _novelty_folder(d)]
        clear(folder, [*ADAPT_MARKS, *novelties])
    folder.mkdir(parents=True, exist_ok=True)


def _novelty_folder(path: Path) -> bool:
    """Return whether ``path`` is a novelty's folder of a run (``knowledge/``, ``cdi-N/``)."""
    if not path.is_dir() or path.is_symlink():
        return False
    return (path / "knowledge").is_dir() or any(path.glob("cdi-[0-9]*"))


def adapt_run(config: TrainConfig, out: str | Path) -> list[dict[str, Any]]:
    """Adapt to ``config.task.novelty`` once and return CDI's evaluation rows (for sweeps).

    The rows are those of the first CDI run (``step``, ``success_rate``, ...); none when the
    base plan did not fail.
    """
    report = adapt(config, out)
    (only,) = report.novelties
    found = only.result.discoveries
    return [dict(r) for r in found[0].rows] if found else []


def _write_result(path: Path, reports: Sequence[NoveltyReport]) -> None:
    data = {"novelties": [r.to_json() for r in reports]}
    write_text_atomic(path, json.dumps(data, indent=1) + "\n")
