"""Configs: defaults, method presets, TOML loading, unknown keys named, round trips."""

from __future__ import annotations

import itertools
import subprocess
import sys
from dataclasses import FrozenInstanceError, fields
from pathlib import Path

import pytest

from cdi_plan.exceptions import InputError
from cdi_rl.configs import (
    METHODS,
    EvalConfig,
    ICMConfig,
    RewardsConfig,
    SACConfig,
    TaskConfig,
    TrainConfig,
    config_from_dict,
    config_to_dict,
    load_config,
    method_rewards,
)

SECTIONS = (ICMConfig, SACConfig, RewardsConfig, TaskConfig, EvalConfig, TrainConfig)


@pytest.mark.parametrize("cls", SECTIONS)
def test_every_field_has_a_docstring(cls: type) -> None:
    import ast
    import inspect

    tree = ast.parse(inspect.getsource(cls))
    body = tree.body[0].body  # type: ignore[attr-defined]
    documented = {
        node.target.id
        for node, nxt in itertools.pairwise(body)
        if isinstance(node, ast.AnnAssign)
        and isinstance(node.target, ast.Name)
        and isinstance(nxt, ast.Expr)
        and isinstance(nxt.value, ast.Constant)
    }
    assert documented == {f.name for f in fields(cls)}


def test_configs_are_frozen() -> None:
    with pytest.raises(FrozenInstanceError):
        SACConfig().gamma = 0.5  # type: ignore[misc]


def test_method_presets() -> None:
    sac, icm, prm, bim = (method_rewards(m) for m in ("sac", "icm", "prm", "bimodel"))
    assert (sac.machine, sac.combine, sac.curiosity, sac.crm, sac.shaping) == (
        "goal", "extrinsic", False, False, "none",
    )  # fmt: skip
    assert (icm.machine, icm.combine, icm.curiosity) == ("goal", "paper", True)
    assert (prm.machine, prm.combine, prm.curiosity, prm.crm) == ("plan", "extrinsic", False, True)
    assert (bim.machine, bim.combine, bim.curiosity, bim.crm) == ("plan", "paper", True, True)


def test_toml_overrides_the_preset_and_the_cli_overrides_toml(tmp_path: Path) -> None:
    cfg = tmp_path / "c.toml"
    cfg.write_text(
        'method = "prm"\nsteps = 10\n[sac]\nnet_arch = [32, 32]\ngamma = 1\n'
        '[rewards]\nshaping = "machine"\n[task]\nnovelty = "hole"\n',
        encoding="utf-8",
    )
    c = load_config(cfg, steps=99, novelty=None)
    assert c.method == "prm" and c.steps == 99 and c.task.novelty == "hole"
    assert c.sac.net_arch == (32, 32) and c.sac.gamma == 1.0 and isinstance(c.sac.gamma, float)
    assert c.rewards.shaping == "machine" and c.rewards.crm is True  # preset kept elsewhere
    c2 = load_config(cfg, method="bimodel", novelty="locked")
    assert c2.rewards.combine == "paper" and c2.task.novelty == "locked"


@pytest.mark.parametrize(
    ("text", "name", "line"),
    [
        ("[sac]\nlerning_rate = 0.1\n", "'sac.lerning_rate'", 2),
        ("[rewards]\ncombin = 'sum'\n", "'rewards.combin'", 2),
        ("seed = 1\nstepz = 3\n", "'stepz'", 2),
        ("[sac.extra]\nx = 1\n", "'sac.extra'", 1),
    ],
)
def test_unknown_keys_are_input_errors_naming_the_key_and_its_line(
    tmp_path: Path, text: str, name: str, line: int
) -> None:
    cfg = tmp_path / "bad.toml"
    cfg.write_text(text, encoding="utf-8")
    with pytest.raises(InputError, match=name) as err:
        load_config(cfg)
    assert err.value.path == str(cfg)
    assert str(err.value).startswith(f"{cfg}:{line}: unknown key")


@pytest.mark.parametrize(
    ("data", "message"),
    [
        ({"sac": {"batch_size": "big"}}, "'sac.batch_size' must be int"),
        ({"sac": {"batch_size": 1.5}}, "'sac.batch_size' must be int"),
        ({"rewards": {"combine": "max"}}, "'rewards.combine' must be one of"),
        ({"icm": {"beta": 2.0}}, "icm.beta must lie in"),
        ({"method": "ppo"}, "unknown method 'ppo'"),
        ({"sac": 3}, "'sac' must be a table"),
        ({"icm": {"normalise": 1}}, "'icm.normalise' must be bool"),
        ({"rewards": {"combine": "paper", "curiosity": False}}, "needs rewards.curiosity"),
    ],
)
def test_bad_values_are_input_errors(data: dict[str, object], message: str) -> None:
    with pytest.raises(InputError, match=message):
        config_from_dict(data)


def test_not_toml_and_missing_file(tmp_path: Path) -> None:
    bad = tmp_path / "x.toml"
    bad.write_text("[sac\n", encoding="utf-8")
    with pytest.raises(InputError, match="not valid TOML"):
        load_config(bad)
    with pytest.raises(InputError, match="cannot read"):
        load_config(tmp_path / "missing.toml")


def test_written_config_loads_back_equal(tmp_path: Path) -> None:
    from cdi_rl.learning.train import write_toml

    c = config_from_dict(
        {"sac": {"net_arch": [8], "ent_coef": 0.1}, "rewards": {"intrinsic_weight": 0.5}},
        method="icm",
        seed=3,
    )
    write_toml(config_to_dict(c), tmp_path / "c.toml")
    assert load_config(tmp_path / "c.toml") == c


def test_ent_coef_accepts_auto_or_a_number() -> None:
    assert config_from_dict({"sac": {"ent_coef": "auto"}}).sac.ent_coef == "auto"
    assert config_from_dict({"sac": {"ent_coef": 0.2}}).sac.ent_coef == 0.2


def test_importing_configs_loads_no_torch_and_cdi_rl_loads_no_sb3() -> None:
    code = (
        "import sys, cdi_plan, cdi_rl, cdi_rl.configs, cdi_rl.learning.rewards\n"
        "import cdi_rl.learning.task\n"
        "print(sorted(m for m in ('torch', 'stable_baselines3') if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_every_method_preset_sets_every_aid_and_bimodel_paper_turns_them_off() -> None:
    from cdi_rl.configs import CDIConfig, RewardsConfig, config_from_dict
    from cdi_rl.presets import AIDS, PRESETS

    assert set(PRESETS) == set(METHODS)
    for method, preset in PRESETS.items():
        for section, key, _ in AIDS.values():
            assert key in preset[section], (method, section, key)
    paper = config_from_dict({"method": "bimodel-paper"})
    for section, key, off in AIDS.values():
        assert getattr(getattr(paper, section), key) == off
    assert paper.rewards.combine == "paper" and paper.rewards.machine == "plan"
    assert paper.rewards.curiosity
    tuned = config_from_dict({"method": "bimodel"})
    assert tuned.cdi == CDIConfig() and tuned.rewards == RewardsConfig()  # the defaults
    on = config_from_dict({"method": "bimodel-paper", "cdi": {"explore": "landmarks"}})
    assert on.cdi.explore == "landmarks"  # one aid back: the config's key wins
