"""The transition recorder: when it writes, what it writes, and that cdi_plan reads it back."""

from __future__ import annotations

import io
import itertools
import json
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from cdi_plan.exceptions import InputError
from cdi_plan.io.transitions import iter_records
from cdi_plan.model import parse_atom
from cdi_rl.envs import (
    OBJECT_TYPES,
    Detector,
    TabletopEnv,
    TransitionRecorder,
    base_plan,
    make_tabletop,
    oracle_plan,
    run_plan,
)
from cdi_rl.envs.executors import PlanRun
from cdi_rl.envs.pickplace.operators import TASK_GOAL
from cdi_rl.envs.recording import number_text

from .conftest import move_to


def _record(
    novelty: str = "base", *, labelled: bool, on: str = "facts", seeds: tuple[int, ...] = (0,)
) -> tuple[list[str], list[PlanRun]]:
    buf = io.StringIO()
    env = TransitionRecorder(
        make_tabletop(novelty), buf, Detector(), object_types=OBJECT_TYPES, on=on
    )  # type: ignore[arg-type]
    plan = oracle_plan(novelty)
    results = [
        run_plan(env, plan, Detector(), goal=TASK_GOAL, seed=s, recorder=env if labelled else None)
        for s in seeds
    ]
    return buf.getvalue().splitlines(), results


def test_unlabelled_lines_are_the_fact_changes_with_their_step_costs() -> None:
    lines, (result,) = _record(labelled=False)
    records = [json.loads(line) for line in lines]
    assert all("action" not in r for r in records)
    assert sum(r["cost"] for r in records) == result.steps
    for r in records:
        facts = {k for k, v in r["state"].items() if v is True}
        next_facts = {k for k, v in r["next_state"].items() if v is True}
        assert facts != next_facts
    for a, b in itertools.pairwise(records):
        assert a["next_state"] == b["state"]  # segments chain
    assert "objects" in records[0] and all("objects" not in r for r in records[1:])
    assert records[0]["objects"]["can"] == "item"


def test_state_mode_writes_a_line_per_changing_step() -> None:
    facts_lines, _ = _record(labelled=False)
    state_lines, (result,) = _record(labelled=False, on="state")
    assert len(state_lines) > len(facts_lines)
    assert sum(json.loads(line)["cost"] for line in state_lines) == result.steps


def test_labelled_lines_are_one_per_executor_with_its_action() -> None:
    lines, (result,) = _record(labelled=True)
    records = [json.loads(line) for line in lines]
    assert [r["action"] for r in records] == [
        "(reach_pick gripper can pick_bin)",
        "(pick gripper can pick_bin)",
        "(reach_drop gripper can pick_bin drop_bin)",
        "(drop gripper can drop_bin)",
    ]
    assert [r["cost"] for r in records] == [r.steps for r in result.results]
    assert all(r.get("success", True) for r in records)


def test_a_failed_executor_is_written_with_success_false() -> None:
    buf = io.StringIO()
    env = TransitionRecorder(make_tabletop("locked"), buf, Detector(), object_types=OBJECT_TYPES)
    result = run_plan(env, base_plan(), Detector(), goal=TASK_GOAL, seed=0, recorder=env)
    last = json.loads(buf.getvalue().splitlines()[-1])
    assert not result.success
    assert last["action"] == "(reach_drop gripper can pick_bin drop_bin)"
    assert last["success"] is False and last["cost"] == 60


def test_cdi_plan_reads_back_exactly_the_detector_states() -> None:
    lines, _ = _record("lightoff", labelled=False, seeds=(0, 1))
    records = list(iter_records(lines, "<recorded>"))
    assert len(records) == len(lines)
    episodes = {r.transition.episode for r in records}
    assert episodes == {"0", "1"}
    buf = io.StringIO()
    env = TransitionRecorder(make_tabletop("lightoff"), buf, Detector(), object_types=OBJECT_TYPES)
    obs, _ = env.reset(seed=0)
    start = Detector()(obs)
    assert records[0].transition.state == start  # facts and exact fluents
    light = parse_atom("light_on")
    assert not records[0].transition.state.holds(light)
    assert any(r.transition.next_state.holds(light) for r in records)


def test_objects_are_extended_when_the_can_comes_into_view() -> None:
    buf = io.StringIO()
    env = TransitionRecorder(make_tabletop("lightoff"), buf, Detector(), object_types=OBJECT_TYPES)
    env.reset(seed=0)
    world = env.unwrapped
    assert isinstance(world, TabletopEnv)
    move_to(world, (-0.3, 0.0, 0.2), -1.0)  # over the pick bin, in the dark
    zone = env.unwrapped.layout.switch_zone  # type: ignore[attr-defined]
    env.step(np.zeros(4, np.float32))
    while env.unwrapped.light_on is False:  # type: ignore[attr-defined]
        gx, gy, gz = env.unwrapped.gripper_position  # type: ignore[attr-defined]
        v = np.array([zone.x - gx, zone.y - gy, zone.z - gz])
        env.step(np.array([*(v / max(np.abs(v).max(), 0.03)), -1.0], dtype=np.float32))
    raw = [json.loads(line) for line in buf.getvalue().splitlines()]
    assert "can" not in raw[0]["objects"] and "gripper" in raw[0]["objects"]
    with_can = [r for r in raw if "can" in r.get("objects", {})]
    assert len(with_can) == 1 and with_can[0]["objects"]["can"] == "item"
    assert '"(light_on)":true' in json.dumps(with_can[0]["next_state"], separators=(",", ":"))


def test_recorder_misuse_raises() -> None:
    with pytest.raises(InputError, match="on must be"):
        TransitionRecorder(
            make_tabletop(), io.StringIO(), Detector(), object_types=OBJECT_TYPES, on="steps"
        )  # type: ignore[arg-type]
    env = TransitionRecorder(make_tabletop(), io.StringIO(), Detector(), object_types=OBJECT_TYPES)
    with pytest.raises(InputError, match="before reset"):
        env.step(np.zeros(4, np.float32))
    env.reset(seed=0)
    with pytest.raises(InputError, match="without begin"):
        env.end()


def test_recorder_writes_and_closes_a_file(tmp_path: Path) -> None:
    path = tmp_path / "t.jsonl"
    path.write_text("earlier recording\n")
    env = TransitionRecorder(make_tabletop(), path, Detector(), object_types=OBJECT_TYPES)
    run_plan(env, base_plan(), Detector(), goal=TASK_GOAL, seed=3)
    assert path.read_text() == "earlier recording\n"  # replaced on close only: a crash keeps it
    env.close()
    assert len(path.read_text().splitlines()) == env.lines_written > 0
    env.close()  # twice is harmless
    with pytest.raises(InputError, match="is a folder"):
        TransitionRecorder(make_tabletop(), tmp_path, Detector())


@given(
    st.integers(-(10**6), 10**6),
    st.integers(0, 12),
    st.integers(0, 12),
)
def test_property_decimal_numbers_are_written_exactly(num: int, twos: int, fives: int) -> None:
    value = Fraction(num, 2**twos * 5**fives)
    text = number_text(value if value.denominator > 1 else int(value))
    assert Fraction(text) == value
    assert ("." in text) == (value.denominator > 1)
    json.loads(text)


def test_other_fractions_are_the_nearest_double() -> None:
    assert number_text(Fraction(1, 3)) == repr(1 / 3)
