"""Compact state storage: the true atoms of a state as the bits of one integer.

The learner keeps every distinct observation it has seen; as bit masks over a shared atom
index they cost tens of bytes each instead of a set of atoms.

Encoding and decoding take time linear in the mask's length: a Python ``int`` is immutable, so
setting or clearing its bits one at a time (``mask |= 1 << bit``) copies it each time, which made
a state of ``n`` atoms cost ``O(n^2)`` (a line of 8,000 atoms took seconds). Large masks are
built from, and read through, a byte buffer instead (:func:`_mask_of`, :func:`_bits_of`).
"""

from __future__ import annotations

from collections.abc import Iterable
from operator import itemgetter

from cdi_plan.model import Atom, State

__all__ = ["AtomIndex"]

_CACHE_LIMIT = 20_000
_SMALL = 64
"""Up to this many bits, the bit-by-bit loops are faster than the byte buffer."""


class AtomIndex:
    """Number ground atoms in order of first sight; encode sets of them as integers."""

    __slots__ = ("_atoms", "_cache", "_index")

    def __init__(self) -> None:
        self._index: dict[Atom, int] = {}
        self._atoms: list[Atom] = []
        self._cache: dict[frozenset[Atom], int] = {}

    def __len__(self) -> int:
        return len(self._atoms)

    def encode(self, facts: Iterable[Atom]) -> int:
        """Return the mask of ``facts`` (new atoms get new bits)."""
        index, atoms = self._index, self._atoms
        bits = []
        for atom in facts:
            bit = index.get(atom)
            if bit is None:
                bit = index[atom] = len(atoms)
                atoms.append(atom)
            bits.append(bit)
        return _mask_of(bits)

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
        bits = _bits_of(mask)
        if not bits:
            return frozenset()
        if len(bits) == 1:
            return frozenset((self._atoms[bits[0]],))
        return frozenset(itemgetter(*bits)(self._atoms))


def _mask_of(bits: list[int]) -> int:
    """Return the integer whose set bits are ``bits`` (in time linear in the largest bit)."""
    if len(bits) <= _SMALL:
        mask = 0
        for bit in bits:
            mask |= 1 << bit
        return mask
    import numpy as np  # only for large states: classical learning never needs it otherwise

    flags = np.zeros(max(bits) + 1, dtype=np.uint8)
    flags[bits] = 1
    return int.from_bytes(np.packbits(flags, bitorder="little").tobytes(), "little")


def _bits_of(mask: int) -> list[int]:
    """Return the positions of the set bits of ``mask``, lowest first (linear time)."""
    if mask.bit_length() <= _SMALL:
        out = []
        while mask:
            low = mask & -mask
            out.append(low.bit_length() - 1)
            mask ^= low
        return out
    import numpy as np

    raw = np.frombuffer(mask.to_bytes((mask.bit_length() + 7) // 8, "little"), dtype=np.uint8)
    positions: list[int] = np.flatnonzero(np.unpackbits(raw, bitorder="little")).tolist()
    return positions
