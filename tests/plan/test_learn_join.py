"""The hash join of lifted atoms (cdi_plan.learn.join) against a brute-force definition."""

from __future__ import annotations

import itertools

from hypothesis import given, settings
from hypothesis import strategies as st

from cdi_plan.learn.join import bindings
from cdi_plan.model import Atom

OBJECTS = ("a", "b", "c")
TERMS = ("?0", "?1", "?2", "a")  # three variables and a constant
NAMES = ("p", "q")

atoms = st.builds(
    lambda name, args: (name, args),
    st.sampled_from(NAMES),
    st.lists(st.sampled_from(OBJECTS), min_size=1, max_size=2).map(tuple),
)
patterns = st.builds(
    Atom,
    st.sampled_from(NAMES),
    st.lists(st.sampled_from(TERMS), min_size=1, max_size=2).map(tuple),
)


def _brute_force(
    pattern: list[Atom], facts: set[tuple[str, tuple[str, ...]]]
) -> list[dict[str, str]]:
    """Every assignment of the patterns' variables under which each pattern is a fact."""
    variables = sorted({t for a in pattern for t in a.args if t.startswith("?")})
    out = []
    for objs in itertools.product(OBJECTS, repeat=len(variables)):
        binding = dict(zip(variables, objs, strict=True))
        if all((a.name, tuple(binding.get(t, t) for t in a.args)) in facts for a in pattern):
            out.append(binding)
    return out


@settings(max_examples=200, deadline=None)
@given(st.lists(patterns, max_size=3), st.sets(atoms, max_size=8))
def test_bindings_are_exactly_the_satisfying_assignments(
    pattern: list[Atom], facts: set[tuple[str, tuple[str, ...]]]
) -> None:
    index: dict[str, list[tuple[str, ...]]] = {}
    for name, args in sorted(facts):
        index.setdefault(name, []).append(args)
    got = sorted(tuple(sorted(b.items())) for b in bindings(pattern, index, {}))
    assert got == sorted(tuple(sorted(b.items())) for b in _brute_force(pattern, facts))


def test_a_partial_binding_is_kept_and_joined_on() -> None:
    index = {"at": [("t1", "l1"), ("t2", "l2")], "link": [("l1", "l2"), ("l2", "l1")]}
    pattern = [Atom("at", ("?t", "?from")), Atom("link", ("?from", "?to"))]
    assert bindings(pattern, index, {"?t": "t2"}) == [{"?t": "t2", "?from": "l2", "?to": "l1"}]
    assert bindings(pattern, index, {"?t": "t3"}) == []
    assert bindings([], index, {"?t": "t3"}) == [{"?t": "t3"}]
