"""What the data implies about a labelled operator's preconditions, beyond what held each time.

**Inequalities** (:func:`distinct_pairs`): ``(not (= ?a ?b))`` for parameters that never named
one object. Hiking's ``drive_passenger`` moves a driver ``?x1`` and a passenger ``?x5`` who are
at one place; the walk never shows one person as both, and nothing else in the precondition says
they differ, so without ``(not (= ?x1 ?x5))`` the learned operator drives one person twice. The
rule, per pair of parameters of a labelled operator:

- the two *could* name one object: some object of one and some object of the other share a type
  (parameters over disjoint types are distinct by typing);
- no observation bound them to one object (else the action allows it);
- the other preconditions do not already rule it out *in the data* (the inequalities a domain's
  author leaves out, so leaving them out keeps the learned domain as its author wrote it):
  - a positive precondition over each in places no object ever filled both of (``(truck ?t)``
    and ``(driver ?d)`` in an untyped domain, ``(at ?p ?l)`` and ``(at ?l2 ?x)``);
  - a positive precondition over both in two places no atom ever filled with one object (an
    irreflexive ``(link ?from ?to)``, ``(next ?x ?y)``);
  - a positive and a negative precondition that become one atom when the two are equal
    (``(at ?a) (not (at ?b))``);
  - the positive preconditions over either, with the two made one, match no sampled state
    (:meth:`~cdi_plan.learn.evidence.Evidence.satisfiable`), while as they are they match some:
    barman's ``(holding ?h1 ?x) (handempty ?h2)`` (a hand never holds something and is empty),
    sokoban's ``(move-dir ?l1 ?l2 ?d) (move-dir ?l2 ?l3 ?d)`` (no step in one direction
    returns).

Safe in SAM's sense: the operator stays applicable wherever the data showed it applied.

**Implied atoms** (:func:`implied_atoms`): a unary precondition that the others imply in every
sampled state is left out, as a domain's author often leaves it out. Safe learning keeps every
atom true in all the operator's pre-states, and some are only consequences of others:
goldminer's robot stands on a clear cell (``(robot-at ?x)`` gives ``(clear ?x)``), a car is at
the curb when it is at a curb place (``(at-curb-num ?c ?p)`` gives ``(at-curb ?c)``). The rule,
for a unary ``(p ?x)`` whose predicate some transition changes: the other changing
preconditions over ``?x`` imply it in every sampled state, at 10 or more matches
(:meth:`~cdi_plan.learn.evidence.Evidence.implies`). Never-changing atoms do not imply: a
static relation such as ``(next ?x ?y)`` over a small map can coincide with where the robot
happened to be. Atoms are looked at in sorted order, and
one left out implies nothing, so of two that imply each other one stays.

Never-changing unary atoms (types written as predicates) always stay: authors write them
redundantly or not, with no rule between (logistics' ``fly-airplane`` takes ``(airport ?from)``
without ``(location ?from)``, its ``load-airplane`` ``(location ?loc)`` without
``(airport ?loc)``, both implied there). Some authors also keep implied changing atoms (barman's
``(empty ?s)`` beside ``(clean ?s)``): this rule then leaves out what they wrote, measured in
docs/benchmarks.md. Unlike the inequalities it is not safe in SAM's sense: it trusts an
invariant seen in every sampled state.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence

from cdi_plan.domain import substitute
from cdi_plan.learn.evidence import Evidence
from cdi_plan.learn.vocabulary import Vocabulary
from cdi_plan.model import Atom

__all__ = ["distinct_pairs", "implied_atoms"]


def distinct_pairs(
    variables: Sequence[str],
    objects: Sequence[Iterable[str]],
    equal_positions: Iterable[tuple[int, int]],
    vocabulary: Vocabulary,
    precondition: Iterable[Atom],
    negative: Iterable[Atom],
    satisfiable: Callable[[list[Atom]], bool],
) -> frozenset[tuple[str, str]]:
    """Return the pairs of ``variables`` (each sorted) the operator must keep distinct.

    :param variables: the operator's parameters, in order.
    :param objects: the objects each parameter was bound to.
    :param equal_positions: the parameter positions ``(i, j)`` some observation bound to one
        object.
    :param vocabulary: the object types and the places of the objects of every atom seen.
    :param precondition: the positive preconditions, over ``variables``.
    :param negative: the negative preconditions, over ``variables``.
    :param satisfiable: whether some sampled state matches a conjunction of lifted atoms.
    """
    seen = set(equal_positions)
    types = [frozenset(vocabulary.type_of(o) for o in objs) for objs in objects]
    pre, neg = frozenset(precondition), frozenset(negative)
    out: set[tuple[str, str]] = set()
    for i, a in enumerate(variables):
        for j in range(i + 1, len(variables)):
            b = variables[j]
            if (i, j) in seen or not types[i] & types[j] or a == b:
                continue
            if _ruled_out(a, b, pre, neg, vocabulary) or _never_together(a, b, pre, satisfiable):
                continue
            out.add((min(a, b), max(a, b)))
    return frozenset(out)


def _ruled_out(
    a: str, b: str, pre: frozenset[Atom], neg: frozenset[Atom], vocabulary: Vocabulary
) -> bool:
    """Return whether the preconditions, with the atoms seen, already keep ``a`` and ``b`` apart."""
    places_a = [(x.name, k) for x in pre for k, t in enumerate(x.args) if t == a]
    places_b = [(x.name, k) for x in pre for k, t in enumerate(x.args) if t == b]
    for name_a, k in places_a:
        filled = vocabulary.objects_at(name_a, k)
        if any(not filled & vocabulary.objects_at(name_b, q) for name_b, q in places_b):
            return True
    for atom in pre:
        if a in atom.args and b in atom.args:
            one = vocabulary.reflexive.get(atom.name, set())
            ks = [k for k, t in enumerate(atom.args) if t == a]
            qs = [q for q, t in enumerate(atom.args) if t == b]
            if any((min(k, q), max(k, q)) not in one for k in ks for q in qs):
                return True
    if not neg:
        return False
    same = {b: a}
    merged = {substitute(x, same) for x in pre}
    return any(substitute(x, same) in merged for x in neg)


def _never_together(
    a: str, b: str, pre: frozenset[Atom], satisfiable: Callable[[list[Atom]], bool]
) -> bool:
    """Return whether ``pre``'s atoms over ``a`` or ``b`` match sampled states only apart."""
    near = sorted(x for x in pre if a in x.args or b in x.args)
    if not near:
        return False
    same = {b: a}
    merged = sorted({substitute(x, same) for x in near})
    return not satisfiable(merged) and satisfiable(near)


def implied_atoms(
    precondition: Iterable[Atom], changes: Callable[[str], bool], evidence: Evidence
) -> frozenset[Atom]:
    """Return the unary atoms of ``precondition`` the others imply (see the module docstring).

    :param changes: whether some transition changes a predicate.
    """
    kept = set(precondition)
    out: set[Atom] = set()
    for atom in sorted(kept):
        if len(atom.args) != 1 or not atom.args[0].startswith("?") or not changes(atom.name):
            continue
        x = atom.args[0]
        others = sorted(a for a in kept - {atom} if x in a.args and changes(a.name))
        if others and evidence.implies(others, atom):
            kept.discard(atom)
            out.add(atom)
    return frozenset(out)
