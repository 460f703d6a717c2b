"""Objects every training problem shares, and the preconditions that name them.

A domain's *constants* (childsnack's ``kitchen``, the paper's ``table``) are objects that every
problem of the domain has, under the same name and type. An operator may require a fact about one
that is not its parameter: ``put_on_tray(?s ?t)`` needs ``(at ?t kitchen)``. Lifting over the
parameters alone drops such a fact, so the learned operator puts sandwiches on trays anywhere.

:class:`SharedObjects` finds the candidates: the objects present in every training problem (an
episode's declared objects and the objects of its states), with one type (the vocabulary
rejects an object given two). :class:`SharedPreconditions` keeps, for one operator, the lifted
atoms true in every pre-state that name at least one parameter and at least one candidate (the
atoms over parameters only are the accumulator's own). Only some of them are offered as
preconditions (:meth:`SharedPreconditions.usable`), those that cannot be accidents of the
training problems:

- its candidates are still shared by every problem seen, never bound to a parameter of the
  operator, and (in typed data) of a type none of its parameters has: ``kitchen`` is a place
  of ``move_tray``, where ``(at ?t kitchen)`` would only say where one tray was, and rovers'
  ``sample_rock(?r ?s ?p)`` samples at waypoints, so ``(visible ?p waypoint1)`` only says
  which waypoints the walks sampled at;
- each of its parameters was bound to two objects or more: with one rover in the data,
  ``(store_of rover0store ?r)`` holds in every observation of every rover action;
- it names a parameter: an atom over candidates alone (``(waiting child1 table2)``, the same in
  every training problem by chance) would hold in every training state and say nothing.

The candidates only shrink as problems arrive, and lifting commutes with dropping candidates, so
the atoms are filtered at output and never recomputed; a candidate added later (an object first
seen late in the only problem so far) makes the accumulators recompute them from their
observations (:attr:`SharedObjects.version`).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field

from cdi_plan.domain import OBJECT
from cdi_plan.learn.lifting import Lifter
from cdi_plan.model import Atom, State, is_variable

__all__ = ["SharedObjects", "SharedPreconditions"]


@dataclass(slots=True)
class SharedObjects:
    """The objects present in every problem (episode) seen so far.

    :ivar types: the type of each object (the learner's vocabulary; absent: ``object``).
    :ivar objects: the current candidates (read by the accumulators; do not mutate).
    :ivar version: incremented whenever a candidate is added (not when one is dropped).
    """

    types: Mapping[str, str] = field(default_factory=dict)
    objects: set[str] = field(default_factory=set)
    version: int = 0
    _episodes: dict[str | None, set[str]] = field(default_factory=dict)
    _pending: set[str] = field(default_factory=set)
    _seen: set[tuple[str | None, State]] = field(default_factory=set)  # recent, bounded

    def declare(self, objects: Iterable[str]) -> None:
        """Record objects declared for the problem of the next transition."""
        self._pending.update(objects)

    def observe(self, episode: str | None, *states: State) -> None:
        """Record the objects of ``states``, part of ``episode``'s problem."""
        known = self._episodes.get(episode)
        fresh = set(self._pending)
        self._pending.clear()
        if len(self._seen) > 20_000:
            self._seen.clear()
        for s in states:
            if (episode, s) not in self._seen:  # a state's objects are read once per episode
                self._seen.add((episode, s))
                fresh |= s.objects()
        if known is None:
            self._episodes[episode] = fresh
            if len(self._episodes) == 1:
                self._grow(fresh)
            else:
                self.objects &= fresh
            return
        new = fresh - known
        if not new:
            return
        known |= new
        self._grow({o for o in new if all(o in objs for objs in self._episodes.values())})

    def _grow(self, objects: set[str]) -> None:
        if not objects <= self.objects:
            self.objects |= objects
            self.version += 1


@dataclass(slots=True)
class SharedPreconditions:
    """Lifted atoms naming a parameter and a shared object, true in every pre-state so far."""

    shared: SharedObjects
    atoms: set[Atom] | None = None

    def observe(self, args: tuple[str, ...], constants: set[str], s: State) -> None:
        """Intersect with the liftings of one pre-state (``args``: the parameters' objects)."""
        if self.atoms is None:
            lifter = Lifter(args, constants | self.shared.objects)
            self.atoms = {a for a in lifter.lift_all(s.facts) if _names_shared(a, constants)}
            return
        ground = Lifter(args).ground
        self.atoms = {a for a in self.atoms if ground(a) in s.facts}

    def reset(self) -> None:
        """Forget everything (the accumulator recomputes from its observations)."""
        self.atoms = None

    def usable(
        self, bound: Sequence[set[str]], types: Sequence[str], constants: set[str]
    ) -> frozenset[Atom]:
        """Return the atoms that may be preconditions (see the module docstring).

        :param bound: the objects each parameter was bound to.
        :param types: the type of each parameter (``object`` when untyped).
        :param constants: the operator's own constants.
        """
        if not self.atoms:
            return frozenset()
        kinds = self.shared.types
        taken = set(types) - {OBJECT}
        allowed = {
            o for o in self.shared.objects.difference(*bound) if kinds.get(o, OBJECT) not in taken
        }
        varied = {f"?{i}" for i, objs in enumerate(bound) if len(objs) > 1}

        def fits(term: str) -> bool:
            return term in varied if is_variable(term) else term in allowed or term in constants

        return frozenset(a for a in self.atoms if all(map(fits, a.args)))


def _names_shared(atom: Atom, constants: set[str]) -> bool:
    """Return whether ``atom`` has a variable and a term that is no constant of the operator."""
    terms = atom.args
    return any(is_variable(t) for t in terms) and any(
        not is_variable(t) and t not in constants for t in terms
    )
