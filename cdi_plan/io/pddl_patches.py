"""The one set of text patches that lets the ``pddl`` package (0.5) read PDDL it should accept.

``pddl`` 0.5 rejects or crashes on valid PDDL that other planners (unified-planning, ENHSP) read
and that cdi or N-SAM write. Every reader of cdi parses through :mod:`cdi_plan.io.pddl_parse`,
which applies :func:`patch_domain` or :func:`patch_problem` first:

- an ``:action`` without ``:precondition`` (``pddl`` raises ``TypeError``), or with
  ``:precondition ()`` (read as a disjunction), gets ``:precondition (and)``;
- a negative number ``-6`` (absent from its grammar; N-SAM writes them) becomes ``(- 6)``;
- a term typed ``- object``, the root type (cdi prints it in typed domains; ``pddl`` refuses it
  in a typed list), is written with the declared alias :data:`OBJECT_ALIAS`, which
  :mod:`cdi_plan.io.pddl_read` maps back to ``object``;
- the requirements a domain uses without declaring them (``:typing`` for ``(:types ...)``,
  ``:numeric-fluents`` for ``(:functions ...)``, ``:action-costs`` for ``total-cost``) are
  declared, as unified-planning's own test domains need.

Comments are blanked first (same length, so positions stay right) so that no patch acts on them.
The patches only add or rewrite text after the position where they apply: lines keep their
numbers, and a column is off only on the line of a patch, after it.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

__all__ = ["OBJECT_ALIAS", "Patched", "blank_comments", "patch_domain", "patch_problem"]

OBJECT_ALIAS = "object--cdi"
"""The declared type that stands for the root type ``object`` while ``pddl`` parses."""

_COMMENT = re.compile(r";[^\n]*")
_ACTION = re.compile(r"\(\s*:action\b", re.IGNORECASE)
_PRECONDITION = re.compile(r":precondition\b", re.IGNORECASE)
_EFFECT = re.compile(r":effect\b", re.IGNORECASE)
_EMPTY_PRECONDITION = re.compile(r":precondition\s*\(\s*\)", re.IGNORECASE)
_NEGATIVE_NUMBER = re.compile(r"(?<=[\s(])-(\d+(?:\.\d+)?)(?=[\s)])")
_OBJECT_TAG = re.compile(r"(?<=\s)-(\s+)object\b", re.IGNORECASE)
_TYPES = re.compile(r"\(\s*:types\b", re.IGNORECASE)
_REQUIREMENTS = re.compile(r"\(\s*:requirements\b([^()]*)\)", re.IGNORECASE)
_DOMAIN_NAME = re.compile(r"\(\s*domain\s+[^\s()]+\s*\)", re.IGNORECASE)
_IMPLIED = (
    (re.compile(r"\(\s*:types\b", re.IGNORECASE), ":typing"),
    (re.compile(r"\(\s*:functions\b", re.IGNORECASE), ":numeric-fluents"),
    (re.compile(r"\btotal-cost\b", re.IGNORECASE), ":action-costs"),
)


@dataclass(frozen=True, slots=True)
class Patched:
    """Patched PDDL text.

    :ivar text: what ``pddl`` parses.
    :ivar aliased: whether ``- object`` was written as :data:`OBJECT_ALIAS`.
    """

    text: str
    aliased: bool


def blank_comments(text: str) -> str:
    """Return ``text`` with every ``; comment`` replaced by as many spaces."""
    return _COMMENT.sub(lambda m: " " * len(m.group(0)), text)


def patch_domain(text: str) -> Patched:
    """Return domain ``text`` patched for ``pddl`` (see the module documentation)."""
    text = _NEGATIVE_NUMBER.sub(r"(- \1)", _with_preconditions(blank_comments(text)))
    aliased = _alias_object_type(text, domain=True)
    return Patched(_implied_requirements(aliased or text), aliased is not None)


def patch_problem(text: str) -> Patched:
    """Return problem ``text`` patched for ``pddl`` (see the module documentation)."""
    text = _NEGATIVE_NUMBER.sub(r"(- \1)", blank_comments(text))
    aliased = _alias_object_type(text, domain=False)
    return Patched(aliased if aliased is not None else text, aliased is not None)


def _with_preconditions(text: str) -> str:
    """Give every ``:action`` without a precondition (or with ``()``) ``:precondition (and)``."""
    text = _EMPTY_PRECONDITION.sub(":precondition (and)", text)
    starts = [m.start() for m in _ACTION.finditer(text)]
    if not starts:
        return text
    out = [text[: starts[0]]]
    for begin, end in zip(starts, [*starts[1:], len(text)], strict=True):
        block = text[begin:end]
        if not _PRECONDITION.search(block):
            block = _EFFECT.sub(":precondition (and) :effect", block, count=1)
        out.append(block)
    return "".join(out)


def _implied_requirements(text: str) -> str:
    """Declare ``:typing``, ``:numeric-fluents`` and ``:action-costs`` where they are used."""
    found = _REQUIREMENTS.search(text)
    have = found.group(1).lower().split() if found else []
    missing = [req for pattern, req in _IMPLIED if pattern.search(text) and req not in have]
    if not missing:
        return text
    if found:
        return text[: found.end(1)] + " " + " ".join(missing) + text[found.end(1) :]
    name = _DOMAIN_NAME.search(text)
    if name is None:
        return text
    clause = " (:requirements " + " ".join(missing) + ")"
    return text[: name.end()] + clause + text[name.end() :]


def _alias_object_type(text: str, domain: bool) -> str | None:
    """Return ``text`` with ``- object`` written as the declared alias type, or ``None``.

    In a domain, ``- object`` stays as it is inside ``(:types ...)``, where ``pddl`` reads it,
    and the alias is declared there (in a ``(:types ...)`` added after the requirements if the
    domain has none).
    """
    if not _OBJECT_TAG.search(text):
        return None

    def alias(part: str) -> str:
        return _OBJECT_TAG.sub(lambda m: f"-{m.group(1)}{OBJECT_ALIAS}", part)

    if not domain:
        return alias(text)
    m = _TYPES.search(text)
    if m is None:
        anchor = _REQUIREMENTS.search(text) or _DOMAIN_NAME.search(text)
        if anchor is None:
            return None
        at = anchor.end()
        return text[:at] + f" (:types {OBJECT_ALIAS})" + alias(text[at:])
    end = _closing(text, m.start())
    types = text[m.start() : m.end()] + f" {OBJECT_ALIAS}" + text[m.end() : end]
    return alias(text[: m.start()]) + types + alias(text[end:])


def _closing(text: str, start: int) -> int:
    """Return the index just after the parenthesis closing the one at ``start``."""
    depth = 0
    for i in range(start, len(text)):
        if text[i] == "(":
            depth += 1
        elif text[i] == ")":
            depth -= 1
            if depth == 0:
                return i + 1
    return len(text)
