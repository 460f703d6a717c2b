"""Context parameters of effects-mode operators: who acts, where, with what.

Without action labels an operator's parameters are the objects of its effect, so a precondition
about any other object is lost: ``serve(?s ?c ?t)`` (the sandwich, the child, the tray) without
the place where the child waits and the tray must be, a fastening without the agent that does it
and the tool in its hand. Applied in a plan, such an operator serves children from anywhere.

A :class:`Context` adds *context parameters*: objects that, in every observed pre-state of the
operator, stand in the same relations to the effect's objects (and to each other), with those
relations as preconditions. It works like the least general generalisation of the pre-states
(Plotkin), one observation at a time:

- the first observation proposes the objects near the effect's (sharing an atom with one, or,
  up to ``depth`` steps, with an object already proposed), the closest and best connected first,
  at most ``limit``; each becomes a variable, and the atoms over parameters, variables and
  constants that name a variable become its candidate preconditions;
- each later observation binds every variable to an object of its pre-state (distinct objects,
  none of the effect's), the binding that keeps the most candidates true (a branch-and-bound
  search with a node budget), and the candidates false under it are dropped; a variable left in
  no candidate is dropped too.

The binding found for an observation satisfies every candidate kept then, and candidates are
only ever dropped afterwards, so the operator with its context stays applicable in every training
pre-state: soundness does not depend on the search finding the best binding (that only decides
how much is kept). Only variables that constrain something are given to the operator
(:meth:`Context.preconditions`): one with an atom whose predicate some transition changes, one
whose static relations tie two of the operator's own terms (parameters, constants) together
(logistics' city, ``(in-city ?from ?c)`` and ``(in-city ?to ?c)``); the tap where the agent
loads counts as changing (``x(?a) = x(?t)``: the agent moves). A variable that only says "some
waypoint is visible from ``?to``", "some location, ``(location ?l)``, is in the city" or "a
path, a path and a link lead back from here" (driverlog's road map) would add groundings, and
ENHSP time, and nothing else. Two more need a *role*, one object in every observed pre-state
(no other object fits the variable's atoms there, all else bound as observed): a variable in
static relations only (on small training maps some third location is linked to both ends of
every drive; on a map where two are, it is a witness, not the city of both ends), and a
variable tied to none of the operator's terms, even through other variables ("some truck is
empty": any of the empty trucks would do).

Numeric relations count too: an effect object and another object with equal values of one
function of one argument (coordinates, levels) stand in the pseudo-relation ``(==x a t)``
(:func:`_equal_values`), written out as ``(= (x ?a) (x ?t))``.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from collections.abc import Set as AbstractSet
from dataclasses import dataclass, field

from cdi_plan.model import Atom, Number, State, is_variable
from cdi_plan.numeric import Expr, NumericCondition

__all__ = ["EQUAL", "Context", "equality_condition", "is_equality"]

_NODES = 4000
"""Search nodes per observation before the best binding found so far is taken."""


@dataclass(slots=True)
class Context:
    """The context parameters of one effects-mode operator (variables ``?arity``, ...).

    :ivar arity: the number of effect parameters (``?0`` ... ``?arity-1``).
    :ivar depth: how many steps away from the effect's objects a proposed object may be.
    :ivar limit: at most this many context variables.
    :ivar atoms: the candidate preconditions naming a context variable (``None``: none seen).
    :ivar objects: the objects each variable was bound to.
    :ivar bindings: see below.
    """

    arity: int
    depth: int = 2
    limit: int = 6
    atoms: set[Atom] | None = None
    objects: dict[str, set[str]] = field(default_factory=dict)
    bindings: list[dict[str, str]] = field(default_factory=list)
    """The binding of every term in each observation, in order (:meth:`observe`)."""

    def reset(self) -> None:
        """Forget everything (the accumulator replays its observations)."""
        self.atoms = None
        self.objects = {}
        self.bindings = []

    def observe(self, args: Sequence[str], s: State, constants: Iterable[str]) -> None:
        """Generalise over one pre-state, the effect's objects being ``args``."""
        fixed = {f"?{i}": o for i, o in enumerate(args)}
        consts = set(constants)
        s = State(s.facts | _equal_values(args, s), s.fluents) if s.fluents else s
        if self.atoms is None:
            self._propose(fixed, s, consts)
            return
        if not self.atoms:
            return
        binding = _best_binding(self.atoms, fixed, s, consts)
        full = {**fixed, **binding}
        self.atoms = {a for a in self.atoms if _ground(a, full) in s.facts}
        alive = {t for a in self.atoms for t in a.args if t not in fixed and is_variable(t)}
        self.objects = {v: objs for v, objs in self.objects.items() if v in alive}
        for v in self.objects:
            self.objects[v].add(binding[v])
        self.bindings.append(full)

    def _propose(self, fixed: dict[str, str], s: State, constants: set[str]) -> None:
        chosen = _nearby(set(fixed.values()), s.facts, constants, self.depth, self.limit)
        names = {o: f"?{self.arity + i}" for i, o in enumerate(chosen)}
        terms = {o: v for v, o in fixed.items()} | names
        atoms = set()
        for fact in s.facts:
            if any(o in names for o in fact.args) and all(
                o in terms or o in constants for o in fact.args
            ):
                atoms.add(Atom(fact.name, tuple(terms.get(o, o) for o in fact.args)))
        self.atoms = atoms
        alive = {t for a in atoms for t in a.args if t in names.values()}
        self.objects = {v: {o} for o, v in names.items() if v in alive}
        self.bindings.append({**fixed, **{v: o for o, v in names.items()}})

    def preconditions(
        self,
        dynamic: Callable[[str], bool],
        own: AbstractSet[Atom] = frozenset(),
        pre_states: Callable[[], Iterable[frozenset[Atom]]] | None = None,
    ) -> tuple[list[str], set[Atom]]:
        """Return the context variables that constrain something, in order, and their atoms.

        :param dynamic: whether some transition changes the predicate of that name (for an
            equality ``(==f a b)``, whether ``f`` changes).
        :param own: the operator's other preconditions. A variable always bound to the same
            object is left out when they say the same about that object as a constant
            (``(at ?t ?p)`` with ``?p`` always ``kitchen``, next to ``(at ?t kitchen)``).
        :param pre_states: the true atoms of every observed pre-state, in the order observed;
            without them, a variable in static relations only is never found ambiguous.
        """
        if not self.atoms:
            return [], set()
        keep = set(self.objects)
        atoms = set(self.atoms)
        while True:  # dropping one variable can leave another constraining nothing
            dropped = {v for v in keep if not self._constrains(v, atoms, dynamic, own, pre_states)}
            if not dropped:
                break
            keep -= dropped
            atoms = {a for a in atoms if dropped.isdisjoint(a.args)}
        return sorted(keep, key=lambda v: int(v[1:])), atoms

    def _constrains(
        self,
        v: str,
        atoms: set[Atom],
        dynamic: Callable[[str], bool],
        own: AbstractSet[Atom],
        pre_states: Callable[[], Iterable[frozenset[Atom]]] | None,
    ) -> bool:
        """Return whether context variable ``v`` constrains something (:meth:`preconditions`)."""
        mine = [a for a in atoms if v in a.args]
        objs = self.objects[v]
        if len(objs) == 1 and all(_ground(a, {v: next(iter(objs))}) in own for a in mine):
            return False
        if any(dynamic(a.name) for a in mine):
            # where the tray is, who holds the tool, whose coordinates match; not "some truck
            # is empty", tied to none of the operator's terms, unless it is always one object
            if v in _connected(atoms, self._is_context):
                return True
            return pre_states is None or not self._ambiguous(v, set(mine), pre_states())
        # static relations only: they must tie two of the operator's own terms together (the
        # city of both ends of a drive); a chain through other context variables around a
        # location ("a path, a path, a link back") holds near every location of a road map;
        # and they must name one object, a role (the city of both ends), not some witness of
        # several (a third location linked to both ends, in a small map)
        anchored = {t for a in mine for t in a.args if t != v and not self._is_context(t)}
        if len(anchored) < 2:
            return False
        return pre_states is None or not self._ambiguous(v, set(mine), pre_states())

    def _ambiguous(self, v: str, mine: set[Atom], pre_states: Iterable[frozenset[Atom]]) -> bool:
        """Return whether, in some observed pre-state, another object fits ``v``'s atoms."""
        return any(
            _alternatives(v, mine, full, facts)
            for full, facts in zip(self.bindings, pre_states, strict=False)
        )

    def _is_context(self, term: str) -> bool:
        return is_variable(term) and int(term[1:]) >= self.arity


