import json
import shutil
import warnings
from fractions import Fraction
from itertools import pairwise

import numpy as np
import pytest
from click.testing import CliRunner

from cdi_plan.exceptions import InputError
from cdi_plan.model import Atom, FluentMap, State
from cdi_rl.cli.rm import main as rm_cli
from cdi_rl.ltl import Compare, Prop, parse, to_str
from cdi_rl.rm.io import from_dict, read_json, to_dict, to_dot, write_json
from cdi_rl.rm.labelling import LabelingFunction, UnknownAtomWarning
from cdi_rl.rm.machine import RewardConfig, RewardMachine
from cdi_rl.rm.shaping import PotentialShaping, machine_shaping, machine_values


def S(*facts, **fluents):
    atoms = []
    for f in facts:
        name, *args = f.split()
        atoms.append(Atom(name, tuple(args)))
    return State(frozenset(atoms), FluentMap({Atom(k): v for k, v in fluents.items()}))


# s_0 .. s_3: reach a, then b (a deleted), then c; k stays true throughout
PLAN = [S("k"), S("k", "a"), S("k", "b"), S("k", "b", "c")]
CONFIG = RewardConfig(checkpoint=1.0, goal=10.0, growth=2.0, step=-0.1, violation=-5.0)


@pytest.fixture
def rm():
    return RewardMachine.from_plan(PLAN, config=CONFIG)


def rewards_by_edge(machine):
    return {(e.source, e.target): e.reward for e in machine.edges}


def test_rewards_follow_the_config(rm):
    assert rm.n_states == 5 and rm.accepting == frozenset({3}) and rm.dead == frozenset({4})
    assert rewards_by_edge(rm) == {
        (0, 0): -0.1,
        (0, 1): 1.0,
        (0, 4): -5.0,
        (1, 1): -0.1,
        (1, 2): 2.0,
        (1, 4): -5.0,
        (2, 2): -0.1,
        (2, 3): 4.0 + 10.0,
        (2, 4): -5.0,
        (3, 3): 0.0,
        (3, 4): -5.0,
        (4, 4): 0.0,
    }


def test_step_and_run(rm):
    visited, paid = rm.run([S("k"), S("k", "a"), S("k", "a", "b"), S("k", "b"), S("k", "b", "c")])
    assert visited == [0, 0, 1, 1, 2, 3]  # b with a still true is not checkpoint 2 (needs !a)
    assert paid == [-0.1, 1.0, -0.1, 2.0, 14.0]
    assert rm.step(1, S("a")) == (4, -5.0)  # k broken: dead
    assert rm.step(1, S("k", "a")) == rm.step(1, S("k", "a"))  # cached path gives the same


def test_general_automata_pay_when_the_distance_to_acceptance_falls():
    machine = RewardMachine.from_formula("F a & F b", RewardConfig(checkpoint=1, goal=10))
    u0 = machine.initial
    # one letter with a and b suffices, so a alone is no progress in letters: nothing paid
    u1, paid = machine.step(u0, S("a"))
    assert u1 != u0 and u1 not in machine.accepting and paid == 0.0
    assert machine.step(u1, S("b")) == (machine.step(u0, S("a", "b"))[0], 11.0)
    assert machine.step(u0, S("a", "b"))[0] in machine.accepting


def test_empty_plan_accepts_at_once():
    for plan in ([S("a")], [S("a"), S("a")]):
        machine = RewardMachine.from_plan(plan, invariant="none")
        assert machine.n_states == 1 and machine.initial in machine.accepting
        assert machine.step(0, S()) == (0, 0.0)


def test_counterfactual_matches_step_for_every_state(rm):
    rng = np.random.default_rng(0)
    labels = rng.random((256, len(rm.atoms))) < 0.5
    nxt, rew = rm.counterfactual(labels)
    assert nxt.shape == rew.shape == (rm.n_states, 256)
    assert nxt.dtype == np.int64 and rew.dtype == np.float32
    masks = rm.masks(labels)
    for u in range(rm.n_states):
        for b in range(256):
            target, reward = rm.step_mask(u, int(masks[b]))
            assert (nxt[u, b], rew[u, b]) == (target, np.float32(reward))
    again = rm.counterfactual(masks)
    assert np.array_equal(again[0], nxt) and np.array_equal(again[1], rew)
    few = labels[rng.integers(0, 5, size=300)]  # few distinct labels: the cached path
    few_next, few_rew = rm.counterfactual(few)
    pick = [int(np.flatnonzero((labels[:5] == row).all(axis=1))[0]) for row in few]
    assert np.array_equal(few_next, nxt[:, pick]) and np.array_equal(few_rew, rew[:, pick])
    with pytest.raises(ValueError, match="shape"):
        rm.counterfactual(np.zeros((4, len(rm.atoms) + 1), dtype=bool))


