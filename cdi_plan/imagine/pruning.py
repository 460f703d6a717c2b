"""Operator dominance and pruning, so a learned domain does not bloat as learning goes on.

Operator ``a`` *dominates* ``b`` when, under some renaming of ``a``'s parameters onto ``b``'s
(types kept): their effects are equal, ``a``'s preconditions (positive and negative) are a
subset of ``b``'s, every grounding ``a`` excludes ``b`` excludes too, every pair of parameters
``a`` keeps distinct ``b`` keeps distinct too, and ``a`` costs no more.
Then ``a`` is applicable wherever ``b`` is, with the same successor, at no higher cost, so ``b``
can be dropped without losing any plan or making an optimal plan dearer. Operators without a
cost count as cost 1. Numeric conditions and effects take part the same way: the renaming must
map ``a``'s numeric effects exactly onto ``b``'s and its numeric conditions into ``b``'s.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Sequence
from fractions import Fraction
from typing import Any

from cdi_plan.domain import Domain, Operator
from cdi_plan.model import Atom

__all__ = [
    "dominates",
    "effect_matches",
    "equivalent",
    "prune",
    "prune_domain",
    "shape",
    "subsumes",
]


def _cost(op: Operator) -> Fraction:
    return Fraction(1 if op.cost is None else op.cost)


def _numeric(op: Operator, field: str) -> tuple[Any, ...]:
    return tuple(getattr(op, field, ()))


def shape(op: Operator) -> tuple[object, ...]:
    """Return a renaming-invariant summary of ``op``'s effects: equal effects give equal shapes."""
    return (
        tuple(sorted(t for _, t in op.parameters)),
        tuple(sorted((a.name, a.arity) for a in op.add)),
        tuple(sorted((a.name, a.arity) for a in op.delete)),
        len(_numeric(op, "numeric_effect")),
    )


def _numeric_covers(a: Operator, b: Operator, mapping: dict[str, str]) -> bool:
    effects = _numeric(a, "numeric_effect")
    conditions = _numeric(a, "numeric_precondition")
    if not (effects or conditions or _numeric(b, "numeric_effect")):
        return True
    if {e.substitute(mapping) for e in effects} != set(_numeric(b, "numeric_effect")):
        return False
    return {c.substitute(mapping) for c in conditions} <= set(_numeric(b, "numeric_precondition"))


def _rename(atom: Atom, mapping: dict[str, str]) -> Atom:
    return Atom(atom.name, tuple(mapping.get(t, t) for t in atom.args))


def _consistent(
    atoms: Iterable[Atom], target: frozenset[Atom], mapping: dict[str, str], variables: set[str]
) -> bool:
    """Return whether every atom whose variables are all mapped lands in ``target``."""
    for atom in atoms:
        if all(t in mapping or t not in variables for t in atom.args):
            if _rename(atom, mapping) not in target:
                return False
    return True


def effect_matches(a: Operator, b: Operator) -> Iterator[dict[str, str]]:
    """Yield each renaming of ``a``'s parameters onto ``b``'s that maps effects onto effects.

    A renaming is a type-preserving bijection; it must map ``a``'s add and delete lists exactly
    onto ``b``'s.
    """
    if (
        len(a.parameters) != len(b.parameters)
        or len(a.add) != len(b.add)
        or len(a.delete) != len(b.delete)
        or shape(a) != shape(b)
    ):
        return
    variables = set(a.variables)
    order = sorted(a.parameters, key=lambda p: -sum(p[0] in x.args for x in a.add | a.delete))
    targets = [[v for v, t in b.parameters if t == typ] for _, typ in order]
    mapping: dict[str, str] = {}
    used: set[str] = set()

    def extend(i: int) -> Iterator[dict[str, str]]:
        if i == len(order):
            yield dict(mapping)
            return
        var = order[i][0]
        for candidate in targets[i]:
            if candidate in used:
                continue
            mapping[var] = candidate
            used.add(candidate)
            if _consistent(a.add, b.add, mapping, variables) and _consistent(
                a.delete, b.delete, mapping, variables
            ):
                yield from extend(i + 1)
            used.discard(candidate)
            del mapping[var]

    yield from extend(0)


def _covers(a: Operator, b: Operator, mapping: dict[str, str]) -> bool:
    if not _numeric_covers(a, b, mapping):
        return False
    if not {_rename(x, mapping) for x in a.precondition} <= b.precondition:
        return False
    if not {_rename(x, mapping) for x in a.negative_precondition} <= b.negative_precondition:
        return False
    for x, y in a.distinct:
        u, v = mapping.get(x, x), mapping.get(y, y)
        if (min(u, v), max(u, v)) not in b.distinct:
            return False
    if not a.excluded:
        return True
    position = {v: i for i, v in enumerate(b.variables)}
    for grounding in a.excluded:
        aligned = [""] * len(grounding)
        for var, obj in zip(a.variables, grounding, strict=True):
            aligned[position[mapping[var]]] = obj
        if tuple(aligned) not in b.excluded:
            return False
    return True


def subsumes(a: Operator, b: Operator) -> bool:
    """Return whether ``a`` has ``b``'s effects (up to renaming) under weaker preconditions."""
    return any(_covers(a, b, m) for m in effect_matches(a, b))


def dominates(a: Operator, b: Operator) -> bool:
    """Return whether ``a`` dominates ``b`` (see the module documentation)."""
    return _cost(a) <= _cost(b) and subsumes(a, b)


def equivalent(a: Operator, b: Operator) -> bool:
    """Return whether ``a`` and ``b`` are the same operator up to renaming, name and cost."""
    return any(_covers(a, b, m) and _covers(b, a, _inverse(m)) for m in effect_matches(a, b))


def _inverse(mapping: dict[str, str]) -> dict[str, str]:
    return {v: k for k, v in mapping.items()}


def prune(operators: Sequence[Operator], keep_first: int = 0) -> tuple[Operator, ...]:
    """Return ``operators`` without the dominated ones, in their original order.

    Of operators that dominate each other (equivalent at equal cost) the first is kept; the
    first ``keep_first`` operators (e.g. the known ones) are preferred over later ones in such
    ties, and are otherwise pruned like any other.
    """
    buckets: dict[tuple[object, ...], list[int]] = {}
    for i, op in enumerate(operators):
        buckets.setdefault(shape(op), []).append(i)
    dropped: set[int] = set()
    for members in buckets.values():
        if len(members) < 2:
            continue
        ranked = sorted(members, key=lambda i: (_cost(operators[i]), i >= keep_first, i))
        for pos, i in enumerate(ranked):
            if i in dropped:
                continue
            for j in ranked[pos + 1 :]:
                if j in dropped:
                    continue
                if dominates(operators[i], operators[j]):
                    dropped.add(j)
                elif _cost(operators[i]) == _cost(operators[j]) and dominates(
                    operators[j], operators[i]
                ):
                    dropped.add(i)  # j is as cheap and needs less; what i dominates, j does
                    break
    return tuple(op for i, op in enumerate(operators) if i not in dropped)


def prune_domain(domain: Domain) -> Domain:
    """Return ``domain`` without its dominated operators."""
    return domain.with_operators(prune(domain.operators))
