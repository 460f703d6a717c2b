"""The CLI convention every cdi command shares (cdi_plan.cli.common)."""

from __future__ import annotations

import errno
import os
from pathlib import Path
from typing import ClassVar

import click
import pytest
from click.testing import CliRunner

from cdi_plan.cli import common
from cdi_plan.cli.common import (
    NO_RESULT,
    TIMEOUT,
    CdiCommand,
    Failure,
    Seconds,
    check_outputs,
)
from cdi_plan.exceptions import InputError, PlanningError


def _command(action: object) -> click.Command:
    @click.command(name="cdi-toy", cls=CdiCommand)
    @click.argument("path", default="in.txt")
    @click.option("--timeout", type=Seconds(), default=60.0, help="Seconds.")
    @click.option("--count", type=click.IntRange(min=0), default=3, help="How many.")
    def toy(path: str, timeout: float, count: int) -> int | None:
        """A toy command."""
        if callable(action):
            return action()  # type: ignore[no-any-return]
        return None

    return toy


def _run(action: object, *args: str) -> tuple[int, str, str]:
    res = CliRunner().invoke(_command(action), list(args))
    assert not isinstance(res.exception, BaseException) or isinstance(res.exception, SystemExit)
    return res.exit_code, res.stdout, res.stderr


def _raise(error: BaseException) -> object:
    def action() -> None:
        raise error

    return action


@pytest.mark.parametrize(
    ("error", "code", "line"),
    [
        (InputError("bad atom", "t.jsonl", 3, 7), 2, "cdi-toy: t.jsonl:3:7: bad atom"),
        (InputError("no such file", "p.pddl"), 2, "cdi-toy: p.pddl: no such file"),
        (PlanningError("Java is not on PATH"), 2, "cdi-toy: Java is not on PATH"),
        (Failure("unsolvable: no plan", NO_RESULT), 1, "cdi-toy: unsolvable: no plan"),
        (Failure("timeout: 60 s", TIMEOUT), 3, "cdi-toy: timeout: 60 s"),
        (KeyboardInterrupt(), 130, "cdi-toy: interrupted"),
        (
            OSError(errno.ENOSPC, "No space left on device", "out.jsonl"),
            2,
            "cdi-toy: out.jsonl: No space left on device",
        ),
        (InputError("two\nlines"), 2, "cdi-toy: two lines"),
    ],
)
def test_errors_are_one_line_with_the_command_name(
    error: BaseException, code: int, line: str
) -> None:
    assert _run(_raise(error)) == (code, "", line + "\n")


def test_the_callback_returns_its_exit_status() -> None:
    assert _run(lambda: NO_RESULT)[0] == 1
    assert _run(lambda: None) == (0, "", "")


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--timeout", "inf"], "invalid value for '--timeout': 'inf' is not a number of seconds"),
        (["--timeout", "nan"], "'nan' is not a number of seconds"),
        (["--timeout", "1e30"], "'1e30' is not a number of seconds"),
        (["--timeout", "-1"], "'-1' is not a number of seconds"),
        (["--timeout", "soon"], "'soon' is not a number of seconds"),
        (["--count", "-1"], "invalid value for '--count'"),
        (["--bogus"], "no such option"),
        (["a", "b"], "got unexpected extra argument (b)"),
    ],
)
def test_usage_errors_are_one_line_exit_2(args: list[str], message: str) -> None:
    code, out, err = _run(None, *args)
    assert (code, out) == (2, "")
    assert err.startswith("cdi-toy: ") and message in err, err
    assert err.endswith("(see cdi-toy --help)\n") and err.count("\n") == 1


def test_help_shows_the_defaults_and_exits_0() -> None:
    for flag in ("-h", "--help"):
        code, out, _ = _run(None, flag)
        assert code == 0 and "[default: 60.0]" in out and "[default: 3; x>=0]" in out


def test_seconds_accepts_finite_positive_numbers() -> None:
    assert Seconds().convert("0.5", None, None) == 0.5
    assert Seconds().convert(60, None, None) == 60.0


