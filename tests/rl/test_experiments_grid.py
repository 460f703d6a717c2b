"""Experiment files: the grid, its run configurations, and errors with file, line and key."""

from __future__ import annotations

from pathlib import Path

import pytest
from click.testing import CliRunner

from cdi_plan.exceptions import InputError
from cdi_rl.cli.experiment import main
from cdi_rl.experiments.grid import load_experiment
from cdi_rl.experiments.methods import get_method, method_names

ROOT = Path(__file__).resolve().parents[2]

GOOD = """\
name = "g"
worlds = ["tabletop"]
novelties = ["locked", "hole"]
methods = ["bimodel", "her"]
seeds = [3, 5]
budget = 1000
eval_every = 200
n_eval = 2

[train]
sac = { net_arch = [16, 16] }

[overrides.bimodel]
icm = { update_every = 1 }
"""


def write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "exp.toml"
    path.write_text(text, encoding="utf-8")
    return path


def test_the_grid_and_each_runs_config(tmp_path: Path) -> None:
    exp = load_experiment(write(tmp_path, GOOD))
    assert len(exp.runs) == 8 and exp.seeds == (3, 5)
    first = exp.runs[0]
    assert first.key == ("tabletop", "locked", "bimodel", 3)
    assert first.folder("out") == Path("out/tabletop/locked/bimodel/s3")
    c = first.config
    assert (c.method, c.steps, c.seed, c.task.novelty) == ("bimodel", 1000, 3, "locked")
    assert (c.eval.every, c.eval.episodes, c.sac.net_arch, c.icm.update_every) == (
        200, 2, (16, 16), 1,
    )  # fmt: skip
    her = next(s for s in exp.runs if s.method == "her")
    # her runs get the rapidlearn preset (sparse β reward, no aid), no per-method override
    assert her.config.method == "rapidlearn" and her.config.icm.update_every == 2
    assert her.config.rewards.machine == "goal"


def test_every_method_is_registered() -> None:
    from cdi_rl.presets import ABLATIONS

    assert method_names() == (
        "bimodel", "bimodel-paper", "prm", "icm", "sac", "rapidlearn", "hygoal", "her",
        "sac-task", "ltlgo", "bridge", "prm-oracle", "bimodel-oracle", "icm-oracle",
        "sac-oracle", *ABLATIONS,
    )  # fmt: skip
    assert get_method("her").preset == get_method("hygoal").preset == "rapidlearn"
    assert get_method("bridge").preset == "rapidlearn"


@pytest.mark.parametrize(
    ("text", "needle", "line"),
    [
        (GOOD.replace("budget = 1000", "budgt = 1000"), "unknown key 'budgt'", 6),
        (GOOD.replace("net_arch", "net_arc"), "'sac.net_arc'", 11),
        (GOOD.replace('"hole"', '"flood"'), "unknown 'flood'", 3),
        (GOOD.replace('"her"', '"ppo"'), "unknown 'ppo'", 4),
        (
            GOOD.replace("sac = { net_arch = [16, 16] }", "eval = { every = 5 }"),
            "'train.eval.every' is set by the grid",
            11,
        ),
        (GOOD.replace("seeds = [3, 5]", "seeds = 0"), "'seeds' must be", 5),
        (GOOD.replace("eval_every = 200", "eval_every = -1"), "'eval_every' must be", 7),
        (GOOD.replace("[overrides.bimodel]", "[overrides.prm]"), "'overrides.prm'", 13),
    ],
)
def test_bad_input_names_file_line_and_key(
    tmp_path: Path, text: str, needle: str, line: int
) -> None:
    path = write(tmp_path, text)
    with pytest.raises(InputError) as info:
        load_experiment(path)
    assert needle in str(info.value)
    assert str(info.value).startswith(f"{path}:{line}: ")


