"""Valid PDDL identifiers for arbitrary names: the :class:`NameMap` every printer shares.

PDDL names are case-insensitive identifiers (``[a-z][-_a-z0-9]*`` once lower-cased) that must
not be keywords; our names (object and predicate names from a robot's perception, learned
operator names) need not be. A :class:`NameMap` sanitises them injectively and remembers what it
gave, so that a domain and its problems printed with one map refer to the same identifiers.
"""

from __future__ import annotations

import re

from cdi_plan.domain import OBJECT

__all__ = ["ROOT_TYPE", "TOTAL_COST", "NameMap"]

_VALID = re.compile(r"^[a-z][-_a-z0-9]*$")
_RESERVED = frozenset(
    {
        "and",
        "or",
        "not",
        "imply",
        "forall",
        "exists",
        "when",
        "either",
        "define",
        "domain",
        "problem",
        "increase",
        "decrease",
        "assign",
        "scale-up",
        "scale-down",
        "total-cost",
        "number",
        "object",
    }
)
TOTAL_COST = "total-cost"
ROOT_TYPE = "entity"
"""The declared root type of typed domains, parent of every other type."""


class NameMap:
    """An injective map from arbitrary names to valid PDDL identifiers.

    Each kind of name (``type``, ``predicate``, ``object``, ...) maps its names on its own, but
    the identifiers are unique across kinds (variables excepted), since unified-planning refuses
    a type and an object of the same name. A name keeps its identifier once given, so callers
    register the names users see most (objects, predicates, actions) before types.
    """

    def __init__(self) -> None:
        self._maps: dict[str, dict[str, str]] = {}
        self._used: dict[str, set[str]] = {"variable": set(), "": {OBJECT}}
        self.root: str = OBJECT
        """The identifier of the root type: ``object``, or a declared ``entity`` in a typed
        domain (the ``pddl`` parser rejects ``?x - object``, and an untyped variable in a typed
        list would take the next variable's type)."""

    def __call__(self, kind: str, name: str) -> str:
        """Return the identifier of ``name`` in namespace ``kind``."""
        table = self._maps.setdefault(kind, {})
        if name in table:
            return table[name]
        if kind == "type" and name == OBJECT:
            return self.root
        if kind == "function" and name == TOTAL_COST:
            return TOTAL_COST  # the action-costs fluent keeps its name: problems set it
        used = self._used["variable" if kind == "variable" else ""]
        base = _sanitise(name)
        if base in _RESERVED and kind != "variable":
            base += "_"
        candidate, i = base, 1
        while candidate in used:
            i += 1
            candidate = f"{base}-{i}" if kind != "type" else f"{base}-type{'' if i == 2 else i}"
        table[name] = candidate
        used.add(candidate)
        return candidate

    def declare_root(self) -> str:
        """Make the root type a declared ``entity`` type (once) and return its identifier."""
        if self.root == OBJECT:
            self.root = self("type", ROOT_TYPE)
        return self.root

    def renamed(self) -> dict[str, dict[str, str]]:
        """Return, per namespace, the names that had to change."""
        return {
            kind: {k: v for k, v in table.items() if k != v}
            for kind, table in self._maps.items()
            if any(k != v for k, v in table.items())
        }


def _sanitise(name: str) -> str:
    text = name.lower()
    if _VALID.match(text):
        return text
    text = re.sub(r"[^-_a-z0-9]", "_", text)
    if not text or not text[0].isalpha():
        text = "n" + text
    return text
