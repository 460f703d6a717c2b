"""The console scripts' entry points: each a launcher; a Ctrl-C while importing is one line."""

from __future__ import annotations

import importlib
import sys
import types
from pathlib import Path

import pytest

from cdi_plan.io.toml import read_toml

ROOT = Path(__file__).resolve().parents[1]
SCRIPTS = read_toml(ROOT / "pyproject.toml")[0]["project"]["scripts"]
COMMANDS = {"cdi-learn-ops": "cdi_plan.cli.learn_ops", "cdi-walk": "cdi_plan.cli.walk",
            "cdi-eval": "cdi_plan.cli.evaluate", "cdi-plan": "cdi_plan.cli.plan",
            "cdi-world": "cdi_rl.cli.world", "cdi-rm": "cdi_rl.cli.rm",
            "cdi-train": "cdi_rl.cli.train", "cdi-adapt": "cdi_rl.cli.adapt",
            "cdi-experiment": "cdi_rl.cli.experiment"}  # fmt: skip
"""Each script's command module."""


def test_every_script_has_its_command() -> None:
    assert set(SCRIPTS) == set(COMMANDS)


class _Importing(types.ModuleType):
    """A command module still being imported when Ctrl-C arrives."""

    def __getattr__(self, name: str) -> object:
        raise KeyboardInterrupt


@pytest.mark.parametrize("script", sorted(SCRIPTS))
def test_ctrl_c_while_a_command_is_imported_is_one_line_and_130(
    script: str, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    module, _, function = SCRIPTS[script].partition(":")
    assert module.endswith(".cli.launch"), f"{script} is not started through a launcher"
    launcher = getattr(importlib.import_module(module), function)
    monkeypatch.setitem(sys.modules, COMMANDS[script], _Importing(COMMANDS[script]))
    with pytest.raises(SystemExit) as stop:
        launcher()
    assert stop.value.code == 130
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith(f"{script}: interrupted while starting")