def test_counterfactual_with_more_than_62_atoms():
    plan = [S()] + [S(*(f"p{j}" for j in range(i + 1))) for i in range(70)]
    machine = RewardMachine.from_plan(plan, invariant="none", deletes=False)
    assert len(machine.atoms) == 70 and machine.n_states == 71
    labels = np.zeros((3, 70), dtype=bool)
    labels[1, 0] = True
    labels[2, :] = True
    nxt, _ = machine.counterfactual(labels)
    assert list(nxt[0]) == [0, 1, 1]
    assert nxt[69, 2] == 70 and nxt[69, 1] == 69
    bits = machine.labels.bits(plan[70])
    assert bits.all() and machine.labels.label(plan[1]) == frozenset({Prop(Atom("p0"))})


def test_value_iteration_closed_form():
    goal_only = RewardMachine.from_plan(PLAN, config=RewardConfig(checkpoint=0, goal=1))
    gamma = 0.9
    v = machine_values(goal_only, gamma)
    assert v == pytest.approx([gamma**2, gamma, 1.0, 0.0, 0.0])
    paid = machine_values(RewardMachine.from_plan(PLAN, config=CONFIG), gamma)
    assert paid[2] == pytest.approx(14.0)
    assert paid[1] == pytest.approx(2.0 + gamma * 14.0)
    assert paid[0] == pytest.approx(1.0 + gamma * paid[1])


def test_shaping_sign_and_discount_algebra(rm):
    gamma = 0.95
    for sign, factor in ((-1, 2.0), (1, 0.0)):
        shaping = machine_shaping(rm, gamma=gamma, sign=sign)
        for (u, v), r in rewards_by_edge(rm).items():
            if v == u + 1 and v in (1, 2, 3):  # the optimal progress edges
                assert r + shaping.reward(u, v) == pytest.approx(factor * r)
    assert machine_shaping(rm, gamma=gamma, sign=-1).potential[3] == 0.0  # terminal states: Φ = 0
    distance = machine_shaping(rm, gamma=1.0, sign=-1, potential="distance", scale=0.5)
    assert distance.potential == (-1.5, -1.0, -0.5, 0.0, 0.0)
    with pytest.raises(ValueError, match="sign"):
        machine_shaping(rm, gamma=gamma, sign=0.5)
    with pytest.raises(TypeError):
        machine_shaping(rm, gamma=gamma)  # the sign is never implicit
    with pytest.raises(ValueError, match="potential"):
        machine_shaping(rm, gamma=gamma, sign=1, potential="depth")


def test_shaping_telescopes_over_an_episode(rm):
    """sum_t gamma^t F_t = gamma^T Phi(u_T) - Phi(u_0): the shaped optimum is the unshaped one."""
    gamma = 0.9
    shaping = machine_shaping(rm, gamma=gamma, sign=-1, gamma_vi=0.5, scale=3.0)
    visited, _ = rm.run([S("k"), S("k", "a"), S("k"), S("k", "b"), S("k", "c")])
    total = sum(gamma**t * shaping.reward(u, v) for t, (u, v) in enumerate(pairwise(visited)))
    T = len(visited) - 1
    expected = gamma**T * shaping.potential[visited[-1]] - shaping.potential[visited[0]]
    assert total == pytest.approx(expected)
    vec = shaping.rewards(np.array(visited[:-1]), np.array(visited[1:]))
    assert vec.dtype == np.float32
    assert vec == pytest.approx([shaping.reward(u, v) for u, v in pairwise(visited)])
    assert isinstance(shaping, PotentialShaping)


def test_config_and_value_iteration_errors(rm):
    with pytest.raises(ValueError, match="growth"):
        RewardConfig(growth=0)
    with pytest.raises(ValueError, match="gamma"):
        machine_values(rm, 1.5)


def test_incomplete_machines_are_reported():
    from cdi_rl.rm.machine import RMEdge

    a = parse("a")
    machine = RewardMachine(
        (a,),
        (parse("F a"), parse("true")),
        0,
        frozenset({1}),
        (RMEdge(0, 1, a, 1.0), RMEdge(1, 1, parse("true"), 0.0)),
    )
    assert machine.step(0, S("a")) == (1, 1.0)
    with pytest.raises(ValueError, match="no edge out of machine state 0"):
        machine.step(0, S())
    with pytest.raises(ValueError, match="no edge out of machine state 0"):
        machine.counterfactual(np.zeros((3, 1), dtype=bool))
    with pytest.raises(ValueError, match="leaves the machine"):
        RewardMachine((a,), (a,), 0, frozenset(), (RMEdge(0, 2, a, 0.0),))
    with pytest.raises(ValueError, match="not one of the machine's atoms"):
        RewardMachine((), (a,), 0, frozenset(), (RMEdge(0, 0, a, 0.0),))


def test_one_hot(rm):
    assert rm.one_hot(2).tolist() == [0, 0, 1, 0, 0]


