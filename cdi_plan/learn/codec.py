"""Compact state storage: the true atoms of a state as the bits of one integer.

The learner keeps every distinct observation it has seen; as bit masks over a shared atom
index they cost tens of bytes each instead of a set of atoms.
"""

from __future__ import annotations

from collections.abc import Iterable

from cdi_plan.model import Atom, State

__all__ = ["AtomIndex"]

_CACHE_LIMIT = 20_000


class AtomIndex:
    """Number ground atoms in order of first sight; encode sets of them as integers."""

    __slots__ = ("_atoms", "_cache", "_index")

    def __init__(self) -> None:
        self._index: dict[Atom, int] = {}
        self._atoms: list[Atom] = []
        self._cache: dict[frozenset[Atom], int] = {}

    def encode(self, facts: Iterable[Atom]) -> int:
        """Return the mask of ``facts`` (new atoms get new bits)."""
        mask = 0
        index = self._index
        for atom in facts:
            bit = index.get(atom)
            if bit is None:
                bit = index[atom] = len(self._atoms)
                self._atoms.append(atom)
            mask |= 1 << bit
        return mask

    def encode_state(self, state: State) -> int:
        """Return the mask of the true atoms of ``state`` (memoised for recent states)."""
        mask = self._cache.get(state.facts)
        if mask is None:
            mask = self.encode(state.facts)
            if len(self._cache) >= _CACHE_LIMIT:
                self._cache.clear()
            self._cache[state.facts] = mask
        return mask

    def holds(self, mask: int, atom: Atom) -> bool:
        """Return whether ``atom`` is in the set ``mask`` encodes."""
        bit = self._index.get(atom)
        return bit is not None and (mask >> bit) & 1 == 1

    def decode(self, mask: int) -> frozenset[Atom]:
        """Return the atoms of ``mask``."""
        atoms, out, bit = self._atoms, [], 0
        while mask:
            low = mask & -mask
            bit = low.bit_length() - 1
            out.append(atoms[bit])
            mask ^= low
        return frozenset(out)
