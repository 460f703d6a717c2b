"""Make a problem written for the true domain readable with a learned domain (pure text rewriting).

A learned domain uses the true domain's predicate and action names, but may type parameters
``object`` (or a supertype) where the true one uses a subtype, may declare fewer types, and may
declare some objects as constants. Only the problem's ``(:objects ...)`` section changes: each
object gets its nearest type, walking up the true domain's hierarchy, that the learned domain
declares (else ``object``), and objects that are constants of the learned domain are dropped. The
initial state, goal and metric are kept as written (comments are removed).
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Set

from cdi_plan.exceptions import InputError

__all__ = ["nearest_type", "parse_objects", "retype_problem"]

_OBJECTS_RE = re.compile(r"\(\s*:objects\b", re.IGNORECASE)
_COMMENT_RE = re.compile(r";[^\n]*")


def nearest_type(t: str, parents: Mapping[str, str | None], allowed: Set[str]) -> str:
    """Return ``t`` or its closest ancestor in ``allowed``, else ``"object"``.

    :param parents: the true domain's hierarchy, type to parent (``None`` or absent: ``object``).
    :param allowed: the types the learned domain declares (lower case).
    """
    seen = set()
    current: str | None = t.lower()
    while current is not None and current != "object" and current not in seen:
        if current in allowed:
            return current
        seen.add(current)
        parent = parents.get(current)
        current = parent.lower() if parent else None
    return "object"


def parse_objects(section: str, path: str = "<problem>") -> list[tuple[str, str]]:
    """Return ``(name, type)`` pairs of a PDDL typed list ``a b - t c`` (untyped: ``object``).

    :raises InputError: a ``-`` is not followed by a type name.
    """
    tokens = section.split()
    out: list[tuple[str, str]] = []
    pending: list[str] = []
    i = 0
    while i < len(tokens):
        if tokens[i] == "-":
            if i + 1 >= len(tokens):
                raise InputError("':objects' ends with '-' and no type", path)
            out += [(name, tokens[i + 1].lower()) for name in pending]
            pending = []
            i += 2
            continue
        pending.append(tokens[i])
        i += 1
    return out + [(name, "object") for name in pending]


def _objects_span(text: str, path: str) -> tuple[int, int] | None:
    m = _OBJECTS_RE.search(text)
    if m is None:
        return None
    end = text.find(")", m.end())
    if end < 0:
        raise InputError("'(:objects' is not closed", path, text.count("\n", 0, m.start()) + 1)
    return m.end(), end


def retype_problem(
    text: str,
    parents: Mapping[str, str | None],
    learned_types: Set[str],
    learned_constants: Set[str],
    *,
    typed: bool = True,
    path: str = "<problem>",
) -> str:
    """Return the problem ``text`` with its ``:objects`` section rewritten for the learned domain.

    :param parents: the true domain's type hierarchy (type to parent).
    :param learned_types: the types the learned domain declares.
    :param learned_constants: the learned domain's constants (dropped from ``:objects``).
    :param typed: whether the learned domain is typed; if not, objects are written untyped.
    :param path: the problem's file name, for errors.
    """
    text = _COMMENT_RE.sub("", text)
    span = _objects_span(text, path)
    if span is None:
        return text
    start, end = span
    allowed = {t.lower() for t in learned_types}
    constants = {c.lower() for c in learned_constants}
    objects = [
        (n, t) for n, t in parse_objects(text[start:end], path) if n.lower() not in constants
    ]
    if typed:
        body = " ".join(f"{n} - {nearest_type(t, parents, allowed)}" for n, t in objects)
    else:
        body = " ".join(n for n, _ in objects)
    return text[:start] + " " + body + text[end:]
