"""Consistency checks of domains and problems: what the parser accepts but a planner should not.

The ``pddl`` parser accepts undeclared predicates in actions and problems, and ENHSP silently
ignores unknown init atoms; these checks reject them with the file position of the offending name
where it can be found in the text.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Mapping

from cdi_plan.domain import OBJECT, Domain, Signature
from cdi_plan.exceptions import InputError
from cdi_plan.model import Atom, is_variable
from cdi_plan.problem import Problem

__all__ = ["check_domain", "check_problem", "is_subtype"]


def _locate(text: str, token: str, section: str | None = None) -> tuple[int | None, int | None]:
    """Return the 1-based line and column of ``token`` (after ``section`` if found)."""
    if not text:
        return None, None
    start = 0
    if section is not None:
        m = re.search(re.escape(section), text, re.IGNORECASE)
        start = m.start() if m else 0
    pattern = rf"(?<![\w?\-]){re.escape(token)}(?![\w\-])"
    m = re.compile(pattern, re.IGNORECASE).search(text, start)
    if m is None:
        return None, None
    line = text.count("\n", 0, m.start()) + 1
    return line, m.start() - (text.rfind("\n", 0, m.start()) + 1) + 1


def _error(message: str, path: str, text: str, token: str, section: str | None) -> InputError:
    line, col = _locate(text, token, section)
    return InputError(message, path, line, col)


def is_subtype(child: str, parent: str, parents: Mapping[str, str]) -> bool:
    """Return whether ``child`` is ``parent`` or a descendant of it."""
    seen: set[str] = set()
    current = child
    while current not in seen:
        if current == parent or parent == OBJECT:
            return True
        seen.add(current)
        current = parents.get(current, OBJECT)
    return False


class _Vocabulary:
    """The symbols of one domain, with the checks shared by domains and problems."""

    def __init__(self, domain: Domain, text: str, path: str) -> None:
        self.domain = domain
        self.text = text
        self.path = path
        self.parents = dict(domain.types)
        self.types = {OBJECT, *self.parents, *self.parents.values()}
        self.predicates = {s.name: s for s in domain.predicates}
        self.functions = {s.name: s for s in domain.functions}

    def fail(self, message: str, token: str, section: str | None = None) -> InputError:
        return _error(message, self.path, self.text, token, section)

    def check_type(self, typ: str, where: str, section: str | None = None) -> None:
        if typ not in self.types:
            raise self.fail(
                f"{where} uses type {typ!r}, which the domain does not declare", typ, section
            )

    def signature(self, atom: Atom, kind: str, section: str | None) -> Signature:
        table = self.predicates if kind == "predicate" else self.functions
        sig = table.get(atom.name)
        if sig is None:
            raise self.fail(
                f"{atom} uses {kind} {atom.name!r}, which the domain does not declare",
                atom.name,
                section,
            )
        if sig.arity != atom.arity:
            raise self.fail(
                f"{atom} has {atom.arity} argument(s) but {kind} {atom.name!r} takes {sig.arity}",
                atom.name,
                section,
            )
        return sig

    def check_ground(self, atom: Atom, objects: Mapping[str, str], kind: str, section: str) -> None:
        sig = self.signature(atom, kind, section)
        for arg, expected in zip(atom.args, sig.types, strict=True):
            typ = objects.get(arg)
            if typ is None:
                raise self.fail(f"{atom} mentions the unknown object {arg!r}", arg, section)
            if not is_subtype(typ, expected, self.parents):
                raise self.fail(
                    f"{atom}: object {arg!r} is of type {typ!r}, not {expected!r}", arg, section
                )


def check_domain(domain: Domain, text: str = "", path: str = "<string>") -> None:
    """Check that every operator uses declared predicates, types, parameters and constants.

    :raises InputError: naming the first inconsistency.
    """
    voc = _Vocabulary(domain, text, path)
    constants = dict(domain.constants)
    for typ in [*constants.values(), *(t for s in domain.predicates for t in s.types)]:
        voc.check_type(typ, "the domain")
    seen: set[str] = set()
    for op in domain.operators:
        section = f":action {op.name}"
        if op.name in seen:
            raise voc.fail(f"action {op.name!r} is defined twice", op.name, section)
        seen.add(op.name)
        variables = dict(op.parameters)
        for _, typ in op.parameters:
            voc.check_type(typ, f"action {op.name!r}", section)
        for atom in (*op.precondition, *op.negative_precondition, *op.add, *op.delete):
            voc.signature(atom, "predicate", section)
            for term in atom.args:
                if is_variable(term) and term not in variables:
                    raise voc.fail(
                        f"action {op.name!r}: {atom} uses {term}, which is not a parameter",
                        term,
                        section,
                    )
                if not is_variable(term) and term not in constants:
                    raise voc.fail(
                        f"action {op.name!r}: {atom} uses {term!r}, which is not a constant",
                        term,
                        section,
                    )


def _all_objects(problem: Problem, domain: Domain) -> dict[str, str]:
    objects = dict(domain.constants)
    objects.update(problem.objects)
    return objects


def check_problem(problem: Problem, domain: Domain, text: str = "", path: str = "<string>") -> None:
    """Check that ``problem`` fits ``domain``: its name, object types, atoms and goal.

    :raises InputError: naming the first mismatch.
    """
    voc = _Vocabulary(domain, text, path)
    if problem.domain_name.lower() != domain.name.lower():
        raise voc.fail(
            f"the problem is for domain {problem.domain_name!r}, not {domain.name!r}",
            problem.domain_name,
            ":domain",
        )
    for obj, typ in problem.objects:
        voc.check_type(typ, f"object {obj!r}", ":objects")
    objects = _all_objects(problem, domain)
    _check_atoms(voc, problem.init.facts, objects, "predicate", ":init")
    _check_atoms(voc, problem.init.fluents, objects, "function", ":init")
    _check_atoms(voc, problem.goal.atoms(), objects, "predicate", ":goal")
    _check_atoms(voc, (c.fluent for c in problem.goal.numeric), objects, "function", ":goal")


def _check_atoms(
    voc: _Vocabulary, atoms: Iterable[Atom], objects: Mapping[str, str], kind: str, section: str
) -> None:
    for atom in sorted(atoms):
        voc.check_ground(atom, objects, kind, section)