EQUAL = "\x00=="
"""Prefix of the pseudo-atoms ``(==x a t)``: ``x(a) = x(t)`` in the pre-state."""


def is_equality(atom: Atom) -> bool:
    """Return whether ``atom`` stands for equal values of one function (:func:`_equal_values`)."""
    return atom.name.startswith(EQUAL)


def equality_condition(atom: Atom) -> NumericCondition:
    """Return ``f(a) - f(b) = 0`` for the pseudo-atom ``(==f a b)``."""
    name = atom.name[len(EQUAL) :]
    a, b = atom.args
    return NumericCondition(Expr.of([((Atom(name, (a,)),), 1), ((Atom(name, (b,)),), -1)]), "=")


def _equal_values(args: Sequence[str], s: State) -> frozenset[Atom]:
    """Return ``(==f a o)`` for each effect object ``a`` and object ``o`` with ``f(a) = f(o)``.

    Numeric relations to other objects are context too: a load happens where the agent's
    coordinates equal the tap's (``(= (x ?a) (x ?t))``), and the tap changes in no effect.
    Only functions of one argument are compared (coordinates, levels).
    """
    mine = set(args)
    by_value: dict[tuple[str, Number], list[str]] = {}
    for f, v in s.fluents.items():
        if len(f.args) == 1:
            by_value.setdefault((f.name, v), []).append(f.args[0])
    out: set[Atom] = set()
    for (name, _), objects in by_value.items():
        if len(objects) > 1 and mine.intersection(objects):
            for a in mine.intersection(objects):
                out.update(Atom(EQUAL + name, (a, o)) for o in objects if o not in mine)
    return frozenset(out)