# -- labelling ------------------------------------------------------------------------------


def test_vocabulary_warnings_once_by_name():
    labels = LabelingFunction([parse("(at can table)"), parse("(lit)"), parse("(lvl) <= 1")])
    with pytest.warns(UnknownAtomWarning) as record:
        missing = labels.check_vocabulary([Atom("at", ("can", "table"))])
        labels.check_vocabulary([Atom("at", ("can", "table"))])
    assert [to_str(m) for m in missing] == ["lit", "lvl <= 1"]
    assert len(record) == 2
    assert "lit" in str(record[0].message) and "lvl" in str(record[1].message)


def test_runtime_warnings_for_unknown_fluents_and_unseen_predicates():
    labels = LabelingFunction([parse("(lvl) <= 1"), parse("(door open)")], warn_after=3)
    with pytest.warns(UnknownAtomWarning) as record:
        for i in range(6):
            labels.mask(S(f"seen x{i}"))
    messages = [str(r.message) for r in record]
    assert len(messages) == 2
    assert "fluent (lvl) is unknown" in messages[0]
    assert "predicate door occurred in none of the first 3" in messages[1]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        quiet = LabelingFunction([parse("(lvl) <= 1")])
        assert quiet.mask(S(lvl=Fraction(1, 2))) == 1


def test_masks_are_cached_and_consistent():
    labels = LabelingFunction([parse("a"), Compare(Atom("x"), ">", 0)])
    s = S("a", x=1)
    assert labels.mask(s) == 0b11 == labels.mask(s)
    assert labels.unpack(0b10).tolist() == [False, True]


# -- export -----------------------------------------------------------------------------------


def test_json_round_trip(rm, tmp_path):
    assert from_dict(json.loads(json.dumps(to_dict(rm)))) == rm
    path = tmp_path / "rm.json"
    write_json(path, rm)
    back = read_json(path)
    assert back == rm and back.step(0, S("k", "a")) == rm.step(0, S("k", "a"))
    general = RewardMachine.from_formula("G((lvl) <= 3/2) & F(a U b)")
    assert from_dict(to_dict(general)) == general


def test_bad_json_is_reported(tmp_path):
    path = tmp_path / "bad.json"
    path.write_text('{"format": "cdi-reward-machine/1",\n "atoms": [}')
    with pytest.raises(InputError) as info:
        read_json(path)
    assert info.value.line == 2 and info.value.path == str(path)
    data = to_dict(RewardMachine.from_plan(PLAN))
    del data["edges"]
    with pytest.raises(InputError, match="'edges' is missing"):
        from_dict(data)
    data = to_dict(RewardMachine.from_plan(PLAN))
    data["edges"][0]["guard"] = "a &"
    with pytest.raises(InputError, match="ends too early"):
        from_dict(data)
    with pytest.raises(InputError, match="format"):
        from_dict({"format": "other"})
    with pytest.raises(InputError, match="cannot read"):
        read_json(tmp_path / "missing.json")


def test_dot_output(rm):
    dot = to_dot(rm)
    assert dot.startswith('digraph "reward_machine" {')
    assert "3 [shape=doublecircle" in dot and 'fillcolor="#dddddd"' in dot
    assert '0 -> 1 [label="!a & !b & a & k / 1"]' not in dot
    assert '0 -> 1 [label="k & a / 1"]' in dot
    assert "start -> 0;" in dot


def test_cli(rm, tmp_path):
    path = tmp_path / "rm.json"
    write_json(path, rm)
    runner = CliRunner()
    done = runner.invoke(rm_cli, [str(path), "--dot"])
    assert done.exit_code == 0 and done.output == to_dot(rm, "rm")
    out = tmp_path / "rm.dot"
    assert runner.invoke(rm_cli, [str(path), "-o", str(out)]).exit_code == 0
    assert out.read_text() == to_dot(rm, "rm")
    bad = tmp_path / "bad.json"
    bad.write_text("[]")
    failed = runner.invoke(rm_cli, [str(bad)])
    assert failed.exit_code == 2 and "cdi-rm:" in failed.output
    png = tmp_path / "rm.png"
    drawn = runner.invoke(rm_cli, [str(path), "--png", str(png)])
    if shutil.which("dot") is None:
        assert drawn.exit_code == 1 and "Graphviz" in drawn.output
    else:
        assert drawn.exit_code == 0 and png.read_bytes().startswith(b"\x89PNG")


def test_reward_machine_modules_load_neither_torch_nor_gymnasium():
    import subprocess
    import sys

    code = (
        "import sys, cdi_rl.ltl, cdi_rl.automata, cdi_rl.ltl.plan, cdi_rl.rm.machine, "
        "cdi_rl.rm.labelling, cdi_rl.rm.io; "
        "print(sorted(m for m in ('torch', 'gymnasium', 'flloat') if m in sys.modules))"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert done.stdout.strip() == "[]"
