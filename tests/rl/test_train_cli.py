"""cdi-train: tiny runs through the CLI, the run folder, errors, and exact resume."""

from __future__ import annotations

import csv
import io
import zipfile
from pathlib import Path

import numpy as np
import pytest
import torch
from click.testing import CliRunner

from cdi_plan.io.transitions import iter_records
from cdi_rl.cli.train import main
from cdi_rl.configs import config_from_dict, load_config
from cdi_rl.learning.train import load_policy, train

TINY = """
[sac]
learning_starts = 60
batch_size = 16
net_arch = [16, 16]
buffer_size = 2000
[icm]
feature_dim = 4
encoder_hidden = [8]
model_hidden = [8]
[eval]
every = 100
checkpoint_every = 100
[task]
horizon = 40
"""


@pytest.fixture
def tiny(tmp_path: Path) -> Path:
    path = tmp_path / "tiny.toml"
    path.write_text(TINY, encoding="utf-8")
    return path


def run_cli(*args: str) -> tuple[int, str, str]:
    result = CliRunner().invoke(main, list(args))
    return result.exit_code, result.stdout, result.stderr


def eval_rows(path: Path) -> list[dict[str, str]]:
    with path.open(encoding="utf-8") as f:
        return list(csv.DictReader(f))


def test_a_tiny_bimodel_run_writes_the_run_folder(tmp_path: Path, tiny: Path) -> None:
    out = tmp_path / "run"
    code, stdout, stderr = run_cli(
        "--world", "tabletop", "--novelty", "locked", "--method", "bimodel", "--steps", "250",
        "--seed", "1", "--config", str(tiny), "--out", str(out), "--no-tensorboard",
    )  # fmt: skip
    assert code == 0, stderr
    assert "bimodel on locked: 250 steps" in stdout and "success rate" in stdout
    assert "250/250 steps" in stderr  # the progress bar
    for name in ("config.toml", "task.json", "eval.csv", "transitions.jsonl", "final_model.zip",
                 "summary.json", "checkpoint/model.zip", "checkpoint/replay.pkl",
                 "checkpoint/state.pt"):  # fmt: skip
        assert (out / name).is_file(), name
    rows = eval_rows(out / "eval.csv")
    assert [int(r["step"]) for r in rows] == [100, 200, 250]
    assert all(0.0 <= float(r["success_rate"]) <= 1.0 for r in rows)
    saved = load_config(out / "config.toml")
    assert saved == load_config(tiny, method="bimodel", steps=250, seed=1, novelty="locked")
    with (out / "transitions.jsonl").open(encoding="utf-8") as f:
        records = list(iter_records(f))
    assert records and all(r.transition.state != r.transition.next_state for r in records)
    assert '"reach_drop"' in (out / "task.json").read_text(encoding="utf-8")
    policy = load_policy(out / "final_model.zip")
    obs = np.zeros(44, np.float32)  # 40 world features + 4 machine states
    action, _ = policy.predict(obs, deterministic=True)
    assert action.shape == (4,)


def test_an_existing_run_folder_needs_resume(tmp_path: Path, tiny: Path) -> None:
    out = tmp_path / "run"
    args = ["--method", "sac", "--steps", "80", "--config", str(tiny), "--out", str(out),
            "--no-progress"]  # fmt: skip
    assert run_cli(*args)[0] == 0
    code, _, stderr = run_cli(*args)
    assert code == 2 and "already holds a run" in stderr


def test_unknown_config_key_exits_2_naming_it(tmp_path: Path) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text("[sac]\nlerning_rate = 0.1\n", encoding="utf-8")
    code, _, stderr = run_cli("--config", str(bad), "--out", str(tmp_path / "r"))
    assert code == 2 and "'sac.lerning_rate'" in stderr and str(bad) in stderr


def test_unknown_novelty_exits_2(tmp_path: Path) -> None:
    code, _, stderr = run_cli("--novelty", "flood", "--steps", "10", "--out", str(tmp_path / "r"))
    assert code == 2 and "flood" in stderr


def _params(path: Path) -> dict[str, torch.Tensor]:
    with zipfile.ZipFile(path) as z:
        params: dict[str, torch.Tensor] = torch.load(
            io.BytesIO(z.read("policy.pth")), weights_only=True
        )
    return params


@pytest.mark.parametrize("method", ["bimodel", "prm"])
def test_resume_reproduces_the_uninterrupted_run(tmp_path: Path, tiny: Path, method: str) -> None:
    full, cut = tmp_path / "full", tmp_path / "cut"
    cfg = load_config(tiny, method=method, steps=330, seed=2)
    train(cfg, full, tensorboard=False)
    # "interrupted" run: stops at 230 steps; its last checkpoint is at an episode boundary
    train(load_config(tiny, method=method, steps=230, seed=2), cut, tensorboard=False)
    step = torch.load(cut / "checkpoint" / "state.pt", weights_only=False)["step"]
    assert 100 <= step <= 230
    result = train(cfg, cut, resume=True, tensorboard=False)
    assert result.resumed_from == step and result.steps == 330
    a, b = _params(full / "final_model.zip"), _params(cut / "final_model.zip")
    assert a.keys() == b.keys()
    for k in a:
        torch.testing.assert_close(a[k], b[k], rtol=0, atol=0, msg=k)
    keep = ("step", "success_rate", "mean_return", "mean_length", "train_reward", "icm_loss")
    ra, rb = eval_rows(full / "eval.csv"), eval_rows(cut / "eval.csv")
    assert [{k: r[k] for k in keep} for r in ra] == [{k: r[k] for k in keep} for r in rb]
    ta = (full / "transitions.jsonl").read_text(encoding="utf-8").splitlines()
    tb = (cut / "transitions.jsonl").read_text(encoding="utf-8").splitlines()
    strip = [line.split('"episode"')[0] for line in ta]
    assert strip == [line.split('"episode"')[0] for line in tb]


def test_resume_from_the_cli_reads_the_saved_config(tmp_path: Path, tiny: Path) -> None:
    out = tmp_path / "run"
    assert run_cli("--method", "prm", "--steps", "150", "--config", str(tiny), "--out", str(out),
                   "--no-progress")[0] == 0  # fmt: skip
    code, stdout, stderr = run_cli("--resume", "--steps", "220", "--out", str(out), "--no-progress")
    assert code == 0, stderr
    assert "prm on locked: 220 steps (resumed from step" in stdout
    assert int(eval_rows(out / "eval.csv")[-1]["step"]) == 220


def test_train_refuses_nothing_to_resume_and_starts_fresh(tmp_path: Path, tiny: Path) -> None:
    cfg = config_from_dict({"eval": {"every": 50}, "sac": {"learning_starts": 20}}, method="sac",
                           steps=60)  # fmt: skip
    result = train(cfg, tmp_path / "r", resume=True, tensorboard=False)
    assert result.resumed_from is None and result.steps == 60
