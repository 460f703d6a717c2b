"""The learner's bit-mask state codec: encode then decode is the identity, at any size."""

from __future__ import annotations

from hypothesis import given, settings
from hypothesis import strategies as st

from cdi_plan.learn.codec import AtomIndex
from cdi_plan.model import Atom

# sizes on both sides of the bit-by-bit / byte-buffer switch (64 bits)
_SETS = st.lists(st.sets(st.integers(0, 3000), max_size=400), min_size=1, max_size=4)


@settings(max_examples=60, deadline=None)
@given(_SETS)
def test_decode_inverts_encode(sets: list[set[int]]) -> None:
    index = AtomIndex()
    masks = [index.encode(Atom("p", (f"o{i}",)) for i in s) for s in sets]
    for s, mask in zip(sets, masks, strict=True):
        assert index.decode(mask) == {Atom("p", (f"o{i}",)) for i in s}
        assert mask.bit_count() == len(s)


@settings(max_examples=30, deadline=None)
@given(st.sets(st.integers(0, 2000), min_size=1, max_size=300), st.integers(0, 2000))
def test_holds_is_membership(members: set[int], probe: int) -> None:
    index = AtomIndex()
    for i in range(2001):  # fix the numbering: bit i is o{i}
        index.encode([Atom("p", (f"o{i}",))])
    mask = index.encode(Atom("p", (f"o{i}",)) for i in members)
    assert index.holds(mask, Atom("p", (f"o{probe}",))) == (probe in members)
    assert not index.holds(mask, Atom("q"))


def test_a_large_state_encodes_the_same_as_bit_by_bit() -> None:
    index = AtomIndex()
    atoms = [Atom("p", (f"o{i}",)) for i in range(10_000)]
    assert index.encode(atoms) == (1 << 10_000) - 1  # bits in order of first sight
    mask = index.encode(atoms[::3])
    assert mask == sum(1 << i for i in range(0, 10_000, 3))
    assert len(index) == 10_000
