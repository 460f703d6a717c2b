from __future__ import annotations

import json
from pathlib import Path

import pytest
from click.testing import CliRunner

from cdi_plan.model import FluentMap, State, parse_atom
from cdi_rl.cli.rm import main
from cdi_rl.rm.io import read_json

ROOT = Path(__file__).parent.parent.parent


def _plan_json(tmp_path: Path) -> Path:
    plan = {
        "status": "found",
        "initial_state": {"facts": ["(at can pick)"], "fluents": {"(d can)": "3/2"}},
        "steps": [
            {
                "action": "(grab can)",
                "state": {"facts": ["(grasped can)"], "fluents": {"(d can)": 0}},
            },
            {
                "action": "(put can)",
                "state": {"facts": ["(at can bin)"], "fluents": {"(d can)": 0}},
            },
        ],
    }
    path = tmp_path / "plan.json"
    path.write_text(json.dumps(plan))
    return path


def test_builds_a_machine_from_a_plan(tmp_path: Path) -> None:
    out = tmp_path / "rm.json"
    result = CliRunner().invoke(main, ["--from-plan", str(_plan_json(tmp_path)), "-o", str(out)])
    assert result.exit_code == 0, result.output
    rm = read_json(out)
    u = rm.initial
    for facts in (["(grasped can)"], ["(at can bin)"]):
        state = State(
            frozenset(parse_atom(a) for a in facts), FluentMap({parse_atom("(d can)"): 0})
        )
        u, reward = rm.step(u, state)
        assert reward > 0
    assert u in rm.accepting


@pytest.mark.parametrize(
    "text, message",
    [
        ('{"status": "timeout"}', "the plan's status is 'timeout', not 'found'"),
        ("{", "not valid JSON"),
        ('{"status": "found", "steps": []}', "not a plan written by 'cdi-plan --json'"),
    ],
)
def test_bad_plans_exit_2(tmp_path: Path, text: str, message: str) -> None:
    path = tmp_path / "plan.json"
    path.write_text(text)
    result = CliRunner().invoke(main, ["--from-plan", str(path)])
    assert result.exit_code == 2 and message in result.output


@pytest.mark.java
def test_cdi_plan_json_feeds_cdi_rm(tmp_path: Path) -> None:
    from cdi_plan.cli.plan import main as plan_main

    planned = CliRunner().invoke(
        plan_main,
        [str(ROOT / "domains/pickplace.pddl"), str(ROOT / "problems/pickplace.pddl"), "--json"],
    )
    assert planned.exit_code == 0, planned.output
    path = tmp_path / "plan.json"
    path.write_text(planned.output)
    result = CliRunner().invoke(main, ["--from-plan", str(path)])
    assert result.exit_code == 0, result.output
    assert len(json.loads(result.output)["states"]) >= 5
