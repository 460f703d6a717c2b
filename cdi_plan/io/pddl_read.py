"""Read PDDL domain and problem files: the one reader of cdi, checked the one way.

Two results, one path (text patched and parsed by :mod:`cdi_plan.io.pddl_parse`, checked by
:mod:`cdi_plan.io.pddl_check`):

- ``pddl`` package objects (:func:`read_pddl_domain`, :func:`read_pddl_problem`), for what reads
  PDDL as it is written: the evaluator, the solving check, ``cdi-walk``'s check before
  unified-planning simulates the files;
- cdi's values (:func:`read_domain`, :func:`read_problem`), for planning and learning; the
  constructs the model cannot represent are refused by name
  (:class:`~cdi_plan.io.pddl_convert.UnsupportedFeature`).

Files are UTF-8 (a byte-order mark is skipped). Every failure is an
:class:`~cdi_plan.exceptions.InputError` naming the file, and the line and column where known.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import replace
from typing import TYPE_CHECKING, Any, TypeVar

from cdi_plan.domain import OBJECT, Domain, Signature
from cdi_plan.exceptions import InputError
from cdi_plan.io.files import read_utf8
from cdi_plan.io.pddl_check import check_pddl_domain, check_pddl_problem, check_problem
from cdi_plan.io.pddl_names import ROOT_TYPE
from cdi_plan.io.pddl_parse import parse_domain_syntax, parse_problem_syntax
from cdi_plan.io.pddl_patches import OBJECT_ALIAS
from cdi_plan.problem import Problem

if TYPE_CHECKING:
    import pddl.core

__all__ = [
    "declared_types",
    "parse_domain_text",
    "parse_pddl_domain",
    "parse_pddl_problem",
    "parse_problem_text",
    "read_domain",
    "read_pddl_domain",
    "read_pddl_problem",
    "read_problem",
    "read_text",
]

T = TypeVar("T")


def read_text(path: str | os.PathLike[str]) -> str:
    """Return the text of a UTF-8 file (a byte-order mark is skipped).

    :raises InputError: the file cannot be read or is not UTF-8 text (with the line and column
        of the first byte that is not: :func:`cdi_plan.io.files.read_utf8`).
    """
    return read_utf8(path)


# ---- pddl package objects


def parse_pddl_domain(text: str, path: str = "<string>") -> pddl.core.Domain:
    """Parse and check PDDL domain text into a ``pddl`` domain.

    :raises InputError: it does not parse, or is inconsistent (an undeclared predicate or
        function, a wrong arity, an unbound variable, an action defined twice).
    """
    domain, _ = parse_domain_syntax(text, path)
    check_pddl_domain(domain, text, path)
    return domain


def read_pddl_domain(path: str | os.PathLike[str]) -> pddl.core.Domain:
    """Read a PDDL domain file into a checked ``pddl`` domain (see :func:`parse_pddl_domain`)."""
    return parse_pddl_domain(read_text(path), str(path))


def parse_pddl_problem(
    text: str, domain: pddl.core.Domain, path: str = "<string>"
) -> pddl.core.Problem:
    """Parse PDDL problem text into a ``pddl`` problem checked against ``domain``.

    :raises InputError: it does not parse, or does not fit the domain (unknown type, predicate,
        function or object, wrong arity or type).
    """
    problem, _ = parse_problem_syntax(text, path)
    check_pddl_problem(problem, domain, text, path)
    return problem


def read_pddl_problem(path: str | os.PathLike[str], domain: pddl.core.Domain) -> pddl.core.Problem:
    """Read a PDDL problem file checked against ``domain`` (see :func:`parse_pddl_problem`)."""
    return parse_pddl_problem(read_text(path), domain, str(path))


def declared_types(domain: pddl.core.Domain) -> dict[str, str | None]:
    """Return the type hierarchy of a ``pddl`` domain, lower case: type to parent (``None``: root).

    The alias that stands for ``object`` while parsing is left out.
    """
    out: dict[str, str | None] = {}
    for t, parent in domain.types.items():
        name = str(t).lower()
        up = str(parent).lower() if parent else None
        if name not in (OBJECT_ALIAS, OBJECT):
            out[name] = None if up in (OBJECT_ALIAS, OBJECT) else up
    return out


# ---- cdi's values


def parse_domain_text(text: str, path: str = "<string>") -> Domain:
    """Parse PDDL domain text into a :class:`Domain`.

    :raises InputError: it does not parse, is inconsistent (see :func:`parse_pddl_domain`), or
        uses a construct the model cannot represent.
    """
    from cdi_plan.io.pddl_convert import convert_domain

    parsed, aliased = parse_domain_syntax(text, path)
    check_pddl_domain(parsed, text, path)
    domain = _convert(convert_domain, parsed, path)
    return _canonical_types(domain, aliased)


def read_domain(path: str | os.PathLike[str]) -> Domain:
    """Read a PDDL domain file into a :class:`Domain` (see :func:`parse_domain_text`)."""
    return parse_domain_text(read_text(path), str(path))


def parse_problem_text(text: str, domain: Domain | None = None, path: str = "<string>") -> Problem:
    """Parse PDDL problem text into a :class:`Problem`, checked against ``domain`` when given.

    :raises InputError: it does not parse, uses a construct the model cannot represent, or does
        not fit the domain (unknown type, predicate, function or object, wrong arity or type).
    """
    from cdi_plan.io.pddl_convert import convert_problem

    parsed, aliased = parse_problem_syntax(text, path)
    problem = _convert(convert_problem, parsed, path)
    roots = {OBJECT_ALIAS} if aliased else set()
    if domain is not None and ROOT_TYPE not in dict(domain.types):
        roots.add(ROOT_TYPE)  # the domain read its printed root type as 'object'
    if any(t in roots for _, t in problem.objects):
        objects = [(o, OBJECT if t in roots else t) for o, t in problem.objects]
        problem = Problem.build(
            problem.name, problem.domain_name, objects, problem.init, problem.goal, problem.metric
        )
    if domain is not None:
        check_problem(problem, domain, text, path)
    return problem


def read_problem(path: str | os.PathLike[str], domain: Domain | None = None) -> Problem:
    """Read a PDDL problem file, checked against ``domain`` when given."""
    return parse_problem_text(read_text(path), domain, str(path))


def _convert(fn: Callable[[Any], T], parsed: Any, path: str) -> T:
    from cdi_plan.io.pddl_convert import UnsupportedFeature

    try:
        return fn(parsed)
    except UnsupportedFeature as e:
        raise InputError(f"unsupported PDDL feature: {e}", path) from None


def _retype_domain(domain: Domain, alias: str) -> Domain:
    """Return ``domain`` with the type ``alias`` read as ``object`` (and no longer declared)."""

    def root(t: str) -> str:
        return OBJECT if t == alias else t

    types = tuple((t, root(p)) for t, p in domain.types if t != alias)
    sigs = [
        tuple(Signature(s.name, tuple(map(root, s.types))) for s in group)
        for group in (domain.predicates, domain.functions)
    ]
    ops = tuple(
        replace(op, parameters=tuple((v, root(t)) for v, t in op.parameters))
        for op in domain.operators
    )
    constants = tuple((c, root(t)) for c, t in domain.constants)
    return Domain(domain.name, types, sigs[0], sigs[1], constants, ops)


def _printed_root(domain: Domain) -> bool:
    """Return whether ``domain`` has the root type :mod:`cdi_plan.io.pddl_write` declares.

    In typed domains the printer writes ``object`` as a declared ``entity`` type, the parent of
    every other type; read back, it is ``object`` again when ``object`` itself is used nowhere.
    """
    parents = dict(domain.types)
    if parents.get(ROOT_TYPE) != OBJECT:
        return False
    for t in parents:
        seen = {t}
        while t != ROOT_TYPE:
            t = parents.get(t, OBJECT)
            if t == OBJECT or t in seen:
                return False
            seen.add(t)
    used = {t for _, t in domain.constants}
    used.update(t for s in (*domain.predicates, *domain.functions) for t in s.types)
    used.update(t for op in domain.operators for _, t in op.parameters)
    return OBJECT not in used


def _canonical_types(domain: Domain, aliased: bool) -> Domain:
    if aliased:
        domain = _retype_domain(domain, OBJECT_ALIAS)
    if _printed_root(domain):
        domain = _retype_domain(domain, ROOT_TYPE)
    return domain
