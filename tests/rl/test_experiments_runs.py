"""Tiny grids end to end: local processes and Ray give the same rows; resume; HER's goal env."""

from __future__ import annotations

import csv
import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from cdi_rl.cli.experiment import main, pending_runs
from cdi_rl.configs import TaskConfig, config_from_dict
from cdi_rl.experiments.grid import load_experiment
from cdi_rl.experiments.methods import get_method
from cdi_rl.experiments.runs import RunResult, execute, run_status
from cdi_rl.learning.train import train

TINY = """\
name = "tiny"
worlds = ["tabletop"]
novelties = ["locked"]
methods = ["bimodel", "prm-oracle", "her"]
seeds = 1
budget = 250
eval_every = 100

[train]
sac = { learning_starts = 60, batch_size = 16, net_arch = [16, 16], buffer_size = 2000 }
icm = { feature_dim = 4, encoder_hidden = [8], model_hidden = [8] }
task = { horizon = 40 }
eval = { checkpoint_every = 100 }
"""
WALL = ("wall_s", "steps_per_s")


def rows_of(result_json: Path) -> list[dict[str, float]]:
    rows = json.loads(result_json.read_text(encoding="utf-8"))["rows"]
    return [{k: v for k, v in r.items() if k not in WALL} for r in rows]


