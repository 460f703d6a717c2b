"""cdi-adapt's convention: checks before the heavy imports, an earlier run kept unless told."""

from __future__ import annotations

from pathlib import Path

import pytest
from click.testing import CliRunner

from cdi_plan.exceptions import InputError
from cdi_rl.cli import adapt as adapt_cli
from cdi_rl.cli.adapt import main


def _run(*args: str) -> tuple[int, str, str]:
    res = CliRunner().invoke(main, list(args))
    assert res.exception is None or isinstance(res.exception, SystemExit), res.exception
    return res.exit_code, res.stdout, res.stderr


def _earlier_run(out: Path) -> None:
    (out / "locked" / "knowledge").mkdir(parents=True)
    (out / "locked" / "cdi-0").mkdir()
    (out / "locked" / "cdi-0" / "eval.csv").write_text("step\n")
    (out / "config.toml").write_text("steps = 100\n")
    (out / "adapt.json").write_text('{"novelties": []}\n')
    (out / "notes.txt").write_text("the user's own file")
    (out / "figures").mkdir()


def test_help_shows_defaults_and_exit_statuses() -> None:
    code, out, _ = _run("-h")
    text = " ".join(out.split())
    assert code == 0 and "[default: 100000; x>=1]" in text and "[default: locked]" in text
    assert "Exit status: 0 the task was completed" in text and "--overwrite" in text


def test_an_earlier_run_is_refused_without_overwrite(tmp_path: Path) -> None:
    _earlier_run(tmp_path)
    code, out, err = _run("--out", str(tmp_path), "--no-progress")
    assert (code, out) == (2, "")
    assert err == f"cdi-adapt: {tmp_path}: the folder holds an earlier run: pass --overwrite, " \
        "or choose another --out\n"  # fmt: skip
    assert (tmp_path / "adapt.json").read_text() == '{"novelties": []}\n'


def test_overwrite_removes_the_earlier_run_and_nothing_else(tmp_path: Path) -> None:
    from cdi_rl.cdi.adapt import prepare_folder

    _earlier_run(tmp_path)
    with pytest.raises(InputError, match="holds an earlier run: overwrite it"):
        prepare_folder(tmp_path)
    prepare_folder(tmp_path, overwrite=True)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["figures", "notes.txt"]
    prepare_folder(tmp_path / "new")
    assert (tmp_path / "new").is_dir()
    (tmp_path / "file").write_text("x")
    with pytest.raises(InputError, match="is a file, not a folder"):
        prepare_folder(tmp_path / "file", overwrite=True)


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--seed", "-1"], "invalid value for '--seed': -1 is not in the range"),
        (["--episode", "-3"], "invalid value for '--episode'"),
        (["--steps", "0"], "invalid value for '--steps'"),
        (["--novelty", ","], "--novelty ',' names no novelty"),
        (["--novelty", "locked,moon"], "unknown novelty 'moon'; valid names: base, elevated"),
        (["--world", "mars"], "unknown world 'mars'; valid names: robosuite, rooms, tabletop"),
        (
            ["--knowledge", "missing"],
            "invalid value for '--knowledge': Directory 'missing' does not exist",
        ),
    ],
)
def test_bad_options_are_one_line_exit_2(tmp_path: Path, args: list[str], message: str) -> None:
    code, out, err = _run(*args, "--out", str(tmp_path / "run"))
    assert (code, out) == (2, "") and err.startswith("cdi-adapt: ") and message in err, err
    assert err.count("\n") == 1 and not (tmp_path / "run").exists()


def test_a_config_that_is_not_utf8_is_one_line_exit_2(tmp_path: Path) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_bytes(b"[cdi]\neta = 0.5 # \xff\n")
    code, _, err = _run("--config", str(bad), "--out", str(tmp_path / "run"))
    assert code == 2
    assert err == f"cdi-adapt: {bad}:2:13: not UTF-8 text: byte 0xff (invalid start byte); " \
        "save the file as UTF-8\n"  # fmt: skip


@pytest.mark.java
def test_a_second_run_in_the_same_folder_needs_overwrite(tmp_path: Path) -> None:
    out = tmp_path / "run"
    args = ["--novelty", "base", "--out", str(out)]  # base: the known plan works, no learning
    code, stdout, err = _run(*args)
    assert code == 0, err
    assert "base: task completed, with its knowledge, no learning" in stdout
    (out / "notes.txt").write_text("mine")
    code, _, err = _run(*args)
    assert code == 2 and "holds an earlier run: pass --overwrite" in err
    code, _, err = _run(*args, "--overwrite")
    assert code == 0, err
    assert sorted(p.name for p in out.iterdir()) == ["adapt.json", "base", "config.toml",
                                                     "notes.txt"]  # fmt: skip


def test_resume_is_refused_with_the_reason_and_the_way_on(tmp_path: Path) -> None:
    code, stdout, stderr = _run("--resume", "--out", str(tmp_path / "run"))
    assert (code, stdout) == (2, "") and stderr.count("\n") == 1
    assert stderr.startswith("cdi-adapt: --resume: a CDI run cannot be resumed part-way")
    assert "--knowledge OUT/NOVELTY/knowledge" in stderr and not (tmp_path / "run").exists()


def test_an_interruption_says_how_to_go_on(tmp_path: Path) -> None:
    run = tmp_path / "run"
    names = ["locked", "lightoff", "hole"]
    again = f"{run} holds an incomplete run: run it again with --overwrite"
    assert adapt_cli._how_to_go_on(run, names, False) == again
    (run / "locked" / "knowledge").mkdir(parents=True)
    assert adapt_cli._how_to_go_on(run, names, False) == (
        f"{run} holds the finished locked; go on with: cdi-adapt --knowledge "
        f"{run / 'locked' / 'knowledge'} --novelty lightoff,hole --out NEW"
    )
    assert "cdi-adapt --reset-knowledge --novelty lightoff,hole" in adapt_cli._how_to_go_on(
        run, names, True
    )
    assert adapt_cli._how_to_go_on(run, ["locked"], False) == again
