"""The boundary with the ``pddl`` package: PDDL text to ``pddl`` objects, errors converted once.

Text is patched first (:mod:`cdi_plan.io.pddl_patches`); every exception of ``pddl`` and lark
becomes an :class:`~cdi_plan.exceptions.InputError` with the file, line and column where the
parser gives them, in one line (a requirement that ``pddl`` cannot read is named as such, not as
"unexpected character"). ``sys.tracebacklimit``, which a failed ``pddl`` parse leaves at 0 for the
whole process, is restored. Parsers are cached per process and their lark grammar analysis on
disk (:func:`~cdi_plan.io.files.cache_dir`).
"""

from __future__ import annotations

import os
import re
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from typing import TYPE_CHECKING, Any

from cdi_plan.exceptions import InputError
from cdi_plan.io.files import cache_dir
from cdi_plan.io.pddl_patches import Patched, blank_comments, patch_domain, patch_problem

if TYPE_CHECKING:
    import pddl.core

__all__ = ["SUPPORTED_REQUIREMENTS", "parse_domain_syntax", "parse_problem_syntax"]

SUPPORTED_REQUIREMENTS = (
    ":strips",
    ":typing",
    ":negative-preconditions",
    ":disjunctive-preconditions",
    ":equality",
    ":existential-preconditions",
    ":universal-preconditions",
    ":quantified-preconditions",
    ":conditional-effects",
    ":adl",
    ":derived-predicates",
    ":non-deterministic",
    ":numeric-fluents",
    ":fluents",
    ":action-costs",
)
"""The requirements the ``pddl`` package's grammar reads (temporal PDDL is not among them)."""

_PARSERS: dict[str, Any] = {}
_REQUIREMENTS = re.compile(r"\(\s*:requirements\b([^()]*)\)", re.IGNORECASE)


def parse_domain_syntax(text: str, path: str = "<string>") -> tuple[pddl.core.Domain, bool]:
    """Parse PDDL domain text into a ``pddl`` domain.

    :param path: the file name to put in errors.
    :return: the domain, and whether ``- object`` was read through the alias type
        (:data:`~cdi_plan.io.pddl_patches.OBJECT_ALIAS`).
    :raises InputError: not valid PDDL, or a construct the ``pddl`` package cannot read.
    """
    _check_requirements(text, path)
    patched = patch_domain(text)
    domain: pddl.core.Domain = _parse("domain", patched, text, path)
    return domain, patched.aliased


def parse_problem_syntax(text: str, path: str = "<string>") -> tuple[pddl.core.Problem, bool]:
    """Parse PDDL problem text into a ``pddl`` problem (see :func:`parse_domain_syntax`)."""
    _check_requirements(text, path)
    patched = patch_problem(text)
    problem: pddl.core.Problem = _parse("problem", patched, text, path)
    return problem, patched.aliased


def _check_requirements(text: str, path: str) -> None:
    """Name a requirement the grammar lacks, rather than the parser's "unexpected ':'"."""
    clean = blank_comments(text)
    found = _REQUIREMENTS.search(clean)
    if found is None:
        return
    for m in re.finditer(r"\S+", found.group(1)):
        if m.group(0).lower() not in SUPPORTED_REQUIREMENTS:
            at = found.start(1) + m.start()
            line = clean.count("\n", 0, at) + 1
            column = at - (clean.rfind("\n", 0, at) + 1) + 1
            raise InputError(
                f"requirement {m.group(0)!r} is not supported (cdi reads STRIPS, typing, ADL, "
                "derived predicates, numeric fluents and action costs; not temporal PDDL)",
                path,
                line,
                column,
            )


