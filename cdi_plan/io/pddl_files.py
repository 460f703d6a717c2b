"""Read and write PDDL domain and problem files as :class:`Domain` and :class:`Problem` values.

Parsing uses the ``pddl`` package (lark). Its errors are converted here, once, into
:class:`~cdi_plan.exceptions.InputError` carrying file, line and column; ``sys.tracebacklimit``,
which a failed ``pddl`` parse leaves at 0 for the whole process, is restored. A problem is also
checked against its domain (types, predicates, arities, objects), which neither ``pddl`` nor ENHSP
does. Files are written atomically (a temporary file in the same folder, then a rename).
"""

from __future__ import annotations

import itertools
import os
import re
import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import replace
from pathlib import Path
from typing import Any, TypeVar

from cdi_plan.domain import OBJECT, Domain, Signature
from cdi_plan.exceptions import InputError
from cdi_plan.io.files import cache_dir, write_text_atomic
from cdi_plan.io.pddl_check import check_domain, check_problem
from cdi_plan.io.problem_text import problem_to_text
from cdi_plan.pddl_build import ROOT_TYPE, NameMap, domain_to_text
from cdi_plan.problem import Problem

__all__ = [
    "check_domain",
    "check_problem",
    "parse_domain_text",
    "parse_problem_text",
    "read_domain",
    "read_problem",
    "write_atomic",
    "write_domain",
    "write_problem",
]

T = TypeVar("T")
_PARSERS: dict[str, Any] = {}
_ACTION_RE = re.compile(r"\(\s*:action\b", re.IGNORECASE)


def _parser(kind: str) -> Any:
    """Return the cached ``pddl`` parser of ``kind`` (building one compiles the lark grammar).

    A parser is reused after a successful parse only; it is not thread-safe.
    """
    parser = _PARSERS.get(kind)
    if parser is None:
        parser = _PARSERS[kind] = _new_parser(kind)
    return parser


def _grammar_cache(kind: str) -> str | None:
    """Return the file where lark may keep the analysed grammar, or ``None`` for no cache.

    The folder is :func:`~cdi_plan.io.files.cache_dir` (``$CDI_CACHE_DIR``, else
    ``$XDG_CACHE_HOME/cdi`` or ``~/.cache/cdi``; ``CDI_CACHE_DIR=''``: no cache).
    """
    import lark
    import pddl

    root = cache_dir()
    if root is None:
        return None
    return os.path.join(root, f"pddl-{pddl.__version__}-lark-{lark.__version__}-{kind}.grammar")


def _new_parser(kind: str) -> Any:
    """Build a ``pddl`` parser whose lark grammar analysis is cached on disk.

    Compiling the grammar costs about 50 ms per parser, most of a small file's parse time; with
    lark's ``cache`` a fresh process loads it in a few milliseconds. This mirrors
    ``pddl.parser.base.BaseParser.__init__`` (pddl 0.5) and falls back to it on any difference.
    """
    from lark import Lark, Transformer
    from pddl.parser import GRAMMAR_FILE, PARSERS_DIRECTORY
    from pddl.parser.domain import DomainParser
    from pddl.parser.problem import ProblemParser

    cls = DomainParser if kind == "domain" else ProblemParser
    cache = _grammar_cache(kind)
    if cache is None:
        return cls()
    try:
        parser = cls.__new__(cls)
        Transformer.__init__(parser)
        parser._transformer = cls.transformer_cls()
        parser._parser = Lark(
            GRAMMAR_FILE.read_text(),
            parser="lalr",
            import_paths=[PARSERS_DIRECTORY],
            start=cls.start_symbol,
            transformer=parser._transformer,
            cache=cache,
        )
    except Exception:  # a pddl or lark version this was not written for: the plain way
        return cls()
    return parser


@contextmanager
def restored_tracebacklimit() -> Iterator[None]:
    """Undo the pddl package's ``sys.tracebacklimit = 0`` after a failed parse."""
    had = hasattr(sys, "tracebacklimit")
    old = getattr(sys, "tracebacklimit", None)
    try:
        yield
    finally:
        if had:
            sys.tracebacklimit = old
        elif hasattr(sys, "tracebacklimit"):
            del sys.tracebacklimit


@contextmanager
def _dropping_parser_on_error(kind: str) -> Iterator[None]:
    """Forget the cached parser after a failed parse: its transformer keeps partial state."""
    try:
        yield
    except BaseException:
        _PARSERS.pop(kind, None)
        raise


def _add_missing_preconditions(text: str) -> str:
    """Give every ``:action`` lacking ``:precondition`` an empty one (``pddl`` crashes on it)."""
    starts = [m.start() for m in _ACTION_RE.finditer(text)] + [len(text)]
    out = [text[: starts[0]]]
    for begin, end in itertools.pairwise(starts):
        block = text[begin:end]
        if not re.search(r":precondition\b", block, re.IGNORECASE):
            block = re.sub(r":effect\b", ":precondition (and) :effect", block, count=1, flags=re.I)
        out.append(block)
    return "".join(out)


def _parse(kind: str, text: str, path: str) -> Any:
    import lark
    from pddl.exceptions import PDDLError

    try:
        with restored_tracebacklimit(), _dropping_parser_on_error(kind):
            try:
                return _parser(kind)(text)
            except TypeError:
                _PARSERS.pop(kind, None)
                return _parser(kind)(_add_missing_preconditions(text))
    except lark.exceptions.UnexpectedInput as e:
        line = e.line if isinstance(e.line, int) and e.line > 0 else None
        col = e.column if isinstance(e.column, int) and e.column > 0 else None
        raise InputError(_syntax_message(e), path, line, col) from e
    except lark.exceptions.VisitError as e:
        raise InputError(f"invalid {kind}: {e.orig_exc}", path) from e
    except (PDDLError, TypeError, ValueError, AttributeError) as e:
        raise InputError(f"invalid {kind}: {e}", path) from e