@pytest.fixture(scope="module")
def grid(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    """The tiny grid run through the CLI on the local backend (2 spawned processes)."""
    tmp = tmp_path_factory.mktemp("grid")
    toml = tmp / "tiny.toml"
    toml.write_text(TINY, encoding="utf-8")
    out = tmp / "local"
    result = CliRunner().invoke(main, [str(toml), "--out", str(out), "--workers", "2"])
    assert result.exit_code == 0, result.stderr
    return toml, out


def test_the_local_backend_writes_runs_and_the_report(grid: tuple[Path, Path]) -> None:
    out = grid[1]
    for method in ("bimodel", "prm-oracle", "her"):
        run = out / "tabletop" / "locked" / method / "s0"
        assert (run / "result.json").is_file() and (run / "eval.csv").is_file()
        steps = [r["step"] for r in rows_of(run / "result.json")]
        if method == "bimodel":  # CDI: the landmark pokes come first, then SAC's evaluations
            assert steps[-1] == 250 and steps == sorted(steps) and len(steps) >= 2
        else:
            assert steps == [100, 200, 250]
    with (out / "results.csv").open(encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    assert [(r["method"], r["seed"], r["budget"]) for r in rows] == [
        ("bimodel", "0", "250"), ("prm-oracle", "0", "250"), ("her", "0", "250"),
    ]  # fmt: skip
    for figure in ("curves.png", "km.png"):
        assert (out / figure).read_bytes()[:4] == b"\x89PNG"
    summary = (out / "summary.md").read_text(encoding="utf-8")
    assert "3 of 3 runs finished" in summary and "| her |" in summary
    assert "bimodel against each method" in summary and "| her: T_adapt log-rank |" in summary


def test_finished_runs_are_not_run_again(grid: tuple[Path, Path]) -> None:
    toml, out = grid
    marker = out / "tabletop" / "locked" / "prm-oracle" / "s0" / "result.json"
    before = marker.stat().st_mtime_ns
    result = CliRunner().invoke(main, [str(toml), "--out", str(out)])
    assert result.exit_code == 0
    assert "3 of 3 runs already done; running 0" in result.stderr
    assert marker.stat().st_mtime_ns == before


def test_report_only_reports_a_partial_grid_and_runs_nothing(
    grid: tuple[Path, Path], tmp_path: Path
) -> None:
    toml, out = grid
    wider = tmp_path / "wider.toml"  # the same grid with a second seed, not run
    wider.write_text(TINY.replace("seeds = 1", "seeds = 2"), encoding="utf-8")
    (out / "summary.md").unlink()
    result = CliRunner().invoke(main, [str(wider), "--out", str(out), "--report-only"])
    assert result.exit_code == 0, result.stderr
    assert "3 of 6 runs finished" in result.stdout and "running" not in result.stderr
    assert "3 of 6 runs finished" in (out / "summary.md").read_text(encoding="utf-8")
    assert not (out / "tabletop" / "locked" / "her" / "s1").exists()
    # the pending runs start seed by seed: every method of seed 1 (seed 0 is done)
    pending = pending_runs(load_experiment(wider), out)
    assert [(s.method, s.seed) for s in pending] == [
        ("bimodel", 1), ("prm-oracle", 1), ("her", 1),
    ]  # fmt: skip
    (out / "summary.md").unlink()
    CliRunner().invoke(main, [str(toml), "--out", str(out), "--report-only"])  # restore


def test_pending_runs_go_seed_by_seed(tmp_path: Path) -> None:
    toml = tmp_path / "exp.toml"
    toml.write_text(TINY.replace("seeds = 1", "seeds = [4, 2]"), encoding="utf-8")
    keys = [(s.method, s.seed) for s in pending_runs(load_experiment(toml), tmp_path)]
    assert keys == [
        ("bimodel", 4), ("prm-oracle", 4), ("her", 4),
        ("bimodel", 2), ("prm-oracle", 2), ("her", 2),
    ]  # fmt: skip


def test_a_folder_of_another_grid_is_refused(grid: tuple[Path, Path], tmp_path: Path) -> None:
    out = grid[1]
    other = tmp_path / "other.toml"
    other.write_text(TINY.replace("net_arch = [16, 16]", "net_arch = [8]"), encoding="utf-8")
    result = CliRunner().invoke(main, [str(other), "--out", str(out)])
    assert result.exit_code == 2 and "holds a run with another configuration" in result.stderr


def test_an_interrupted_run_resumes_to_the_same_rows(
    grid: tuple[Path, Path], tmp_path: Path
) -> None:
    toml, out = grid
    spec = next(s for s in load_experiment(toml).runs if s.method == "prm-oracle")
    # the "interrupted" run: the same config stopped at 180 steps (checkpoint at ~100 steps)
    train(dataclasses.replace(spec.config, steps=180), spec.folder(tmp_path), tensorboard=False)
    assert run_status(spec, tmp_path) == "resume"
    outcome = execute(spec, tmp_path, get_method("prm-oracle"))
    assert isinstance(outcome, RunResult), outcome
    folder = spec.folder(tmp_path)
    assert json.loads((folder / "summary.json").read_text())["resumed_from"] is not None
    assert rows_of(folder / "result.json") == rows_of(spec.folder(out) / "result.json")


def test_the_ray_backend_gives_the_same_rows(grid: tuple[Path, Path], tmp_path: Path) -> None:
    ray = pytest.importorskip("ray", reason="the Ray backend needs ray: pip install 'cdi[ray]'")
    toml, out = grid
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        result = CliRunner().invoke(main, [str(toml), "--out", str(tmp_path), "--backend", "ray"])
    finally:
        ray.shutdown()
    assert result.exit_code == 0, result.stderr
    for method in ("bimodel", "prm-oracle", "her"):
        rel = Path("tabletop", "locked", method, "s0", "result.json")
        assert rows_of(tmp_path / rel) == rows_of(out / rel), method
    local = (out / "results.csv").read_text().splitlines()
    remote = (tmp_path / "results.csv").read_text().splitlines()
    strip = [",".join(line.split(",")[:10]) for line in local]  # up to wall_s
    assert strip == [",".join(line.split(",")[:10]) for line in remote]


def test_the_her_goal_env() -> None:
    from cdi_rl.experiments.her import GoalTaskEnv
    from cdi_rl.learning.agent import feature_dim
    from cdi_rl.learning.task import make_task, make_task_env, task_machine

    config = config_from_dict({}, method="sac")
    task = make_task(TaskConfig(novelty="hole"))
    rm = task_machine(task, config.rewards)
    inner = make_task_env(task, rm)
    env = GoalTaskEnv(inner, task.goal, feature_dim(inner, rm.n_states), reward=2.0)
    obs, _ = env.reset()
    # hole: drop's effects (at can drop_bin) (gripper_open gripper) (not grasped) (not near)
    assert [str(a) for a in env.positive] == ["(at can drop_bin)", "(gripper_open gripper)"]
    assert obs["observation"].shape == (40,)
    assert obs["desired_goal"].tolist() == [1.0] * 4
    assert obs["achieved_goal"].tolist() == [0.0, 0.0, 0.0, 0.0]  # holding the can above
    achieved = np.array([[1, 1, 1, 1], [1, 0, 1, 1], [0, 0, 0, 0]], np.float32)
    desired = np.ones((3, 4), np.float32)
    assert env.compute_reward(achieved, desired, None).tolist() == [2.0, 0.0, 0.0]
    _, reward, *_ = env.step(env.action_space.sample() * 0)
    assert reward == 0.0
