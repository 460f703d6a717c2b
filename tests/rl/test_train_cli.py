"""cdi-train: tiny runs through the CLI, the run folder, errors, and exact resume."""

from __future__ import annotations

import csv
import io
import os
import signal
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
import torch
from click.testing import CliRunner

from cdi_plan.io.transitions import iter_records
from cdi_rl.cli import train as train_cli
from cdi_rl.cli.train import main
from cdi_rl.configs import config_from_dict, config_to_dict, load_config
from cdi_rl.learning.train import load_policy, train, write_toml
from tests.processes import DEADLINE, wait_until

ROOT = Path(__file__).resolve().parents[2]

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


def test_a_tiny_bimodel_run_writes_the_run_folder(
    tmp_path: Path, tiny: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # as on a terminal: the progress line is drawn on standard error
    monkeypatch.setattr(train_cli, "progress_stream", lambda off: None if off else sys.stderr)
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


def _saved_run(out: Path, tiny: Path, *, eval_csv: bool = True, **overrides: object) -> None:
    """Make ``out`` look like a run stopped before its first checkpoint."""
    out.mkdir(parents=True)
    write_toml(config_to_dict(load_config(tiny, **overrides)), out / "config.toml")
    if eval_csv:
        (out / "eval.csv").write_text("step,success_rate\n", encoding="utf-8")


def test_an_existing_run_folder_needs_resume(tmp_path: Path, tiny: Path) -> None:
    out = tmp_path / "run"
    _saved_run(out, tiny, method="sac", steps=80)
    code, stdout, stderr = run_cli("--config", str(tiny), "--out", str(out))
    assert (code, stdout) == (2, "")
    assert stderr == f"cdi-train: {out}: the folder holds an earlier run: go on with --resume, " \
        "or choose another --out\n"  # fmt: skip


@pytest.mark.parametrize("state", ["missing", "empty", "not a run"])
def test_resume_needs_a_run_to_resume(tmp_path: Path, state: str) -> None:
    out = tmp_path / "run"
    if state != "missing":
        out.mkdir()
    if state == "not a run":
        (out / "notes.txt").write_text("mine", encoding="utf-8")
    code, _, stderr = run_cli("--resume", "--out", str(out))
    assert code == 2 and stderr.count("\n") == 1, stderr
    why = {"missing": "does not exist", "empty": "is empty", "not a run": "holds no run"}[state]
    assert stderr.startswith(f"cdi-train: {out}: ") and why in stderr
    assert state != "missing" or not out.exists()


def test_resume_refuses_options_that_change_the_run(tmp_path: Path, tiny: Path) -> None:
    out = tmp_path / "run"
    _saved_run(out, tiny, method="prm", steps=80)
    code, _, stderr = run_cli("--resume", "--out", str(out), "--method", "sac")
    assert code == 2
    assert "whose method is 'prm', not 'sac': only --steps may change" in stderr


def test_a_run_stopped_before_its_first_checkpoint_resumes_from_scratch(
    tmp_path: Path, tiny: Path
) -> None:
    out = tmp_path / "run"
    _saved_run(out, tiny, method="sac", steps=80)
    (out / "transitions.jsonl").write_text("half a line", encoding="utf-8")
    code, stdout, stderr = run_cli("--resume", "--out", str(out), "--no-tensorboard")
    assert code == 0, stderr
    assert "sac on locked: 80 steps, success rate" in stdout and "resumed" not in stdout
    assert [int(r["step"]) for r in eval_rows(out / "eval.csv")] == [80]
    assert "half a line" not in (out / "transitions.jsonl").read_text(encoding="utf-8")


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--seed", "-1"], "invalid value for '--seed': -1 is not in the range 0<=x<=4294967295"),
        (["--steps", "0"], "invalid value for '--steps'"),
        (["--world", "mars"], "unknown world 'mars'; valid names: robosuite, rooms, tabletop"),
        (["--world", "rooms"], "--world rooms: cdi-train learns the pick-and-place task only"),
        (["--novelty", "base"], "--novelty base breaks no operator"),
    ],
)
def test_bad_options_exit_2_with_one_line(tmp_path: Path, args: list[str], message: str) -> None:
    code, _, stderr = run_cli(*args, "--out", str(tmp_path / "r"))
    assert code == 2 and stderr.startswith("cdi-train: ") and stderr.count("\n") == 1
    assert message in stderr, stderr
    assert not (tmp_path / "r").exists()


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("[sac]\nlearning_rate = -0.001\n", ":2: sac.learning_rate must be positive"),
        ("[sac]\n\nnet_arch = [64, -64]\n", ":3: sac.net_arch: layer sizes must be positive"),
        ("[icm]\nencoder_hidden = [0]\n", ":2: icm.encoder_hidden and icm.model_hidden"),
        ("[sac]\ntau = inf\n", ":2: 'sac.tau' must be a finite number, not inf"),
        ("seed = -1\n", ":1: 'seed' must lie in [0, 4294967295], not -1"),
        ("steps = 10\n[sac]\n# caf\xe9\n", ":3:6: not UTF-8 text: byte 0xe9"),
        ("steps = \n", ":1:9: not valid TOML: Invalid value"),
    ],
)
def test_bad_configs_exit_2_before_any_folder_is_made(
    tmp_path: Path, text: str, message: str
) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_bytes(text.encode("latin-1"))
    out = tmp_path / "run"
    code, _, stderr = run_cli("--config", str(bad), "--out", str(out))
    assert code == 2 and stderr.startswith(f"cdi-train: {bad}{message}"), stderr
    assert stderr.count("\n") == 1 and not out.exists()