def _syntax_message(e: Exception) -> str:
    """Return a one-line description of a lark syntax error."""
    import lark

    if isinstance(e, lark.exceptions.UnexpectedCharacters):
        return f"unexpected character {e.char!r}"
    token = getattr(e, "token", None)
    if isinstance(e, lark.exceptions.UnexpectedEOF) or getattr(token, "type", "") == "$END":
        return "unexpected end of file (a closing parenthesis is probably missing)"
    expected = sorted(getattr(e, "expected", None) or ())
    hint = f" (expected {', '.join(expected[:6])})" if expected else ""
    return f"unexpected {str(token)!r}{hint}" if token is not None else "syntax error"


def _convert(fn: Callable[[Any], T], parsed: Any, path: str) -> T:
    from cdi_plan.io.pddl_convert import UnsupportedFeature

    try:
        return fn(parsed)
    except UnsupportedFeature as e:
        raise InputError(f"unsupported PDDL feature: {e}", path) from e


def parse_domain_text(text: str, path: str = "<string>") -> Domain:
    """Parse PDDL domain text.

    :raises InputError: it does not parse, uses an unsupported feature, or is inconsistent
        (an undeclared predicate, type or constant, a wrong arity, an unbound variable).
    """
    from cdi_plan.io.pddl_convert import convert_domain

    aliased = _alias_object_type(text, domain=True)
    domain = _convert(convert_domain, _parse("domain", aliased or text, path), path)
    domain = _canonical_types(domain, aliased is not None)
    check_domain(domain, text, path)
    return domain


_OBJECT_ALIAS = "object--cdi"
_OBJECT_TAG_RE = re.compile(r"(?<=\s)-(\s+)object\b", re.IGNORECASE)
_TYPES_RE = re.compile(r"\(\s*:types\b", re.IGNORECASE)


def _alias_object_type(text: str, domain: bool) -> str | None:
    """Return ``text`` with ``- object`` written as a declared alias type, or ``None``.

    ``?x - object`` is valid PDDL (the root type) and what :mod:`cdi_plan.pddl_build` prints,
    but ``pddl`` 0.5 rejects it in a typed domain ("types ['object'] ... are not in available
    types"). The alias is declared in ``:types`` and mapped back to ``object`` after parsing.
    """
    if not _OBJECT_TAG_RE.search(text):
        return None

    def alias(part: str) -> str:
        return _OBJECT_TAG_RE.sub(lambda m: f"-{m.group(1)}{_OBJECT_ALIAS}", part)

    if not domain:
        return alias(text)
    m = _TYPES_RE.search(text)
    if m is None:
        return None
    end = _closing(text, m.start())  # '- object' stays as it is inside :types
    types = text[m.start() : m.end()] + f" {_OBJECT_ALIAS}" + text[m.end() : end]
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
    """Return whether ``domain`` has the root type :mod:`cdi_plan.pddl_build` declares.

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
        domain = _retype_domain(domain, _OBJECT_ALIAS)
    if _printed_root(domain):
        domain = _retype_domain(domain, ROOT_TYPE)
    return domain


def parse_problem_text(text: str, domain: Domain | None = None, path: str = "<string>") -> Problem:
    """Parse PDDL problem text, checked against ``domain`` when given.

    :raises InputError: it does not parse, uses an unsupported feature, or does not fit the
        domain (unknown type, predicate, function or object, wrong arity, other domain name).
    """
    from cdi_plan.io.pddl_convert import convert_problem

    aliased = _alias_object_type(text, domain=False)
    problem = _convert(convert_problem, _parse("problem", aliased or text, path), path)
    roots = {_OBJECT_ALIAS} if aliased is not None else set()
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


def _read(path: str | os.PathLike[str]) -> str:
    try:
        return Path(path).read_text(encoding="utf-8")
    except OSError as e:
        raise InputError(f"cannot read the file: {e.strerror or e}", str(path)) from e
    except UnicodeDecodeError as e:
        raise InputError(f"not UTF-8 text ({e.reason})", str(path)) from e


def read_domain(path: str | os.PathLike[str]) -> Domain:
    """Read a PDDL domain file.

    :raises InputError: see :func:`parse_domain_text`; also when the file cannot be read.
    """
    return parse_domain_text(_read(path), str(path))


def read_problem(path: str | os.PathLike[str], domain: Domain | None = None) -> Problem:
    """Read a PDDL problem file, checked against ``domain`` when given.

    :raises InputError: see :func:`parse_problem_text`; also when the file cannot be read.
    """
    return parse_problem_text(_read(path), domain, str(path))


def write_atomic(path: str | os.PathLike[str], text: str) -> None:
    """Write ``text`` to ``path`` atomically: readers see the old file or the new one."""
    write_text_atomic(path, text)


def write_domain(
    path: str | os.PathLike[str], domain: Domain, names: NameMap | None = None
) -> NameMap:
    """Write ``domain`` as canonical PDDL; return the name map used (pass it to problems)."""
    names = names if names is not None else NameMap()
    write_atomic(path, domain_to_text(domain, names))
    return names


def write_problem(
    path: str | os.PathLike[str],
    problem: Problem,
    domain: Domain,
    names: NameMap | None = None,
) -> NameMap:
    """Write ``problem`` (for ``domain``) as canonical PDDL; return the name map used."""
    names = names if names is not None else NameMap()
    write_atomic(path, problem_to_text(problem, domain, names))
    return names