def test_cli_bad_input_is_one_line_and_exit_2(tmp_path: Path) -> None:
    path = write(tmp_path, GOOD.replace("n_eval", "n_evals"))
    result = CliRunner().invoke(main, [str(path), "--dry-run"])
    assert result.exit_code == 2
    assert result.stderr.strip().splitlines() == [
        f"cdi-experiment: {path}:8: unknown key 'n_evals'; known: name, worlds, "
        "novelties, methods, seeds, budget, eval_every, n_eval, threshold, train, overrides"
    ]
    missing = CliRunner().invoke(main, [str(tmp_path / "none.toml")])
    assert missing.exit_code == 2 and "none.toml: cannot read the file" in missing.stderr


def test_dry_run_lists_the_runs(tmp_path: Path) -> None:
    result = CliRunner().invoke(main, [str(write(tmp_path, GOOD)), "--dry-run", "--out",
                                       str(tmp_path / "o")])  # fmt: skip
    assert result.exit_code == 0
    assert "new     tabletop/locked/bimodel/s3" in result.stdout
    assert "8 runs: 0 done, 0 to resume, 8 new" in result.stdout
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("name", ["small.toml", "hard.toml"])
def test_the_shipped_experiments_load(name: str) -> None:
    exp = load_experiment(ROOT / "experiments" / name)
    assert exp.methods == ("bimodel", "prm", "icm", "sac", "her")
    if name == "hard.toml":  # the small grid's hard novelties with a larger budget
        assert exp.novelties == ("hole", "locked", "lightoff")
        assert (len(exp.seeds), exp.budget, exp.eval_every) == (3, 100_000, 2000)
        assert len(exp.runs) == 45
        return
    assert exp.novelties == ("hole", "elevated", "obstacle", "locked", "lightoff")
    assert len(exp.seeds) == 3 and exp.eval_every == 2000


@pytest.mark.parametrize("name", ["paper.toml", "ablation.toml"])
def test_the_protocol_grids_hold_every_method_under_the_same_states(name: str) -> None:
    from cdi_rl.presets import ABLATIONS

    exp = load_experiment(ROOT / "experiments" / name)
    assert (len(exp.seeds), exp.budget, len(exp.novelties), len(exp.runs)) == (10, 100_000, 5, 500)
    if name == "paper.toml":  # CDI, its ablations of the paper and every paper baseline
        assert {"bimodel", "bimodel-paper", "rapidlearn", "hygoal", "sac-task", "ltlgo",
                "bridge"} <= set(exp.methods)  # fmt: skip
    else:  # bimodel, every aid off at once, and each aid off alone
        assert set(exp.methods) == {"bimodel", "bimodel-paper", *ABLATIONS}
    tasks = {(r.config.task.pool, r.config.task.held_out, r.config.task.pool_seed,
              r.config.task.held_out_seed) for r in exp.runs}  # fmt: skip
    assert tasks == {(50, 20, 1_000, 100_000)}  # one pool and one held-out set for all


def test_the_cli_and_backends_load_no_torch_sb3_or_ray() -> None:
    import subprocess
    import sys

    code = (
        "import sys, cdi_rl.cli.experiment, cdi_rl.experiments.backends\n"
        "print(sorted(m for m in ('torch', 'stable_baselines3', 'ray') if m in sys.modules))"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=ROOT
    )
    assert out.stdout.strip() == "[]"


@pytest.mark.parametrize("mark", ["config.toml", "adapt.json"])
def test_the_run_folder_of_cdi_train_or_cdi_adapt_is_refused(tmp_path: Path, mark: str) -> None:
    toml = tmp_path / "g.toml"
    toml.write_text(GOOD, encoding="utf-8")
    out = tmp_path / "run"
    out.mkdir()
    (out / mark).write_text("")
    result = CliRunner().invoke(main, [str(toml), "--out", str(out), "--report-only"])
    assert result.exit_code == 2 and result.stderr == (
        f"cdi-experiment: {out}: the folder holds a cdi-train or cdi-adapt run, not an "
        "experiment: choose another --out\n"
    )
    assert [p.name for p in out.iterdir()] == [mark]
