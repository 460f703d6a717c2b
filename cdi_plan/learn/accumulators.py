"""Per-operator accumulators: what the data says about one operator so far.

Each accumulator keeps the intersections that define a safe (SAM-style) operator:

- preconditions: lifted atoms true in every pre-state (optionally, negative ones: false in
  every pre-state);
- add effects: lifted atoms that explained an observed addition and were true in every
  post-state;
- delete effects: lifted atoms that explained an observed deletion and were false in every
  post-state, or, where true, re-added by an add effect (PDDL applies deletes before adds, so
  ``(not (q ?a ?b))`` with ``(q ?b ?b)`` leaves ``(q o o)`` true for ``?a = ?b = o``).

After the first observation, a new observation only filters the current candidates, so the
cost of adding a transition does not grow with the number already seen. The distinct
observations are kept (not every transition), to check a newly explained lifting against the
past and to recompute when a new constant appears.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterator
from dataclasses import dataclass, field

from cdi_plan.domain import OBJECT
from cdi_plan.learn.codec import AtomIndex
from cdi_plan.learn.context import Context
from cdi_plan.learn.lifting import Lifter, repeated_positions, variable
from cdi_plan.learn.numeric_rows import NumericRows
from cdi_plan.learn.numeric_rows import changed as changed_fluents
from cdi_plan.learn.shared import SharedPreconditions
from cdi_plan.model import Atom, Number, State

__all__ = ["Accumulator", "Observation"]

Observation = tuple[tuple[str, ...], int, int]
"""``(objects bound to the parameters, pre-state mask, post-state mask)`` (see
:class:`~cdi_plan.learn.codec.AtomIndex`)."""


@dataclass(slots=True)
class _Costs:
    """Running cost statistics."""

    count: int = 0
    minimum: Number | None = None
    total: Number = 0

    def add(self, cost: Number | None) -> None:
        if cost is None:
            return
        self.count += 1
        self.total += cost
        if self.minimum is None or cost < self.minimum:
            self.minimum = cost


@dataclass(slots=True)
class Accumulator:
    """Everything learned about one operator.

    :ivar name: the operator (or action) name.
    :ivar arity: the number of parameters.
    :ivar predicates: arity of every predicate seen so far (shared with the learner), for
        negative candidates.
    :ivar index: the atom index the observations are encoded with (shared with the learner).
    :ivar negative: whether to learn negative preconditions.
    :ivar all_constants: treat every object as a constant (grounded operators).
    :ivar constants: non-parameter objects allowed in lifted atoms.
    :ivar precondition_objects: more objects allowed in lifted *negative preconditions* only
        (shared with the learner): ``(not (locked door))`` for a move only ever seen with the
        door unlocked. An object that some observation bound to a parameter is not used this
        way (the parameter stands for it).
    :ivar shared: preconditions over objects every problem shares (:mod:`~.shared`), or
        ``None`` when the learner does not look for them.
    :ivar context: the context parameters of an effects-mode operator (:mod:`~.context`), or
        ``None``.
    :ivar observations: the distinct observations, in the order first seen (a dict used as an
        ordered set: recomputing replays them in that order, so the result is deterministic).
    :ivar equal_positions: the parameter positions ``(i, j)``, ``i < j``, some observation
        bound to one object.
    """

    name: str
    arity: int
    predicates: dict[str, int] = field(default_factory=dict)
    index: AtomIndex = field(default_factory=AtomIndex)
    negative: bool = False
    all_constants: bool = False
    constants: set[str] = field(default_factory=set)
    precondition_objects: set[str] = field(default_factory=set)
    support: int = 0
    costs: _Costs = field(default_factory=_Costs)
    observations: dict[Observation, None] = field(default_factory=dict)
    param_objects: list[set[str]] = field(default_factory=list)
    equal_positions: set[tuple[int, int]] = field(default_factory=set)
    pre: set[Atom] | None = None
    neg_pre: set[Atom] | None = None
    post: set[Atom] | None = None
    add_explained: set[Atom] = field(default_factory=set)
    del_explained: set[Atom] = field(default_factory=set)
    del_rescuers: dict[Atom, set[Atom]] = field(default_factory=dict)
    del_banned: set[Atom] = field(default_factory=set)
    numeric: NumericRows = field(default_factory=NumericRows)
    shared: SharedPreconditions | None = None
    context: Context | None = None

    def __post_init__(self) -> None:
        if not self.param_objects:
            self.param_objects = [set() for _ in range(self.arity)]

    @property
    def variables(self) -> tuple[str, ...]:
        """Return the internal parameter variables."""
        return tuple(variable(i) for i in range(self.arity))

    def lifter(self, args: tuple[str, ...], *facts: frozenset[Atom]) -> Lifter:
        """Return the lifter of one grounding (every object of ``facts`` if all are constants)."""
        constants: set[str] = set(self.constants)
        if self.all_constants:
            for atoms in facts:
                constants.update(o for a in atoms for o in a.args)
        return Lifter(args, constants)

    def negative_lifter(self, args: tuple[str, ...], lifter: Lifter) -> Lifter:
        """Return ``lifter`` with the precondition objects (negative preconditions' lifter)."""
        if self.all_constants or self.precondition_objects <= lifter.constants:
            return lifter
        return Lifter(args, lifter.constants | self.precondition_objects)

    def pre_states(self) -> Iterator[frozenset[Atom]]:
        """Return the true atoms of each observation's pre-state, in the order observed."""
        return (self.index.decode(obs[1]) for obs in self.observations)

    def _decoded(self, obs: Observation) -> tuple[Lifter, State, State]:
        s, s2 = (State(self.index.decode(m)) for m in obs[1:])
        return self.lifter(obs[0], s.facts, s2.facts), s, s2

    def observe(self, args: tuple[str, ...], s: State, s2: State, cost: Number | None) -> None:
        """Add one successful transition of this operator."""
        self.support += 1
        self.costs.add(cost)
        self.numeric.observe(args, s, s2)
        changed = changed_fluents(s.fluents, s2.fluents)
        obs = (args, self.index.encode_state(s), self.index.encode_state(s2))
        if obs in self.observations:
            self._add_constants(args, changed)
            return
        self.observations[obs] = None
        for objs, arg in zip(self.param_objects, args, strict=True):
            objs.add(arg)
        if len(set(args)) < len(args):
            self.equal_positions |= repeated_positions(args)
        if self._add_constants(args, [*changed, *(s2.facts ^ s.facts)]):
            return
        lifter = self.lifter(args, s.facts, s2.facts)
        self._filter(args, lifter, s, s2)
        self._explain(lifter, s, s2, obs)

    def _add_constants(self, args: tuple[str, ...], changed: list[Atom]) -> bool:
        """Make the non-argument objects of changed atoms constants; recompute if there are new."""
        if self.all_constants:
            return False
        bound = set(args)  # a set: an effect of thousands of objects has thousands of arguments
        missing = {o for a in changed for o in a.args if o not in bound} - self.constants
        if not missing:
            return False
        self.constants |= missing
        self.recompute()
        return True

    def _filter(self, args: tuple[str, ...], lifter: Lifter, s: State, s2: State) -> None:
        if self.pre is None or self.all_constants:
            self.pre = self._intersect(self.pre, lifter.lift_all(s.facts))
            self.post = self._intersect(self.post, lifter.lift_all(s2.facts))
        else:
            self.pre = {a for a in self.pre if lifter.ground(a) in s.facts}
            assert self.post is not None
            self.post = {a for a in self.post if lifter.ground(a) in s2.facts}
        if self.shared is not None and not self.all_constants:
            self.shared.observe(args, self.constants, s)
        if self.context is not None:
            self.context.observe(args, s, self.constants)
        if self.negative:
            self._filter_negative(self.negative_lifter(args, lifter), s)

    @staticmethod
    def _intersect(old: set[Atom] | None, new: set[Atom]) -> set[Atom]:
        return new if old is None else old & new

    def _filter_negative(self, lifter: Lifter, s: State) -> None:
        if self.neg_pre is None:
            self.neg_pre = {
                a
                for a in self.all_liftings(lifter, self.predicates)
                if lifter.ground(a) not in s.facts
            }
            return
        if len(self.neg_pre) <= len(s.facts):
            self.neg_pre = {a for a in self.neg_pre if lifter.ground(a) not in s.facts}
        else:  # fewer true atoms than candidates: drop the liftings of the true ones
            self.neg_pre -= lifter.lift_all(s.facts)

    def all_liftings(self, lifter: Lifter, predicates: dict[str, int]) -> set[Atom]:
        """Return every lifted atom of ``predicates`` over the parameters and constants."""
        terms = [*self.variables, *sorted(lifter.constants)]
        return {
            Atom(name, args)
            for name, arity in predicates.items()
            for args in itertools.product(terms, repeat=arity)
        }

    def seed_negative(self, predicates: dict[str, int]) -> None:
        """Add the liftings of predicates never seen true before as negative candidates."""
        if self.negative and self.neg_pre is not None:
            terms = self.constants | self.precondition_objects
            self.neg_pre |= self.all_liftings(Lifter((), terms), predicates)

    def _explain(self, lifter: Lifter, s: State, s2: State, obs: Observation) -> None:
        self.add_explained |= lifter.lift_all(s2.facts - s.facts)
        for d in self.del_explained - self.del_banned:
            if lifter.ground(d) in s2.facts:
                self._conflict(d, obs)
        fresh = lifter.lift_all(s.facts - s2.facts) - self.del_explained
        for d in fresh:
            self.del_explained.add(d)
            for past in self.observations:
                if past is not obs and self._holds_after(d, past):
                    self._conflict(d, past)

    def _holds_after(self, d: Atom, obs: Observation) -> bool:
        """Return whether the grounding of ``d`` is true in the post-state of ``obs``."""
        ground = d if self.all_constants else Lifter(obs[0]).ground(d)
        return self.index.holds(obs[2], ground)

    def _conflict(self, d: Atom, obs: Observation) -> None:
        """Record that deleting ``d`` contradicts ``obs`` unless an add effect restores it.

        The lifted atoms that could restore it are intersected over all such observations; when
        none is left, ``d`` cannot be a delete effect.
        """
        lifter = self._decoded(obs)[0] if self.all_constants else Lifter(obs[0], self.constants)
        options = {a for a in lifter.lift(lifter.ground(d)) if a != d}
        old = self.del_rescuers.get(d)
        rescuers = options if old is None else old & options
        self.del_rescuers[d] = rescuers
        if not rescuers:
            self.del_banned.add(d)

    def recompute(self) -> None:
        """Recompute every intersection from the kept observations (a constant appeared)."""
        self.pre = self.post = self.neg_pre = None
        if self.shared is not None:
            self.shared.reset()
        if self.context is not None:
            self.context.reset()
        self.add_explained, self.del_explained, self.del_banned = set(), set(), set()
        self.del_rescuers = {}
        for obs in self.observations:
            lifter, s, s2 = self._decoded(obs)
            self._filter(obs[0], lifter, s, s2)
            self._explain(lifter, s, s2, obs)

    def replay_shared(self) -> None:
        """Recompute the preconditions over shared objects (a shared object was added)."""
        if self.shared is None or self.all_constants:
            return
        self.shared.reset()
        for args, pre, _ in self.observations:
            self.shared.observe(args, self.constants, State(self.index.decode(pre)))

    # -- results ----------------------------------------------------------------------------

    def precondition(self) -> frozenset[Atom]:
        """Return the positive preconditions (with those over shared objects)."""
        own = frozenset(self.pre or ())
        if self.shared is None or not self.shared.atoms:
            return own
        kinds = self.shared.shared.types
        types = [
            next(iter(t)) if len(t := {kinds.get(o, OBJECT) for o in objs}) == 1 else OBJECT
            for objs in self.param_objects
        ]
        return own | self.shared.usable(self.param_objects, types, self.constants)

    def negative_precondition(self) -> frozenset[Atom]:
        """Return the negative preconditions (empty unless learned)."""
        return self._over_allowed_objects(self.neg_pre)

    def _over_allowed_objects(self, atoms: set[Atom] | None) -> frozenset[Atom]:
        """Drop the atoms naming a precondition object that some parameter was bound to."""
        if not atoms:
            return frozenset()
        extra = self.precondition_objects - self.constants
        if self.all_constants or not extra:
            return frozenset(atoms)
        bound = extra.intersection(set().union(*self.param_objects))
        if not bound:
            return frozenset(atoms)
        return frozenset(a for a in atoms if bound.isdisjoint(a.args))

    def effects(self) -> tuple[frozenset[Atom], frozenset[Atom]]:
        """Return ``(add, delete)``: the add effects include those that restore a deletion."""
        post = self.post or set()
        add = set(self.add_explained & post)
        delete = set()
        for d in self._needed_deletes(self.del_explained - self.del_banned):
            rescuers = self.del_rescuers.get(d)
            if rescuers is None:
                delete.add(d)
                continue
            usable = sorted(rescuers & post)
            if usable:
                delete.add(d)
                preferred = [a for a in usable if a in add]
                add.add((preferred or usable)[0])
        return frozenset(add), frozenset(delete)

    def _needed_deletes(self, candidates: set[Atom]) -> list[Atom]:
        """Return the ``candidates`` some observation needs, in order.

        An object bound to two parameters lifts its deleted atom twice (tpp's ``buy`` with
        ``?l2`` and ``?l3`` the same level deletes ``(on-sale ?g ?m ?l2)`` *and* ``?l3``); the
        second lifting is kept only where no other kept one covers that deletion, so a delete
        the data never shows on its own is not predicted for groundings of distinct objects.
        Every observed deletion stays covered: the post-states are reproduced as before.
        """
        if self.all_constants or len(candidates) < 2:
            return sorted(candidates)
        keep: set[Atom] = set()
        choices: list[list[Atom]] = []
        index = self.index
        for args, pre, post in self.observations:
            lifter = Lifter(args, self.constants)
            for g in index.decode(pre & ~post):
                options = sorted(d for d in lifter.lift(g) if d in candidates)
                if len(options) == 1:
                    keep.add(options[0])
                elif options:
                    choices.append(options)
        for options in choices:
            if keep.isdisjoint(options):
                keep.add(options[0])
        return sorted(keep)

    def unexplained(self) -> list[str]:
        """Describe the observations the learned effects do not reproduce (non-STRIPS data).

        The predicted post-state ``(s - D) | A`` differs from the observed one exactly on the
        adds not observed after, the deletes (not re-added) observed after, and the atoms that
        changed although no effect names them; only the changed atoms are decoded, so the
        check costs the size of the change, not of the state.
        """
        (add, delete), out = self.effects(), []
        index = self.index
        for args, pre, post in sorted(self.observations):
            ground = Lifter(args).ground
            adds = {ground(a) for a in add}
            deletes = {ground(d) for d in delete} - adds
            wrong = {a for a in adds if not index.holds(post, a)}
            wrong |= {d for d in deletes if index.holds(post, d)}
            wrong |= index.decode(pre ^ post) - adds - deletes
            if wrong:
                diff = sorted(map(str, wrong))
                out.append(f"{self.name}{list(args)}: mispredicts {' '.join(diff[:4])}")
        return out
