"""Readable, stable names for learned operators and their parameters."""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence

from cdi_plan.domain import OBJECT
from cdi_plan.learn.lifting import NUMERIC_MARK, CanonicalEffect

__all__ = ["effect_name", "effect_names", "readable_variables"]


def readable_variables(types: Sequence[str]) -> dict[str, str]:
    """Map internal variables ``?0, ?1, ...`` to names derived from their types.

    A type used once gives ``?block``; used several times ``?block1, ?block2``; the root type
    gives ``?o``.
    """
    stems = ["o" if t == OBJECT else t for t in types]
    counts = Counter(stems)
    seen: dict[str, int] = {}
    out: dict[str, str] = {}
    for i, stem in enumerate(stems):
        if counts[stem] == 1:
            out[f"?{i}"] = f"?{stem}"
        else:
            seen[stem] = seen.get(stem, 0) + 1
            out[f"?{i}"] = f"?{stem}{seen[stem]}"
    return out


def effect_name(effect: CanonicalEffect) -> str:
    """Name an operator after its effect: added predicates, then ``not-`` deleted ones.

    ``add (holding ?b), del (clear ?b) (ontable ?b)`` gives ``holding-not-clear-ontable``;
    numeric changes come last: ``at-not-at-decrease-fuel``.
    """
    _, add, delete = effect
    numeric = sorted({_numeric_word(a.name) for a in add if a.name.startswith(NUMERIC_MARK)})
    adds = sorted({a.name for a in add if not a.name.startswith(NUMERIC_MARK)})
    dels = sorted({a.name for a in delete})
    parts = [*adds, *(["not", *dels] if dels else []), *numeric]
    return "-".join(parts) or "noop"


def _numeric_word(name: str) -> str:
    verb = {"+": "increase", "-": "decrease", "=": "assign"}[name[1]]
    return f"{verb}-{name[2:]}"


def effect_names(effects: Sequence[CanonicalEffect]) -> list[str]:
    """Name each effect; effects that share a name get suffixes ``-2``, ``-3`` in order."""
    names = [effect_name(e) for e in effects]
    total = Counter(names)
    counts: dict[str, int] = {}
    out = []
    for name in names:
        counts[name] = counts.get(name, 0) + 1
        out.append(name if total[name] == 1 else f"{name}-{counts[name]}")
    return out
