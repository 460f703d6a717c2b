"""The learner on real IPC domains: random walks, learn, compare with the true domain."""

from __future__ import annotations

from pathlib import Path

import pytest

from cdi_plan.evaluate import evaluate_files
from cdi_plan.io.pddl_write import write_domain
from cdi_plan.io.transitions import iter_records, transition_to_json
from cdi_plan.learn import OperatorLearner
from cdi_plan.planning.walk import random_walk

DOMAINS = Path(__file__).parent.parent / "fixtures" / "domains"
NAMES = sorted(p.name for p in DOMAINS.iterdir() if (p / "domain.pddl").exists())
_RESULTS: dict[str, tuple[float, float]] = {}


def _walk(name: str, n: int = 1000) -> list:
    folder = DOMAINS / name
    problems = sorted(folder.glob("p*.pddl"))
    walk = random_walk(folder / "domain.pddl", problems, n, seed=0)
    lines = (transition_to_json(r.transition, r.objects) for r in walk)
    return list(iter_records(lines, f"{name}-walk"))


@pytest.mark.parametrize("name", NAMES)
def test_real_domain_is_learned_and_reproduces_its_data(name: str, tmp_path: Path) -> None:
    records = _walk(name)
    learner = OperatorLearner()
    for r in records:
        learner.declare_objects(r.objects)
        learner.add(r.transition)
    domain = learner.domain()
    for r in records:  # soundness on the training data
        t = r.transition
        op = domain.operator(t.action.name)
        assert op.applicable(t.state, t.action.args), t
        assert op.apply(t.state, t.action.args).facts == t.next_state.facts, t
    learned = tmp_path / "learned.pddl"
    write_domain(learned, domain)
    report = evaluate_files(learned, DOMAINS / name / "domain.pddl")
    assert report.recall >= 0.85 and report.precision >= 0.75, report
    _RESULTS[name] = (report.precision, report.recall)


def test_mean_quality_meets_the_target() -> None:
    if len(_RESULTS) < len(NAMES):
        pytest.skip("needs the per-domain tests of this module to run first")
    precision = sum(p for p, _ in _RESULTS.values()) / len(_RESULTS)
    recall = sum(r for _, r in _RESULTS.values()) / len(_RESULTS)
    assert precision >= 0.90 and recall >= 0.98, _RESULTS