_QUICK_ERROR = """
import sys
from {module} import main
try:
    main({args!r})
except SystemExit as e:
    print(e.code, sorted(m for m in ("torch", "stable_baselines3", "unified_planning")
                         if m in sys.modules))
"""


@pytest.mark.parametrize(
    ("module", "args"),
    [
        ("cdi_rl.cli.train", ["--novelty", "flood"]),
        ("cdi_rl.cli.train", ["--world", "mars"]),
        ("cdi_rl.cli.adapt", ["--novelty", "locked,flood"]),
        ("cdi_rl.cli.adapt", ["--world", "mars"]),
    ],
)
def test_names_are_checked_before_torch_sb3_or_the_planner_load(
    module: str, args: list[str]
) -> None:
    code = _QUICK_ERROR.format(module=module, args=args)
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                          timeout=120, check=False)  # fmt: skip
    assert proc.stdout.strip() == "2 []", proc.stdout + proc.stderr
    assert proc.stderr.count("\n") == 1 and "unknown" in proc.stderr


def test_unknown_config_key_exits_2_naming_it(tmp_path: Path) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text("[sac]\nlerning_rate = 0.1\n", encoding="utf-8")
    code, _, stderr = run_cli("--config", str(bad), "--out", str(tmp_path / "r"))
    assert code == 2 and "'sac.lerning_rate'" in stderr and str(bad) in stderr


def test_unknown_novelty_exits_2(tmp_path: Path) -> None:
    code, _, stderr = run_cli("--novelty", "flood", "--steps", "10", "--out", str(tmp_path / "r"))
    assert code == 2 and stderr.startswith("cdi-train: unknown novelty 'flood'; valid names:")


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


def _learning(out: Path, tiny: Path) -> subprocess.Popen[str]:
    """Start a long run whose only checkpoint can be the one a signal asks for."""
    config = out.parent / "long.toml"
    text = tiny.read_text(encoding="utf-8")
    config.write_text(text.replace("checkpoint_every = 100", "checkpoint_every = 100000"))
    proc = subprocess.Popen(
        [sys.executable, "-m", "cdi_rl.cli.train", "--method", "sac", "--steps", "100000",
         "--config", str(config), "--out", str(out), "--no-tensorboard"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),  # as from a terminal
    )  # fmt: skip
    record = out / "transitions.jsonl"  # written as steps are taken, in 8 KiB blocks

    def stepping() -> bool:
        return record.is_file() and record.stat().st_size > 0

    wait_until(stepping, proc, "the run took its first steps")
    return proc


@pytest.mark.parametrize(("sig", "code"), [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_a_signal_writes_a_checkpoint_that_resumes(
    tmp_path: Path, tiny: Path, sig: int, code: int
) -> None:
    out = tmp_path / "run"
    proc = _learning(out, tiny)
    proc.send_signal(sig)
    _, stderr = proc.communicate(timeout=DEADLINE)
    step = torch.load(out / "checkpoint" / "state.pt", weights_only=False)["step"]
    assert proc.returncode == code and 0 < step < 100000
    assert sorted(p.name for p in out.iterdir()) == [
        "checkpoint", "config.toml", "eval.csv", "task.json", "transitions.jsonl"
    ]  # fmt: skip
    how = "interrupted" if sig == signal.SIGINT else "terminated"
    assert stderr == (
        f"cdi-train: {how}: checkpoint at step {step} in {out / 'checkpoint'}; go on with: "
        f"cdi-train --resume --out {out}\n"
    )
    if sig == signal.SIGTERM:
        return
    code, stdout, stderr = run_cli("--resume", "--out", str(out), "--steps", str(step + 30))
    assert code == 0, stderr
    assert f"sac on locked: {step + 30} steps (resumed from step {step})" in stdout


def test_a_missing_dependency_is_one_line_exit_2(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setitem(sys.modules, "cdi_rl.learning.train", None)  # as if SB3 were missing
    code, _, stderr = run_cli("--out", str(tmp_path / "run"))
    assert code == 2 and stderr.startswith("cdi-train: import of cdi_rl.learning.train halted")
    assert stderr.count("\n") == 1


def test_an_interruption_says_how_to_go_on(tmp_path: Path) -> None:
    run = tmp_path / "run"
    assert train_cli._how_to_go_on(run) == "the run had not started"
    run.mkdir()
    (run / "config.toml").write_text("")
    assert train_cli._how_to_go_on(run) == (
        f"no checkpoint yet: cdi-train --resume --out {run} starts the run again"
    )