def _nearby(
    start: set[str], facts: Iterable[Atom], constants: set[str], depth: int, limit: int
) -> list[str]:
    """Return up to ``limit`` objects within ``depth`` atoms of ``start``, nearest first.

    Within one distance, the objects sharing more atoms with those already reached come first,
    then by name (a deterministic order).
    """
    facts = list(facts)
    reached = set(start)
    out: list[str] = []
    for _ in range(depth):
        links: dict[str, int] = {}
        for fact in facts:
            if not reached.intersection(fact.args):
                continue
            for o in fact.args:
                if o not in reached and o not in constants:
                    links[o] = links.get(o, 0) + 1
        if not links:
            break
        layer = sorted(links, key=lambda o: (-links[o], o))
        out += layer[: limit - len(out)]
        reached |= set(layer)
        if len(out) >= limit:
            break
    return out


def _connected(atoms: set[Atom], is_context: Callable[[str], bool]) -> set[str]:
    """Return the terms that ``atoms`` link, directly or through others, to a non-context term."""
    reached = {t for a in atoms for t in a.args if not is_context(t)}
    grew = True
    while grew:
        grew = False
        for a in atoms:
            if len(a.args) > 1 and not reached.issuperset(a.args) and reached.intersection(a.args):
                reached.update(a.args)
                grew = True
    return reached


def _alternatives(v: str, atoms: set[Atom], full: dict[str, str], facts: frozenset[Atom]) -> bool:
    """Return whether an object other than ``full[v]`` satisfies every atom of ``v`` in ``facts``.

    The other terms keep their objects of ``full``; the alternative is none of them.
    """
    mine = sorted(a for a in atoms if v in a.args)
    if not mine:
        return False
    bound = {t: o for t, o in full.items() if t != v}
    first = mine[0]
    picks = {
        pick
        for fact in facts
        if fact.name == first.name and len(fact.args) == len(first.args)
        if (pick := _match(first.args, fact.args, v, bound)) is not None
    }
    taken = set(full.values())
    for obj in picks - taken:
        trial = {**bound, v: obj}
        if all(_ground(a, trial) in facts for a in mine[1:]):
            return True
    return False


def _ground(atom: Atom, binding: dict[str, str]) -> Atom:
    return Atom(atom.name, tuple(binding.get(t, t) for t in atom.args))


