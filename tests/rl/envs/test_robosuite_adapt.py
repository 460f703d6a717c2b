"""CDI end to end on real robosuite and MuJoCo: every novelty, a short budget."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

pytest.importorskip("robosuite")

from cdi_rl.cdi.hybrid import HybridAgent
from cdi_rl.cdi.run_files import RunFiles
from cdi_rl.configs import config_from_dict
from cdi_rl.envs.registry import load_world

pytestmark = [pytest.mark.robosuite, pytest.mark.java]

FAILS = {  # novelty -> the base operator the hybrid agent sees fail
    "hole": "drop",
    "elevated": "reach_drop",
    "obstacle": "reach_drop",
    "locked": "reach_drop",
    "lightoff": "reach_pick",
}


@pytest.mark.parametrize("novelty", sorted(FAILS))
def test_the_whole_loop_runs_on_robosuite(novelty: str, tmp_path: Path) -> None:
    config = config_from_dict(
        {
            "steps": 120,
            "task": {"world": "robosuite", "novelty": novelty},
            "sac": {"net_arch": [16, 16], "batch_size": 16, "learning_starts": 30},
            "icm": {"feature_dim": 8, "encoder_hidden": [16], "model_hidden": [16]},
            "eval": {"every": 60},
            "cdi": {"prior_episodes": 1},
        }
    )
    agent = HybridAgent(config, load_world("robosuite", novelty), files=RunFiles(tmp_path))
    result = agent.run(0)
    assert result.steps[-1].action.split()[0] == f"({FAILS[novelty]}"
    (discovery,) = result.discoveries
    assert discovery.steps == 120 and discovery.rows
    info = json.loads((tmp_path / "cdi-0" / "discovery.json").read_text())
    assert info["failed"].startswith(f"({FAILS[novelty]} ")
    assert (tmp_path / "cdi-0" / "imaginary.pddl").stat().st_size > 0


def test_the_oracle_task_builds_on_robosuite() -> None:
    from cdi_plan.model import parse_atom
    from cdi_rl.configs import TaskConfig
    from cdi_rl.learning.task import make_task

    task = make_task(TaskConfig(world="robosuite", novelty="elevated"))
    assert task.failed == "reach_drop" and parse_atom("grasped(can)") in task.goal.positive
    assert task.waypoints.shape[1] == 3
