from __future__ import annotations

import io
from fractions import Fraction

import pytest
from hypothesis import given
from hypothesis import strategies as st

from cdi_plan.exceptions import InputError
from cdi_plan.io.transitions import iter_records, transition_to_json
from cdi_plan.model import Atom, FluentMap, State, Transition, parse_atom


@pytest.mark.parametrize(
    "text, expected",
    [
        ("(at can table)", Atom("at", ("can", "table"))),
        ("at(can,table)", Atom("at", ("can", "table"))),
        ("at( can , table )", Atom("at", ("can", "table"))),
        ("(light-on)", Atom("light-on")),
        ("light_on", Atom("light_on")),
        ("light_on()", Atom("light_on")),
        ("( at  can   table )", Atom("at", ("can", "table"))),
    ],
)
def test_atom_syntaxes(text: str, expected: Atom) -> None:
    assert parse_atom(text) == expected


@pytest.mark.parametrize("text", ["(at can", "at(can", "", "(a (b))", "a b", "at(can,,x)"])
def test_bad_atoms(text: str) -> None:
    with pytest.raises(InputError, match="is not an atom"):
        parse_atom(text)


def test_all_keys_and_shorthand() -> None:
    line = (
        '{"state": {"(at can table)": true, "(open door)": false, "(dist can)": 0.25},'
        ' "next_state": ["(at can bin)"], "action": "move(can,bin)",'
        ' "objects": {"can": "item"}, "cost": 7, "episode": 3, "success": false}'
    )
    (rec,) = iter_records([line])
    t = rec.transition
    assert t.state.facts == {Atom("at", ("can", "table"))}
    assert t.state.value(Atom("dist", ("can",))) == Fraction(1, 4)
    assert t.next_state.facts == {Atom("at", ("can", "bin"))}
    assert t.action == Atom("move", ("can", "bin"))
    assert (t.cost, t.episode, t.success) == (7, "3", False)
    assert rec.objects == {"can": "item"}


def test_equal_states_are_shared() -> None:
    lines = ['{"state": ["(p a)"], "next_state": ["(q a)"]}'] * 2
    a, b = iter_records(lines)
    assert a.transition.state is b.transition.state


BAD = {
    "missing-next-state": "2: 'next_state' is missing",
    "malformed-json": "1:65: not valid JSON",
    "nan": "1:21: NaN is not a number",
    "infinity": "1:21: Infinity is not a number",
    "negative-cost": "1: 'cost' must be a number > 0",
    "bad-atom": "1: 'state': '(p a' is not an atom",
    "unknown-key": "1: unknown key 'nextstate'",
}


@pytest.mark.parametrize("name", sorted(BAD))
def test_reader_errors_name_file_and_line(fixtures, name: str) -> None:
    path = fixtures / "transitions" / "bad" / f"{name}.jsonl"
    with open(path) as f, pytest.raises(InputError) as info:
        list(iter_records(f, str(path)))
    assert str(info.value).startswith(f"{path}:{BAD[name]}")


names = st.sampled_from(["a", "b", "can", "table", "door-1"])
atoms = st.builds(
    Atom, st.sampled_from(["p", "at", "light_on"]), st.lists(names, max_size=3).map(tuple)
)
numbers = st.integers(-(10**6), 10**6) | st.fractions(max_denominator=8).filter(
    lambda f: f.denominator in (1, 2, 4, 8)
)
states = st.builds(
    State,
    st.frozensets(atoms, max_size=6),
    st.dictionaries(st.builds(Atom, st.just("dist"), st.tuples(names)), numbers).map(FluentMap),
)
transitions = st.builds(
    Transition,
    states,
    states,
    st.none() | st.builds(Atom, st.just("go"), st.tuples(names, names)),
    st.none() | st.integers(1, 100) | st.just(Fraction(3, 2)),
    st.none() | st.sampled_from(["e1", "17"]),
    st.booleans(),
)


@given(transitions)
def test_write_read_round_trip(t: Transition) -> None:
    (rec,) = iter_records(io.StringIO(transition_to_json(t) + "\n"))
    assert rec.transition == t