def _parse(kind: str, patched: Patched, original: str, path: str) -> Any:
    import lark
    from pddl.exceptions import PDDLError

    try:
        with restored_tracebacklimit():
            return _parser(kind)(patched.text)
    except lark.exceptions.UnexpectedInput as e:
        line = e.line if isinstance(e.line, int) and e.line > 0 else None
        col = e.column if isinstance(e.column, int) and e.column > 0 else None
        raise InputError(_syntax_message(e, patched.text), path, line, col) from None
    except lark.exceptions.VisitError as e:
        raise _located(f"invalid PDDL {kind}: {_one_line(e.orig_exc)}", original, path) from None
    except RecursionError:
        raise InputError(f"the {kind} is nested too deeply to read", path) from None
    except (lark.exceptions.LarkError, PDDLError, TypeError, ValueError, AttributeError) as e:
        raise _located(f"invalid PDDL {kind}: {_one_line(e)}", original, path) from None
    except (KeyError, IndexError) as e:
        raise InputError(f"invalid PDDL {kind}: {type(e).__name__} {e}", path) from None


def _located(message: str, text: str, path: str) -> InputError:
    """Return an error at the first use of the name the message quotes (``Constant 'foo'``)."""
    from cdi_plan.io.pddl_check import locate

    quoted = re.search(r"'([^'\s()]+)'", message)
    if quoted is None:
        return InputError(message, path)
    line, column = locate(blank_comments(text), quoted.group(1), "(:action")
    if line is None:
        line, column = locate(blank_comments(text), quoted.group(1))
    return InputError(message, path, line, column)


def _one_line(e: BaseException) -> str:
    text = str(e).strip().split("\n", 1)[0].strip()
    return text or type(e).__name__


def _syntax_message(e: Exception, text: str) -> str:
    """Return a one-line description of a lark syntax error."""
    import lark

    if isinstance(e, lark.exceptions.UnexpectedCharacters):
        word = re.match(r":?[^\s()]*", text[e.pos_in_stream :])
        if e.char == ":" and word is not None and len(word.group(0)) > 1:
            return f"unexpected {word.group(0)!r} (a keyword cdi does not read here)"
        return f"unexpected character {e.char!r}"
    token = getattr(e, "token", None)
    if isinstance(e, lark.exceptions.UnexpectedEOF) or getattr(token, "type", "") == "$END":
        return "unexpected end of file (a closing parenthesis is probably missing)"
    expected = sorted(getattr(e, "expected", None) or ())
    hint = f" (expected {', '.join(expected[:6])})" if expected else ""
    return f"unexpected {str(token)!r}{hint}" if token is not None else "syntax error"


def _parser(kind: str) -> Any:
    """Return the cached ``pddl`` parser of ``kind``, its state reset (not thread-safe).

    Building one compiles (or loads) the lark grammar: tens of milliseconds. ``pddl``'s
    transformer keeps the symbols of the last file it read (a domain's constants, predicates),
    so they are cleared before each parse: a file is never read with another file's names.
    """
    parser = _PARSERS.get(kind)
    if parser is None:
        parser = _PARSERS[kind] = _new_parser(kind)
    transformer = parser._transformer
    type(transformer).__init__(transformer)
    if kind == "problem":  # a goal is read without its domain: let it use any requirement
        _accept_every_requirement(transformer._domain_transformer)
    return parser


def _accept_every_requirement(transformer: Any) -> None:
    """Let ``pddl``'s domain transformer read what any requirement allows.

    ``pddl`` reads a problem's goal with a domain transformer that has no requirements, so a
    disjunctive goal (IPC's block-grouping, ``(or (not (= (x b1) (x b3))) ...)``) is refused
    though the domain's reader, unified-planning and ENHSP accept it. The problem is checked
    against its domain afterwards (:func:`cdi_plan.io.pddl_check.check_pddl_problem`).
    """
    from pddl.requirements import Requirements, _extend_domain_requirements

    everything = set(Requirements)
    transformer._requirements = everything
    transformer._extended_requirements = _extend_domain_requirements(everything)


def _grammar_cache(kind: str) -> str | None:
    """Return the file where lark may keep the analysed grammar, or ``None`` for no cache."""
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
