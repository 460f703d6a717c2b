"""Algorithms 1 and 2 end to end on the fast world (real ENHSP, tiny SAC), and persistence."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from cdi_plan.io.pddl_read import read_domain
from cdi_plan.io.transitions import iter_records
from cdi_plan.model import Atom, parse_atom
from cdi_plan.problem import Goal
from cdi_plan.regress import regress
from cdi_rl.cdi.discover import abstract
from cdi_rl.cdi.hybrid import HybridAgent
from cdi_rl.cdi.run_files import RunFiles
from cdi_rl.cli.adapt import main as adapt_main
from cdi_rl.configs import config_from_dict
from cdi_rl.envs import Controllers
from cdi_rl.envs.executors import Executor
from cdi_rl.envs.pickplace.operators import OBJECT_TYPES, TASK_GOAL
from cdi_rl.envs.pickplace.world import DOMAIN_FILE
from cdi_rl.envs.registry import load_world

pytestmark = pytest.mark.java

TINY = {
    "sac": {"net_arch": [16, 16], "batch_size": 16, "learning_starts": 50},
    "icm": {"feature_dim": 8, "encoder_hidden": [16], "model_hidden": [16]},
    "eval": {"every": 100},
    "cdi": {"prior_episodes": 1},
}


def tiny(novelty: str, steps: int = 200) -> object:
    return config_from_dict({**TINY, "steps": steps, "task": {"novelty": novelty}})


def test_beta_regresses_the_rest_of_the_plan() -> None:
    domain = read_domain(DOMAIN_FILE)
    goal = Goal(frozenset({parse_atom("at(can,drop_bin)")}))
    failed = parse_atom("reach_drop(gripper,can,pick_bin,drop_bin)")
    beta = regress(domain, failed, (parse_atom("drop(gripper,can,drop_bin)"),), goal)
    assert beta.positive == {parse_atom("at_gripper(gripper,drop_bin)"), parse_atom("grasped(can)")}
    assert beta.negative == {parse_atom("at_gripper(gripper,pick_bin)")}
    rest = tuple(parse_atom(a) for a in ("pick(gripper,can,pick_bin)",
                                          "reach_drop(gripper,can,pick_bin,drop_bin)",
                                          "drop(gripper,can,drop_bin)"))  # fmt: skip
    beta = regress(domain, parse_atom("reach_pick(gripper,can,pick_bin)"), rest, goal)
    assert parse_atom("at(can,pick_bin)") in beta.positive  # pick needs it
    assert parse_atom("grasped(can)") in beta.negative


def test_a_short_cdi_run_writes_its_folder_and_reports_no_operator(tmp_path: Path) -> None:
    cfg = tiny("locked")
    # 200 steps: the pokes take half; repair tests (60 steps each) would take the rest
    cfg = replace(cfg, cdi=replace(cfg.cdi, test_repairs=False))  # type: ignore[attr-defined]
    agent = HybridAgent(cfg, load_world("tabletop", "locked"), files=RunFiles(tmp_path))  # type: ignore[arg-type]
    result = agent.run(0)
    assert not result.success
    assert [s.action for s in result.steps][-1] == "(reach_drop gripper can pick_bin drop_bin)"
    assert result.steps[-1].status == "timeout"
    (d,) = result.discoveries
    assert d.operator is None and d.steps == 200
    assert "no operator" in result.message or "unreachable" in result.message
    folder = tmp_path / "cdi-0"
    for name in (
        "eval.csv",
        "imaginary.pddl",
        "machine.json",
        "discovery.json",
        "transitions.jsonl",
    ):
        assert (folder / name).stat().st_size > 0, name
    info = json.loads((folder / "discovery.json").read_text())
    assert info["failed"] == "(reach_drop gripper can pick_bin drop_bin)"
    assert "(locked door)" in info["failure_state"]
    read_domain(folder / "imaginary.pddl")  # sigma_im is valid PDDL
    with (folder / "transitions.jsonl").open(encoding="utf-8") as f:
        recorded = list(iter_records(f, "transitions.jsonl"))  # what cdi-learn-ops reads
    assert recorded and all(r.transition.state.facts for r in recorded)
    rows = (folder / "eval.csv").read_text().splitlines()
    assert rows[0].startswith("step,success_rate") and len(rows) >= 3


def scripted_unlock_then_carry(c: Controllers) -> Executor:
    """A stand-in for a learned policy: visit the lock, back to the middle, carry to the bin."""
    unlock, carry = c.visit("lock"), c.reach_drop

    def policy(obs: np.ndarray) -> np.ndarray:
        if obs[12] > 0.5:  # door_locked
            return unlock(obs)
        if abs(obs[1]) > 0.02 and obs[0] < -0.05:  # line up with the doorway first
            return c.toward(obs, (float(obs[0]), 0.0, 0.15), 1.0)
        return carry(obs)

    return Executor("x", lambda s: True, policy, lambda s: False, 100)


def test_knowledge_with_a_discovered_operator_solves_the_task_without_learning(
    tmp_path: Path,
) -> None:
    cfg = tiny("locked")
    agent = HybridAgent(cfg, load_world("tabletop", "locked"), files=RunFiles(tmp_path))  # type: ignore[arg-type]
    # what CDI would hand back: fail first, then give the agent the operator it would discover
    first = agent.run(0, learn=False)
    assert not first.success and first.steps[-1].status == "timeout"
    from cdi_plan.problem import Goal
    from cdi_rl.cdi.values import StretchIPT

    failed = parse_atom("reach_drop(gripper,can,pick_bin,drop_bin)")
    goal = regress(agent.knowledge.domain, failed, (parse_atom("drop(gripper,can,drop_bin)"),),
                   Goal(frozenset({parse_atom("at(can,drop_bin)")})))  # fmt: skip
    env_result = _failure(agent)
    ipt = StretchIPT(failed, "timeout", env_result.start, env_result.snapshot, goal, (),
                     np.zeros(40))  # fmt: skip
    op = abstract(ipt, 40.0)
    stand_in = scripted_unlock_then_carry(Controllers())
    ex = replace(stand_in, name=op.name, initiation=Goal(ipt.start.facts),
                 termination=goal, action=parse_atom(op.name))  # fmt: skip
    agent.knowledge.add(failed, op, ex, OBJECT_TYPES)
    again = agent.run(0, learn=False)
    assert again.success, again.message
    names = [s.action.split()[0].strip("()") for s in again.steps]
    assert names == ["reach_pick", "pick", op.name, "drop"]


def _failure(agent: HybridAgent) -> object:
    from cdi_rl.envs import make_world, run_plan
    from cdi_rl.envs.pickplace.oracles import base_plan

    env = make_world("tabletop", "locked").unwrapped
    return run_plan(env, base_plan(), agent.detector, goal=TASK_GOAL, seed=0).failed


def test_cdi_adapt_rejects_unknown_names() -> None:
    runner = CliRunner()
    res = runner.invoke(adapt_main, ["--novelty", "nope", "--no-progress"])
    assert res.exit_code == 2
    assert "unknown novelty 'nope'" in res.output and "locked" in res.output
    res = runner.invoke(adapt_main, ["--world", "mars", "--no-progress"])
    assert res.exit_code == 2 and "tabletop" in res.output


class _NoExperience:
    """What the loop reads of an Experience wrapper: entries and finished episodes."""

    def __init__(self) -> None:
        self.entries: list[object] = []
        self.episodes: list[object] = []

    def pop(self) -> list[object]:
        out, self.episodes = self.episodes, []
        return out


def test_a_learned_step_attempted_too_long_is_failed_or_made_dearer() -> None:
    from cdi_plan.model import State, Transition
    from cdi_plan.planning.result import PlanResult, PlanStatus
    from cdi_plan.problem import Goal
    from cdi_rl.cdi.experience import Episode
    from cdi_rl.cdi.loop import Loop
    from cdi_rl.cdi.values import StretchIPT
    from cdi_rl.envs.pickplace.operators import OBJECT_TYPES
    from cdi_rl.envs.pickplace.world import FRAMES

    def facts(*atoms: str) -> frozenset:  # type: ignore[type-arg]
        return frozenset(parse_atom(a) for a in atoms)

    s_f = facts("at_gripper(gripper,pick_bin)", "grasped(can)", "locked(door)")
    away = facts("grasped(can)", "locked(door)")
    goal = Goal(facts("at_gripper(gripper,drop_bin)", "grasped(can)"),
                     facts("at_gripper(gripper,pick_bin)"))  # fmt: skip
    ipt = StretchIPT(parse_atom("reach_drop(gripper,can,pick_bin,drop_bin)"), "timeout",
                     State(s_f), None, goal, (), np.zeros(40))  # fmt: skip
    leave = parse_atom("not-at_gripper(gripper,pick_bin)")
    other = parse_atom("drop(gripper,can,pick_bin)")

    def run(experienced: bool, alternative: bool) -> tuple[Loop, object]:
        def planner(domain: object, problem: object) -> PlanResult:
            op = domain.operator("not-at_gripper")  # type: ignore[attr-defined]
            if ("gripper", "pick_bin") not in op.excluded:
                return PlanResult(PlanStatus.FOUND, (leave,), (State(away),))
            if alternative:
                return PlanResult(PlanStatus.FOUND, (other,), (State(away),))
            return PlanResult(PlanStatus.UNSOLVABLE)

        cfg = replace(tiny("locked"), cdi=replace(tiny("locked").cdi, patience=250))  # type: ignore[attr-defined]
        exp = _NoExperience()
        loop = Loop(ipt, read_domain(DOMAIN_FILE), cfg, object_types=OBJECT_TYPES,  # type: ignore[arg-type]
                    frames=FRAMES, experience=exp, planner=planner)  # type: ignore[arg-type]  # fmt: skip
        # a learned "leave": from the pick bin itself, or only from the drop bin (so leaving
        # the pick bin is the learner's generalisation, never experienced)
        start = (
            s_f
            if experienced
            else facts("at_gripper(gripper,drop_bin)", "grasped(can)", "locked(door)")
        )
        loop.imaginary.observe(Transition(State(start), State(away), cost=3))
        loop.replan()
        assert loop.plan.steps == (leave,)
        stuck = Episode((), (s_f,), (0,), 100)  # never left the pick bin
        for _ in range(3):
            exp.episodes.append(stuck)
            loop.end_episodes([0.0])
        return loop, loop.imaginary.domain().operator("not-at_gripper")

    # imagined only, another plan exists: the grounding is failed (excluded)
    loop, op = run(experienced=False, alternative=True)
    assert loop.plan.steps == (other,)
    assert ("gripper", "pick_bin") in op.excluded  # type: ignore[attr-defined]
    assert any(line.endswith("steps: failed") for line in loop.log)
    # imagined only, but nothing else plans: kept, twice as dear
    loop, op = run(experienced=False, alternative=False)
    assert loop.plan.steps == (leave,) and not op.excluded  # type: ignore[attr-defined]
    assert any("without it there is no plan" in line for line in loop.log)
    assert op.cost == 2 * 3  # type: ignore[attr-defined]
    # experienced from s_f: the policy just has not learned it yet; twice as dear
    loop, op = run(experienced=True, alternative=True)
    assert loop.plan.steps == (leave,) and not op.excluded  # type: ignore[attr-defined]
    assert any(line.endswith("steps: x2") for line in loop.log)


def test_novelties_one_after_another_write_one_report(tmp_path: Path) -> None:
    from cdi_rl.cdi.adapt import adapt

    config = tiny("locked", steps=120)
    report = adapt(config, tmp_path, ["base", "lightoff"], reset_between=True)  # type: ignore[arg-type]
    base, dark = report.novelties
    assert base.result.success and base.t_adapt is None  # nothing to learn
    assert base.rerun is not None and base.rerun.success
    assert not dark.result.success and dark.t_adapt == 120
    assert dark.result.steps[0].status == "not_applicable"  # reach_pick in the dark
    data = json.loads((tmp_path / "adapt.json").read_text())
    assert [n["novelty"] for n in data["novelties"]] == ["base", "lightoff"]
    assert (tmp_path / "lightoff" / "cdi-0" / "curve.png").read_bytes()[:4] == b"\x89PNG"
    assert (tmp_path / "base" / "knowledge" / "domain.pddl").exists()


def facts(*atoms: str) -> frozenset:  # type: ignore[type-arg]
    return frozenset(parse_atom(a) for a in atoms)


S_F = facts("at_gripper(gripper,pick_bin)", "grasped(can)", "locked(door)", "light_on")
UNLOCKED = facts("at_gripper(gripper,pick_bin)", "grasped(can)", "light_on")
AT_DROP = facts("at_gripper(gripper,drop_bin)", "grasped(can)", "light_on")


def locked_ipt() -> object:
    """The Stretch-IPT of reach_drop at the locked door (``β`` regressed: drop needs the can)."""
    from cdi_plan.model import State
    from cdi_rl.cdi.values import StretchIPT

    goal = Goal(facts("at_gripper(gripper,drop_bin)", "grasped(can)"),
                facts("at_gripper(gripper,pick_bin)"))  # fmt: skip
    failed = parse_atom("reach_drop(gripper,can,pick_bin,drop_bin)")
    return StretchIPT(failed, "timeout", State(S_F), None, goal, (), np.zeros(40))


def test_a_hypothesis_attempted_too_long_gets_dearer() -> None:
    from cdi_plan.model import State, Transition
    from cdi_plan.planning.result import PlanResult, PlanStatus
    from cdi_rl.cdi.experience import Episode
    from cdi_rl.cdi.loop import Loop
    from cdi_rl.envs.pickplace.operators import OBJECT_TYPES
    from cdi_rl.envs.pickplace.world import FRAMES

    s_f, unlocked, at_drop = S_F, UNLOCKED, AT_DROP
    ipt = locked_ipt()
    hyp = Atom("reach_drop-if-not-locked-door")
    plan = (parse_atom("not-locked(door)"), hyp)

    def planner(domain: object, problem: object) -> PlanResult:
        return PlanResult(PlanStatus.FOUND, plan, (State(unlocked), State(at_drop)))

    cfg = replace(tiny("locked"), cdi=replace(tiny("locked").cdi, patience=150))  # type: ignore[attr-defined]
    exp = _NoExperience()
    loop = Loop(ipt, read_domain(DOMAIN_FILE), cfg, object_types=OBJECT_TYPES,  # type: ignore[arg-type]
                    frames=FRAMES, experience=exp, planner=planner)  # type: ignore[arg-type]  # fmt: skip
    loop.imaginary.observe(Transition(State(s_f), State(unlocked), cost=4))
    loop.replan()
    before = loop.imaginary.domain().operator(hyp.name).cost
    unlocked_then_stuck = Episode((), (s_f, unlocked), (0, 10), 100)  # 90 steps on the hypothesis
    for _ in range(2):
        exp.episodes.append(unlocked_then_stuck)
        loop.end_episodes([1.0])
    assert loop.imaginary.domain().operator(hyp.name).cost == 2 * before
    assert not loop.imaginary.domain().operator("not-locked").excluded  # it was achieved

    # reach_drop then works where the door is unlocked: the repair is confirmed, and the
    # policy now only has to reach its preconditions (reach_drop's executor does the rest)
    assert loop.repair is None
    worked = Transition(State(unlocked), State(at_drop), cost=30)
    exp.episodes.append(Episode((worked,), (unlocked, at_drop), (0, 30), 30))
    loop.end_episodes([1.0])
    assert loop.repair is not None and loop.repair.name == hyp.name
    assert loop.ipt.goal.positive == facts("at_gripper(gripper,pick_bin)", "grasped(can)")
    assert loop.ipt.goal.negative == facts("locked(door)")
    assert any("learning to reach its preconditions" in line for line in loop.log)


def test_repair_tests_refute_where_the_operator_still_fails_and_confirm_where_it_works() -> None:
    from cdi_plan.imagine.domain import ImaginaryDomain
    from cdi_plan.imagine.hypotheses import literal_name
    from cdi_plan.model import State, Transition
    from cdi_rl.cdi.repairs import RepairTests
    from cdi_rl.envs import make_world, run_plan
    from cdi_rl.envs.pickplace.operators import OBJECT_TYPES
    from cdi_rl.envs.pickplace.oracles import base_plan

    agent = HybridAgent(tiny("locked"), load_world("tabletop", "locked"))  # type: ignore[arg-type]
    failed = parse_atom("reach_drop(gripper,can,pick_bin,drop_bin)")
    executor = agent.executor(failed)
    failure = _failure(agent)
    s_f = failure.start.facts  # type: ignore[attr-defined]
    unlocked = s_f - {parse_atom("locked(door)")}
    # one step down from s_f: the can touches the pick bin, the door is still locked
    world = make_world("tabletop", "locked").unwrapped
    world.reset(options={"snapshot": failure.snapshot})  # type: ignore[attr-defined]
    obs, *_ = world.step(np.array([0.0, 0.0, -1.0, 1.0]))
    lowered = agent.detector(obs).facts
    assert lowered == s_f | {parse_atom("at(can,pick_bin)")}

    def sigma_im() -> ImaginaryDomain:
        im = ImaginaryDomain(read_domain(DOMAIN_FILE), object_types=OBJECT_TYPES)
        im.fail(failed, State(s_f))
        im.observe(Transition(State(s_f), State(unlocked), cost=5))  # something unlocked it
        im.observe(Transition(State(s_f), State(lowered), cost=1))
        return im

    def names(im: ImaginaryDomain) -> set[str]:
        return {literal_name(h.literal) for h in im.hypotheses()}

    im = sigma_im()
    assert names(im) == {"not-locked-door", "at-can-pick_bin", "at-can-drop_bin"}
    tests = RepairTests(im, failed, executor, lambda: make_world("tabletop", "locked").unwrapped,
                        agent.detector, world.snapshot)  # type: ignore[attr-defined]  # fmt: skip
    tests.watch(s_f)  # every literal is false in s_f: nothing to test
    assert tests.pending == {}
    tests.watch(lowered)  # "reach_drop works if the can touches the pick bin": test it
    assert tests.run(executor.budget - 1) == [] and tests.pending  # no room left: it waits
    (ran,) = tests.run(1000)
    assert not ran.success and ran.action == failed and ran.state.facts == lowered
    assert names(im) == {"not-locked-door", "at-can-drop_bin"} and "refuted" in tests.log[0]
    assert tests.take_steps() == executor.budget and tests.take_steps() == 0
    tests.watch(lowered)  # tested once only
    assert tests.pending == {}

    # where nothing blocks the way the same executor reaches β: confirmed
    im = sigma_im()
    base = make_world("tabletop", "base").unwrapped
    run_plan(base, base_plan()[:2], agent.detector, goal=TASK_GOAL, seed=0)
    tests = RepairTests(im, failed, executor, lambda: make_world("tabletop", "base").unwrapped,
                        agent.detector, base.snapshot)  # type: ignore[attr-defined]  # fmt: skip
    tests.watch(unlocked)
    (ran,) = tests.run(1000)
    assert ran.success and "confirmed" in tests.log[0]
    im.observe(ran)
    (hyp,) = im.hypotheses()
    assert hyp.confirmed and literal_name(hyp.literal) == "not-locked-door"


def test_a_repair_runs_on_the_known_executor_after_the_operator_that_prepares_it(
    tmp_path: Path,
) -> None:
    from cdi_plan.imagine.hypotheses import hypothesis_operator
    from cdi_plan.problem import Goal
    from cdi_rl.cdi.knowledge import Knowledge
    from cdi_rl.cdi.values import StretchIPT
    from cdi_rl.envs import make_world
    from cdi_rl.envs.pickplace.observation import field_slice

    agent = HybridAgent(tiny("locked"), load_world("tabletop", "locked"))  # type: ignore[arg-type]
    failed = parse_atom("reach_drop(gripper,can,pick_bin,drop_bin)")
    failure = _failure(agent)
    world = make_world("tabletop", "locked").unwrapped
    obs, _ = world.reset(options={"snapshot": failure.snapshot})  # type: ignore[attr-defined]
    home = tuple(float(v) for v in obs[field_slice("gripper_pos")])
    c = Controllers()
    unlock = c.visit("lock")

    def unlock_and_return(o: np.ndarray) -> np.ndarray:  # a stand-in for the learned policy
        return unlock(o) if o[12] > 0.5 else c.toward(o, home, 1.0)  # type: ignore[arg-type]

    # what CDI hands back once "reach_drop works when the door is not locked" is confirmed
    known = agent.knowledge.domain.operator("reach_drop")
    repair = hypothesis_operator(known, failed, (parse_atom("locked(door)"), False),
                                 name="reach_drop-if-not-locked-door", extra_cost=0)  # fmt: skip
    goal = Goal(repair.precondition, repair.negative_precondition)
    ipt = StretchIPT(failed, "timeout", failure.start, failure.snapshot, goal, (),  # type: ignore[attr-defined]
                     np.zeros(40))  # fmt: skip
    op = abstract(ipt, 30.0, repair)
    assert op.name == "not-locked-door-discovered"
    assert op.delete == {parse_atom("locked(door)")} and not op.add
    ex = Executor(op.name, Goal(ipt.start.facts), unlock_and_return, goal, 100,
                  parse_atom(op.name))  # fmt: skip
    agent.knowledge.add(failed, op, ex, OBJECT_TYPES)
    agent.knowledge.add_repair(repair, "reach_drop", OBJECT_TYPES)
    again = agent.run(0, learn=False)
    assert again.success, again.message
    names = [s.action.split()[0].strip("()") for s in again.steps]
    assert names == ["reach_pick", "pick", op.name, repair.name, "drop"]
    agent.knowledge.save(tmp_path)
    loaded = Knowledge.load(tmp_path, agent.detector)
    assert loaded.repairs == {repair.name: "reach_drop"}
    assert repair.name in {o.name for o in loaded.domain.operators}


def test_with_the_goal_machine_a_delegation_moves_the_evaluated_beta() -> None:
    from cdi_plan.model import State, Transition
    from cdi_plan.planning.result import PlanResult
    from cdi_rl.cdi.experience import Episode
    from cdi_rl.cdi.loop import Loop
    from cdi_rl.envs.pickplace.world import FRAMES

    s_f, unlocked, at_drop = S_F, UNLOCKED, AT_DROP
    ipt = locked_ipt()

    def planner(domain: object, problem: object) -> PlanResult:
        raise AssertionError("the goal machine plans nothing")

    base = tiny("locked")
    cfg = replace(base, rewards=replace(base.rewards, machine="goal"))  # type: ignore[attr-defined]
    exp = _NoExperience()
    loop = Loop(ipt, read_domain(DOMAIN_FILE), cfg, object_types=OBJECT_TYPES,  # type: ignore[arg-type]
                frames=FRAMES, experience=exp, planner=planner)  # type: ignore[arg-type]  # fmt: skip
    loop.imaginary.observe(Transition(State(s_f), State(unlocked), cost=4))
    assert not loop.replan() and loop.plan.trace[-1] == ipt.goal_state()
    worked = Transition(State(unlocked), State(at_drop), cost=30)
    exp.episodes.append(Episode((worked,), (unlocked, at_drop), (0, 30), 30))
    assert loop.end_episodes([1.0])  # confirmed, delegated: the machine changed with β
    assert loop.repair is not None and loop.ipt.goal.negative == facts("locked(door)")
    assert loop.plan.trace[-1] == loop.ipt.goal_state() != ipt.goal_state()
    assert loop.plan.steps == ()


def test_knowledge_copies_keep_the_repairs() -> None:
    from cdi_rl.cdi.knowledge import Knowledge

    k = Knowledge(read_domain(DOMAIN_FILE), repairs={"reach_drop-if-not-locked-door": "reach_drop"})
    c = k.copy()
    assert c.repairs == k.repairs and c.repairs is not k.repairs and c.domain == k.domain


def test_a_repair_runs_on_the_executor_of_its_own_grounding_in_any_world() -> None:
    from cdi_plan.imagine.hypotheses import hypothesis_operator
    from cdi_rl.cdi.knowledge import Knowledge

    world = load_world("rooms", "locked")
    failed = parse_atom("(move robot mid east d2)")
    known = world.known_domain.operator("move")
    repair = hypothesis_operator(known, failed, (parse_atom("(locked d2)"), False),
                                 name="move-if-not-locked-d2", extra_cost=0)  # fmt: skip
    knowledge = Knowledge(world.known_domain)
    knowledge.add_repair(repair, str(failed), world.object_types)
    agent = HybridAgent(tiny("locked"), world, knowledge)  # type: ignore[arg-type]
    ex = agent.executor(parse_atom("(move-if-not-locked-d2)"))
    assert ex is world.executor(failed) and ex.action == failed