def _best_binding(
    atoms: set[Atom], fixed: dict[str, str], s: State, constants: set[str]
) -> dict[str, str]:
    """Return the binding of the context variables that keeps the most ``atoms`` true in ``s``.

    Variables are bound one at a time, those with the most atoms over already bound terms
    first; each to an object that makes one of those atoms true, or to none (its atoms are then
    lost). A branch-and-bound search, cut off after :data:`_NODES` nodes.
    """
    variables = sorted(
        {t for a in atoms for t in a.args if is_variable(t) and t not in fixed},
        key=lambda v: int(v[1:]),
    )
    names = {a.name for a in atoms}
    index: dict[tuple[str, int, str], list[tuple[str, ...]]] = {}
    for fact in s.facts:
        if fact.name in names:
            index.setdefault((fact.name, -1, ""), []).append(fact.args)
            for i, o in enumerate(fact.args):
                index.setdefault((fact.name, i, o), []).append(fact.args)
    search = _Search(atoms, fixed, s.facts, index, set(fixed.values()) | constants)
    search.run(variables)
    return search.best


class _Search:
    """Branch and bound over the context variables' objects (see :func:`_best_binding`)."""

    def __init__(
        self,
        atoms: set[Atom],
        fixed: dict[str, str],
        facts: frozenset[Atom],
        index: dict[tuple[str, int, str], list[tuple[str, ...]]],
        taken: set[str],
    ) -> None:
        self.atoms = sorted(atoms)
        self.fixed, self.facts, self.index, self.taken = fixed, facts, index, taken
        self.best: dict[str, str] = {}
        self.best_score = -1
        self.nodes = 0

    def run(self, variables: list[str]) -> None:
        self._extend({}, variables, 0)

    def _extend(self, binding: dict[str, str], free: list[str], score: int) -> None:
        self.nodes += 1
        if score + self._open(binding, free) <= self.best_score:
            return  # cannot beat the best binding found
        if not free:
            self.best, self.best_score = dict(binding), score
            return
        var = max(free, key=lambda v: (self._ready(v, binding), -int(v[1:])))
        rest = [v for v in free if v != var]
        used = set(binding.values()) | self.taken
        options = [o for o in self._candidates(var, binding) if o not in used]
        for obj in options:
            if self.nodes > _NODES and self.best_score >= 0:
                return
            binding[var] = obj
            self._extend(binding, rest, score + self._gained(var, binding))
            del binding[var]
        self._extend(binding, rest, score)  # leave it unbound: its atoms are lost

    def _known(self, binding: dict[str, str]) -> dict[str, str]:
        return {**self.fixed, **binding}

    def _ready(self, var: str, binding: dict[str, str]) -> int:
        """Count the atoms of ``var`` whose other terms are all bound (or objects)."""
        bound = self._known(binding)
        return sum(
            1
            for a in self.atoms
            if var in a.args and all(t == var or not is_variable(t) or t in bound for t in a.args)
        )

    def _candidates(self, var: str, binding: dict[str, str]) -> list[str]:
        """Return the objects that make some atom of ``var`` true, given ``binding``."""
        bound = self._known(binding)
        out: set[str] = set()
        for a in self.atoms:
            if var not in a.args:
                continue
            key = (a.name, -1, "")  # every fact of the predicate, unless a term narrows it
            for i, t in enumerate(a.args):
                obj = t if not is_variable(t) else bound.get(t)
                if obj is not None:
                    key = (a.name, i, obj)
                    break
            for args in self.index.get(key, ()):
                if len(args) == len(a.args):
                    pick = _match(a.args, args, var, bound)
                    if pick is not None:
                        out.add(pick)
        return sorted(out)

    def _gained(self, var: str, binding: dict[str, str]) -> int:
        """Count the atoms made true by binding ``var`` (all their terms now bound)."""
        bound = self._known(binding)
        gained = 0
        for a in self.atoms:
            if var in a.args and all(not is_variable(t) or t in bound for t in a.args):
                gained += _ground(a, bound) in self.facts
        return gained

    def _open(self, binding: dict[str, str], free: list[str]) -> int:
        """Count the atoms not yet decided (an upper bound on what is left to gain)."""
        return sum(1 for a in self.atoms if any(t in free for t in a.args))


def _match(
    pattern: tuple[str, ...], args: tuple[str, ...], var: str, bound: dict[str, str]
) -> str | None:
    """Return the object ``var`` takes if ``pattern`` can match ``args``, else ``None``."""
    pick: str | None = None
    for term, obj in zip(pattern, args, strict=True):
        if term == var:
            if pick is not None and pick != obj:
                return None
            pick = obj
        elif is_variable(term):
            value = bound.get(term)
            if value is not None and value != obj:
                return None
        elif term != obj:
            return None
    return pick
