"""``cdi-world``: traces, exit codes, pictures, recordings."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
from click.testing import CliRunner

from cdi_rl.cli.world import main
from tests.processes import DEADLINE


def _run(*args: str) -> tuple[int, str, str]:
    result = CliRunner().invoke(main, list(args))
    return result.exit_code, result.stdout, result.stderr


def test_oracle_on_locked_renders_and_succeeds(tmp_path: Path) -> None:
    pytest.importorskip("matplotlib")
    picture = tmp_path / "out.png"
    code, out, _ = _run("--novelty", "locked", "--oracle", "--render", str(picture))
    assert code == 0, out
    assert "unlock" in out and "-(locked door)" in out and "+(open door)" in out
    assert "success: 1/1 episodes" in out
    assert picture.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_base_plan_on_a_novelty_fails_with_exit_1() -> None:
    code, out, _ = _run("--novelty", "obstacle", "--episodes", "2")
    assert code == 1
    assert out.count("FAILED at reach_drop") == 2 and "success: 0/2 episodes" in out


def test_unknown_novelty_exits_2_with_the_valid_names() -> None:
    code, _, err = _run("--novelty", "moon")
    assert code == 2
    assert "unknown novelty 'moon'" in err and "lightoff" in err


def test_bad_grid_exits_2() -> None:
    code, _, err = _run("--grid", "-1")
    assert code == 2 and "--grid" in err


def test_record_labelled(tmp_path: Path) -> None:
    path = tmp_path / "t.jsonl"
    code, _, _ = _run("--record", str(path), "--labelled", "--episodes", "3", "--fluents")
    assert code == 0
    records = [json.loads(line) for line in path.read_text().splitlines()]
    assert len(records) == 12 and {r["episode"] for r in records} == {"0", "1", "2"}


def test_module_runs_as_a_script() -> None:
    proc = subprocess.run(
        [sys.executable, "-m", "cdi_rl.cli.world", "--novelty", "lightoff", "--oracle"],
        capture_output=True, text=True, timeout=DEADLINE, check=False,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    assert "light_on" in proc.stdout


def test_help_shows_defaults_and_exit_statuses() -> None:
    code, out, _ = _run("-h")
    text = " ".join(out.split())
    assert code == 0 and "[default: 1/100]" in text and "Exit status: 0 every episode" in text


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--seed", "-1"], "invalid value for '--seed': -1 is not in the range"),
        (["--seed", "4294967295", "--episodes", "2"], "goes past seed 4294967295"),
        (["--grid", "1/0"], "invalid value for '--grid': '1/0' is not a number"),
        (["--world", "mars"], "unknown world 'mars'"),
    ],
)
def test_bad_options_are_one_line_exit_2(args: list[str], message: str) -> None:
    code, out, err = _run(*args)
    assert (code, out) == (2, "") and err.startswith("cdi-world: ") and message in err, err
    assert err.count("\n") == 1


def test_record_keeps_the_old_file_when_the_run_fails(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import cdi_rl.cli.world as world_cli

    path = tmp_path / "t.jsonl"
    path.write_text("precious\n")
    real = world_cli.run_plan
    calls: list[int] = []

    def crash_in_the_second_episode(*args: object, **kwargs: object) -> object:
        calls.append(1)
        if len(calls) == 2:
            raise KeyboardInterrupt
        return real(*args, **kwargs)  # type: ignore[arg-type]

    monkeypatch.setattr(world_cli, "run_plan", crash_in_the_second_episode)
    code, _, err = _run("--record", str(path), "--episodes", "3")
    assert (code, err) == (130, "cdi-world: interrupted\n")
    assert path.read_text() == "precious\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["t.jsonl"]  # no temporary left


def test_record_replaces_the_file_at_the_end_keeping_its_mode(tmp_path: Path) -> None:
    path = tmp_path / "t.jsonl"
    path.write_text("old\n")
    path.chmod(0o640)
    assert _run("--record", str(path), "--novelty", "lightoff", "--oracle")[0] == 0
    lines = path.read_text().splitlines()
    assert lines and "old" not in lines and all(json.loads(line)["state"] for line in lines)
    assert path.stat().st_mode & 0o777 == 0o640


@pytest.mark.parametrize("option", ["--record", "--render"])
def test_outputs_that_cannot_be_written_are_refused_before_running(
    tmp_path: Path, option: str
) -> None:
    for target, why in [(tmp_path / "no" / "x", "the folder"), (tmp_path, "is a folder")]:
        code, out, err = _run(option, str(target))
        assert (code, out) == (2, "") and err.startswith(f"cdi-world: {target}") and why in err


def test_dash_records_to_standard_output_and_moves_the_trace_to_standard_error() -> None:
    from cdi_plan.io.transitions import iter_records

    code, out, err = _run("--novelty", "locked", "--oracle", "--record", "-", "--labelled")
    assert code == 0 and "success: 1/1 episodes" in err and "success" not in out.split("{")[0]
    records = list(iter_records(out.splitlines(), "<stdout>"))
    assert [str(r.transition.action) for r in records][-1] == "(drop gripper can drop_bin)"
    code, _, err = _run("--record", "-", "--render", "-")
    assert code == 2 and "cannot both be standard output" in err


def test_dash_renders_the_png_to_standard_output() -> None:
    pytest.importorskip("matplotlib")
    result = CliRunner().invoke(main, ["--render", "-"])
    assert result.exit_code == 0 and result.stdout_bytes[:8] == b"\x89PNG\r\n\x1a\n"
    assert "success: 1/1 episodes" in result.stderr and "picture:" not in result.stderr


@pytest.mark.parametrize("size", ["1e400", "1e-400", "0"])
def test_a_grid_out_of_range_is_refused(size: str) -> None:
    code, out, err = _run("--grid", size)
    assert (code, out) == (2, "") and err.startswith("cdi-world: invalid value for '--grid'")


def test_render_without_a_suffix_writes_the_png_it_names(tmp_path: Path) -> None:
    pytest.importorskip("matplotlib")
    code, out, _ = _run("--render", str(tmp_path / "pic"))
    assert code == 0 and out.endswith(f"picture: {tmp_path / 'pic.png'}\n")
    assert [p.name for p in tmp_path.iterdir()] == ["pic.png"]
    assert (tmp_path / "pic.png").read_bytes()[:4] == b"\x89PNG"