def test_check_outputs(tmp_path: Path) -> None:
    src = tmp_path / "s.jsonl"
    src.write_text("x")
    link = tmp_path / "l.jsonl"
    link.symlink_to(src)
    hard = tmp_path / "h.jsonl"
    os.link(src, hard)
    check_outputs({"-o": str(tmp_path / "new.pddl"), "--report": None}, [str(src), "-"])
    check_outputs({"-o": "-"}, ["-"])
    for out in (src, link, hard):
        with pytest.raises(Failure, match=r"-o is the input \S+s\.jsonl: writing it would"):
            check_outputs({"-o": str(out)}, [str(src)])
    with pytest.raises(Failure, match="-o and --report name the same file"):
        check_outputs({"-o": str(tmp_path / "x"), "--report": str(tmp_path / "x")})
    with pytest.raises(Failure, match="-o and --report cannot both be standard output"):
        check_outputs({"-o": "-", "--report": "-"})
    with pytest.raises(InputError, match="is a folder"):
        check_outputs({"-o": str(tmp_path)})


def test_every_planning_command_documents_its_defaults_and_exit_statuses() -> None:
    from cdi_plan.cli.evaluate import main as evaluate
    from cdi_plan.cli.learn_ops import main as learn_ops
    from cdi_plan.cli.plan import main as plan
    from cdi_plan.cli.walk import main as walk

    for command, default in [
        (learn_ops, "[default: auto]"),
        (walk, "[default: 1000; x>=0]"),
        (evaluate, "[default: enhsp]"),
        (plan, "[default: 60.0]"),
    ]:
        res = CliRunner().invoke(command, ["--help"])
        text = " ".join(res.stdout.split())
        assert res.exit_code == 0 and default in text, text
        assert "Exit status: 0 " in text and "2 bad input" in text and "--no-progress" in text


class _FakeBar:
    made: ClassVar[list[dict[str, object]]] = []

    def __init__(self, **kwargs: object) -> None:
        self.made.append(kwargs)
        self.n = 0.0

    def update(self, n: float) -> None:
        self.n += n

    def close(self) -> None:
        self.made.append({"closed": self.n})


def test_progress_is_shown_on_a_terminal_only_and_never_with_no_progress(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    import sys

    import tqdm

    from cdi_plan.cli.common import progress

    monkeypatch.setattr(tqdm, "tqdm", _FakeBar)
    _FakeBar.made.clear()
    assert list(progress(range(3), enabled=True, total=3)) == [0, 1, 2]
    assert _FakeBar.made == []  # standard error is not a terminal here
    monkeypatch.setattr(sys.stderr, "isatty", lambda: True, raising=False)
    assert list(progress(range(3), enabled=False, total=3)) == [0, 1, 2]
    assert _FakeBar.made == []  # --no-progress
    assert list(progress(range(3), enabled=True, total=3, desc="walking")) == [0, 1, 2]
    assert _FakeBar.made[0]["file"] is sys.stderr and _FakeBar.made[0]["desc"] == "walking"
    assert _FakeBar.made[-1] == {"closed": 3.0}


@pytest.mark.parametrize(
    ("error", "code", "line"),
    [
        (KeyboardInterrupt(), 130, "cdi-toy: interrupted: kept 3 steps"),
        (common._Terminated(), 143, "cdi-toy: terminated: kept 3 steps"),
    ],
)
def test_a_note_says_what_an_interruption_kept(error: BaseException, code: int, line: str) -> None:
    kept: list[int] = []

    def action() -> None:
        with common.on_interrupt(lambda: f"kept {len(kept)} steps"):
            kept.extend([1, 2, 3])  # the note sees the state the stack unwound to
            raise error

    assert _run(action) == (code, "", line + "\n")


def test_an_empty_output_name_is_refused_naming_the_option() -> None:
    with pytest.raises(Failure, match=r"^-o '': an empty name is not a file cdi can write$"):
        check_outputs({"-o": ""})
