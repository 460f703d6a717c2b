"""Imagined repairs of a failed operator: "it would have worked if this literal were different".

A grounding ``o_f`` of a known operator failed in the state ``s_f`` although its known
preconditions held there. Its real precondition must therefore include some literal that is
false in ``s_f``: the exact constraint is ``o_f``'s preconditions plus ``(not s_f)``, whose
disjunctive normal form has one disjunct per literal of ``s_f`` negated. Each disjunct is a
*hypothesis*: ``o_f`` with one more ground precondition, e.g. ``reach_drop`` with
``(not (locked door))``. An imaginary domain offers the hypotheses a planner can reach (some
operator achieves the literal), so that the imagined plan puts the discovered trick (an
operator that unlocks the door) before the failed operator; once a transition achieves the
failed grounding's effects, the hypotheses whose literal held in that transition's pre-state are
*confirmed* and the rest are dropped.

Pure functions over :class:`~cdi_plan.domain.Operator` values; no I/O.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass, replace

from cdi_plan.domain import OBJECT, Domain, Operator, ground
from cdi_plan.model import Atom

__all__ = [
    "Hypothesis",
    "candidate_literals",
    "ground_atoms",
    "hypothesis_operator",
    "literal_holds",
    "literal_name",
]

Literal = tuple[Atom, bool]
"""A ground literal: the atom and whether it must be true."""


@dataclass(frozen=True, slots=True)
class Hypothesis:
    """A failed grounding repaired by one literal.

    :ivar action: the grounding that failed, e.g. ``reach_drop(gripper,can,pick_bin,drop_bin)``.
    :ivar literal: the literal that must hold too: ``(atom, True)`` for ``atom``,
        ``(atom, False)`` for ``(not atom)``.
    :ivar confirmed: a transition achieved the grounding's effects with the literal holding.
    """

    action: Atom
    literal: Literal
    confirmed: bool = False


def literal_holds(literal: Literal, facts: frozenset[Atom]) -> bool:
    """Return whether a ground literal holds in a set of true facts."""
    atom, positive = literal
    return (atom in facts) == positive


def literal_name(literal: Literal) -> str:
    """Return a name fragment for a literal: ``not-locked-door``, ``light_on``."""
    atom, positive = literal
    text = "-".join((atom.name, *atom.args))
    return text if positive else f"not-{text}"


def _is_a(typ: str, target: str, parents: Mapping[str, str]) -> bool:
    seen = set()
    while typ not in seen:
        if typ == target or target == OBJECT:
            return True
        seen.add(typ)
        typ = parents.get(typ, OBJECT)
    return False


def ground_atoms(domain: Domain, object_types: Mapping[str, str]) -> Iterator[Atom]:
    """Yield every ground atom of the domain's predicates over typed objects."""
    parents = dict(domain.types)
    objects = sorted({**dict(domain.constants), **dict(object_types)}.items())
    for sig in domain.predicates:
        choices = [[o for o, t in objects if _is_a(t, want, parents)] for want in sig.types]
        yield from (Atom(sig.name, args) for args in _product(choices))


def _product(choices: list[list[str]]) -> Iterator[tuple[str, ...]]:
    if not choices:
        yield ()
        return
    for head in choices[0]:
        for rest in _product(choices[1:]):
            yield (head, *rest)


def candidate_literals(
    op: Operator,
    action: Atom,
    failure: frozenset[Atom],
    vocabulary: Iterable[Atom],
    achievable: Iterable[tuple[str, bool]],
) -> list[Literal]:
    """Return the literals that could repair ``action`` (a grounding of ``op``) in ``failure``.

    A candidate is false in ``failure``, mentions no atom of the grounding's own preconditions
    or effects (those are the operator's business already), and is *achievable*: some operator
    adds (``(name, True)``) or deletes (``(name, False)``) an atom of its predicate.
    """
    b = op.binding(action.args)
    own = {ground(a, b) for a in op.precondition | op.negative_precondition | op.add | op.delete}
    reach = set(achievable)
    out: list[Literal] = []
    for atom in sorted(set(vocabulary)):
        if atom in own:
            continue
        literal = (atom, atom not in failure)
        if (atom.name, literal[1]) in reach:
            out.append(literal)
    return out


def hypothesis_operator(
    op: Operator, action: Atom, literal: Literal, *, name: str, extra_cost: int = 1
) -> Operator:
    """Return ``op`` restricted to the grounding ``action`` and one more ground precondition.

    The result has no parameters: every object of the grounding and of the literal is a domain
    constant (callers declare them, as :func:`~cdi_plan.learn.constrain` does). Its cost is
    ``op``'s plus ``extra_cost``: an untested hypothesis is dearer than a known way.
    """
    b = op.binding(action.args)
    atom, positive = literal
    pre = frozenset(ground(a, b) for a in op.precondition)
    neg = frozenset(ground(a, b) for a in op.negative_precondition)
    pre, neg = (pre | {atom}, neg) if positive else (pre, neg | {atom})
    cost = (1 if op.cost is None else op.cost) + extra_cost
    return replace(
        op,
        name=name,
        parameters=(),
        precondition=pre,
        negative_precondition=neg,
        add=frozenset(ground(a, b) for a in op.add),
        delete=frozenset(ground(a, b) for a in op.delete),
        cost=cost,
        excluded=frozenset(),
        numeric_precondition=tuple(c.substitute(b) for c in op.numeric_precondition),
        numeric_effect=tuple(e.substitute(b) for e in op.numeric_effect),
    )
