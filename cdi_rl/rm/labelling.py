"""Labelling functions: from symbolic states to the truth of a machine's atomic formulas.

A *detector* turns an environment's observation and ``info`` into a symbolic
:class:`~cdi_plan.model.State` (the env packages provide them). A :class:`LabelingFunction`
evaluates a fixed tuple of atomic formulas in such a state, as a bit mask (bit ``i`` is
``atoms[i]``), a boolean vector or a set. Masks are cached per state, so an env step that
revisits a symbolic state costs one dictionary look-up.

Atoms the detector never produces make a machine unsatisfiable in silence; they are reported
once each, by name, with :class:`UnknownAtomWarning`: up front against a declared vocabulary
(:meth:`LabelingFunction.check_vocabulary`), and at run time for comparisons on a fluent a state
does not know and for predicates no labelled state has contained after ``warn_after`` states.
"""

from __future__ import annotations

import warnings
from collections.abc import Iterable, Sequence
from typing import Any, Protocol, runtime_checkable

import numpy as np

from cdi_plan.model import Atom, State
from cdi_rl.ltl import Atomic, Compare, Prop, evaluate_atomic, to_str

__all__ = ["Detector", "LabelingFunction", "UnknownAtomWarning"]


class UnknownAtomWarning(UserWarning):
    """A machine reads an atom or fluent its detector does not produce."""


@runtime_checkable
class Detector(Protocol):
    """Map an observation and its ``info`` to a symbolic state.

    A detector may also have a ``vocabulary`` attribute: the atoms and fluents it can produce.
    """

    def __call__(self, observation: Any, info: dict[str, Any]) -> State:
        """Return the symbolic state the observation shows."""
        ...


class LabelingFunction:
    """Evaluate a fixed tuple of atomic formulas in symbolic states.

    :param atoms: the atomic formulas, in bit order.
    :param cache_size: how many states' masks to keep (the cache is emptied when full).
    :param warn_after: how many distinct states to label before reporting predicates never seen.
    """

    __slots__ = ("_cache", "_cache_size", "_count", "_seen", "_warn_after", "_warned", "atoms")

    def __init__(
        self, atoms: Sequence[Atomic], *, cache_size: int = 65_536, warn_after: int = 1_000
    ) -> None:
        self.atoms: tuple[Atomic, ...] = tuple(atoms)
        self._cache: dict[State, int] = {}
        self._cache_size = cache_size
        self._warn_after = warn_after
        self._count = 0
        self._seen: set[str] = set()
        self._warned: set[str] = set()

    def mask(self, state: State) -> int:
        """Return the bit mask of the atoms true in ``state``."""
        hit = self._cache.get(state)
        if hit is not None:
            return hit
        mask = 0
        for i, atomic in enumerate(self.atoms):
            if evaluate_atomic(atomic, state):
                mask |= 1 << i
        self._observe(state)
        if len(self._cache) >= self._cache_size:
            self._cache.clear()
        self._cache[state] = mask
        return mask

    def bits(self, state: State) -> np.ndarray:
        """Return a boolean vector: entry ``i`` is the truth of ``atoms[i]`` in ``state``."""
        return self.unpack(self.mask(state))

    def unpack(self, mask: int) -> np.ndarray:
        """Return the boolean vector of a mask."""
        return np.array([bool(mask >> i & 1) for i in range(len(self.atoms))], dtype=bool)

    def label(self, state: State) -> frozenset[Atomic]:
        """Return the set of atoms true in ``state``."""
        mask = self.mask(state)
        return frozenset(a for i, a in enumerate(self.atoms) if mask >> i & 1)

    def check_vocabulary(self, vocabulary: Iterable[Atom]) -> tuple[Atomic, ...]:
        """Warn once for each atom or fluent of ``atoms`` missing from ``vocabulary``.

        :returns: the atomic formulas whose atom or fluent the vocabulary lacks.
        """
        known = set(vocabulary)
        missing = tuple(a for a in self.atoms if _subject(a) not in known)
        for atomic in missing:
            self._warn(
                str(_subject(atomic)),
                f"{to_str(atomic)} reads an atom the detector does not produce: it is always false",
            )
        return missing

    def _observe(self, state: State) -> None:
        for atomic in self.atoms:
            if isinstance(atomic, Compare) and atomic.fluent not in state.fluents:
                self._warn(
                    str(atomic.fluent),
                    f"fluent {atomic.fluent} is unknown in a labelled "
                    f"state: {to_str(atomic)} is false there",
                )
        if self._count > self._warn_after:
            return
        self._count += 1
        self._seen.update(a.name for a in state.facts)
        if self._count == self._warn_after:
            for atomic in self.atoms:
                if isinstance(atomic, Prop) and atomic.atom.name not in self._seen:
                    self._warn(
                        atomic.atom.name,
                        f"predicate {atomic.atom.name} occurred in none "
                        f"of the first {self._warn_after} labelled states",
                    )

    def _warn(self, name: str, message: str) -> None:
        if name not in self._warned:
            self._warned.add(name)
            warnings.warn(message, UnknownAtomWarning, stacklevel=4)


def _subject(atomic: Atomic) -> Atom:
    return atomic.atom if isinstance(atomic, Prop) else atomic.fluent
