"""The benchmark's realisability check (``benchmarks/realise.py``) on a fixture domain."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

from cdi_plan.io.pddl_write import write_domain
from cdi_plan.io.transitions import iter_records, transition_to_json
from cdi_plan.learn import LearnerConfig, OperatorLearner
from cdi_plan.planning.walk import random_walk

ROOT = Path(__file__).resolve().parents[2]
DOMAIN = ROOT / "tests" / "fixtures" / "domains" / "ferry"


def _effects_domain(tmp_path: Path, **config) -> Path:  # type: ignore[no-untyped-def]
    problems = sorted(DOMAIN.glob("p*.pddl"))
    lines = []
    for record in random_walk(DOMAIN / "domain.pddl", problems, 600, seed=0):
        data = json.loads(transition_to_json(record.transition, record.objects))
        data.pop("action")
        lines.append(json.dumps(data))
    learner = OperatorLearner(LearnerConfig(mode="effects", **config))
    for r in iter_records(lines):
        learner.declare_objects(r.objects)
        learner.add(r.transition)
    out = tmp_path / "effects.pddl"
    write_domain(out, learner.domain())
    return out


@pytest.mark.java
def test_imagined_plans_of_an_effects_domain_are_realised_step_by_step(tmp_path: Path) -> None:
    sys.path.insert(0, str(ROOT / "benchmarks"))
    from realise import realise

    learned = _effects_domain(tmp_path)
    result = realise(learned, DOMAIN / "domain.pddl", DOMAIN / "s01.pddl", 60)
    assert result.status == "realisable", result
    assert result.realised == result.steps > 0


def test_a_step_no_true_action_takes_is_not_realised() -> None:
    sys.path.insert(0, str(ROOT / "benchmarks"))
    from realise import _follow, values_of

    from cdi_plan.planning.walk import _ProblemSim

    sim = _ProblemSim(DOMAIN / "domain.pddl", DOMAIN / "s01.pddl")
    state = sim.sim.get_initial_state()
    start = values_of(sim.snapshot(state))
    known = {str(key) for key, _ in sim.fluents}
    car = next(k for k in sorted(start) if k.startswith("(at c"))
    name = car.strip("()").split()[1]
    other = next(k for k in sorted(known) if k.startswith(f"(at {name} ") and k != car)
    moved = {k: v for k, v in start.items() if k != car} | {other: True}  # no ferry needed
    sailed = next(  # a real sailing: one true action leads there
        values_of(sim.snapshot(nxt))
        for action, params, _ in sim.groundings
        if action.name == "sail" and (nxt := sim.sim.apply(state, action, params)) is not None
    )
    assert _follow(sim, [start, sailed], known) == (1, "")
    assert _follow(sim, [start, moved], known) == (0, "step 1: no true action leads there")
