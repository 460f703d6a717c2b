"""The one validation of PDDL input: what the parser accepts but no planner should.

The ``pddl`` parser accepts undeclared predicates and functions, wrong arities and unbound
variables in actions, and problems whose atoms name unknown objects or symbols; ENHSP silently
ignores unknown initial atoms. Every reader of cdi (``cdi-plan``, ``cdi-eval``, ``cdi-walk``, the
solving check) goes through :func:`check_pddl_domain` and :func:`check_pddl_problem`, so that one
file gets one verdict and one message, with the line and column of the offending name where it
can be found in the text. :func:`check_problem` applies the same rules to in-memory values (the
planner's check before an engine call).

Names are compared case-insensitively, as PDDL reads them. A problem may name another domain in
``(:domain ...)`` (a learned domain is called ``learned``, its problems name the true domain):
the name is only reported when the problem does not fit the domain otherwise.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass

import pddl.core
from pddl.logic.base import BinaryOp, QuantifiedCondition, UnaryOp
from pddl.logic.effects import Forall, When
from pddl.logic.functions import BinaryFunction, NumericFunction, UnaryMinus
from pddl.logic.predicates import EqualTo, Predicate
from pddl.logic.terms import Term, Variable

from cdi_plan.domain import OBJECT, Domain
from cdi_plan.exceptions import InputError
from cdi_plan.io.pddl_names import TOTAL_COST
from cdi_plan.io.pddl_patches import OBJECT_ALIAS
from cdi_plan.model import Atom, is_variable
from cdi_plan.problem import Problem

__all__ = [
    "Vocabulary",
    "check_pddl_domain",
    "check_pddl_problem",
    "check_problem",
    "is_subtype",
    "locate",
]

_ANY = ""
"""The argument type of an ``either`` declaration: any object fits."""


def is_subtype(child: str, parent: str, parents: Mapping[str, str]) -> bool:
    """Return whether ``child`` is ``parent`` or a descendant of it."""
    seen: set[str] = set()
    current = child
    while current not in seen:
        if current == parent or parent in (OBJECT, _ANY):
            return True
        seen.add(current)
        current = parents.get(current, OBJECT)
    return False


@dataclass(frozen=True, slots=True)
class Vocabulary:
    """What a domain declares, names in lower case.

    :ivar name: the domain's name.
    :ivar parents: type to parent type (``object`` is the root).
    :ivar predicates: predicate name to the types of its arguments.
    :ivar functions: function name to the types of its arguments.
    :ivar constants: constant to its type.
    """

    name: str
    parents: Mapping[str, str]
    predicates: Mapping[str, tuple[str, ...]]
    functions: Mapping[str, tuple[str, ...]]
    constants: Mapping[str, str]

    @classmethod
    def of_domain(cls, domain: Domain) -> Vocabulary:
        """Return the vocabulary of a :class:`Domain` value."""
        return cls(
            domain.name.lower(),
            {t.lower(): p.lower() for t, p in domain.types},
            {s.name.lower(): tuple(t.lower() for t in s.types) for s in domain.predicates},
            {s.name.lower(): tuple(t.lower() for t in s.types) for s in domain.functions},
            {c.lower(): t.lower() for c, t in domain.constants},
        )

    @classmethod
    def of_pddl(cls, domain: pddl.core.Domain) -> Vocabulary:
        """Return the vocabulary of a parsed ``pddl`` domain (the alias type read as ``object``)."""
        parents = {
            _type(t): _type(p) if p else OBJECT
            for t, p in domain.types.items()
            if _type(t) != OBJECT
        }
        return cls(
            str(domain.name).lower(),
            parents,
            {_lower(p.name): _arg_types(p.terms) for p in domain.predicates},
            {_lower(f.name): _arg_types(f.terms) for f in domain.functions},
            {_lower(c.name): _type(c.type_tag) if c.type_tag else OBJECT for c in domain.constants},
        )

    @property
    def types(self) -> frozenset[str]:
        """Return every declared type, ``object`` included."""
        return frozenset({OBJECT, *self.parents, *self.parents.values()})


def _lower(name: object) -> str:
    return str(name).lower()


def _type(name: object) -> str:
    text = _lower(name)
    return OBJECT if text == OBJECT_ALIAS else text


def _arg_types(terms: Iterable[Term]) -> tuple[str, ...]:
    out = []
    for t in terms:
        tags = sorted(_type(x) for x in t.type_tags)
        out.append(tags[0] if len(tags) == 1 else OBJECT if not tags else _ANY)
    return tuple(out)


class _Checker:
    """The checks shared by domains and problems, failing with a located :class:`InputError`."""

    def __init__(self, vocabulary: Vocabulary, text: str, path: str) -> None:
        self.voc = vocabulary
        self.text = text
        self.path = path

    def fail(self, message: str, token: str, section: str | None = None) -> InputError:
        line, column = locate(self.text, token, section)
        return InputError(message, self.path, line, column)

    def check_type(self, typ: str, where: str, section: str | None = None) -> None:
        if typ not in self.voc.types:
            raise self.fail(
                f"{where} uses type {typ!r}, which the domain does not declare", typ, section
            )

    def signature(self, atom: Atom, kind: str, section: str | None) -> tuple[str, ...]:
        table = self.voc.predicates if kind == "predicate" else self.voc.functions
        types = table.get(atom.name)
        if types is None and kind == "function" and atom == Atom(TOTAL_COST):
            return ()
        if types is None:
            raise self.fail(
                f"{atom} uses {kind} {atom.name!r}, which the domain does not declare",
                atom.name,
                section,
            )
        if len(types) != atom.arity:
            raise self.fail(
                f"{atom} has {atom.arity} argument(s) but {kind} {atom.name!r} takes {len(types)}",
                atom.name,
                section,
            )
        return types

    def check_atom(self, use: _Use, objects: Mapping[str, str], section: str, where: str) -> None:
        """Check one use of a predicate, function or equality in a domain or a problem.

        :param objects: the objects the atom may name (constants; in a problem, its objects).
        :param where: ``""`` in a problem, else e.g. ``"action 'move': "``.
        """
        atom = use.atom
        types = self.signature(atom, use.kind, section) if use.kind != "=" else (_ANY, _ANY)
        for arg, expected in zip(atom.args, types, strict=True):
            if is_variable(arg):
                if arg not in use.scope:
                    raise self.fail(
                        f"{where}{atom} uses {arg}, which is not a parameter", arg, section
                    )
                continue
            have = objects.get(arg)
            if have is None and where:
                raise self.fail(
                    f"{where}{atom} uses {arg!r}, which is not a constant", arg, section
                )
            if have is None:
                raise self.fail(f"{atom} mentions the unknown object {arg!r}", arg, section)
            if not where and not is_subtype(have, expected, self.voc.parents):
                raise self.fail(
                    f"{atom}: object {arg!r} is of type {have!r}, not {expected!r}", arg, section
                )


@dataclass(frozen=True, slots=True)
class _Use:
    """A predicate, function (``kind`` ``"function"``) or equality (``"="``) in a formula."""

    kind: str
    atom: Atom
    scope: frozenset[str]


def check_pddl_domain(domain: pddl.core.Domain, text: str = "", path: str = "<string>") -> None:
    """Check that every action uses declared predicates and functions, parameters, constants.

    :param text: the domain's text, to locate errors.
    :raises InputError: naming the first inconsistency.
    """
    checker = _Checker(Vocabulary.of_pddl(domain), text, path)
    constants = dict(checker.voc.constants)
    seen: set[str] = set()
    for action in domain.actions:
        name = _lower(action.name)
        section = f":action {action.name}"
        if name in seen:
            raise checker.fail(f"action {name!r} is defined twice", str(action.name), section)
        seen.add(name)
        scope = frozenset(_term(v) for v in action.parameters)
        for part in (action.precondition, action.effect):
            for use in _uses(part, scope):
                checker.check_atom(use, constants, section, f"action {name!r}: ")
    for derived in domain.derived_predicates:
        head = derived.predicate
        scope = frozenset(_term(v) for v in head.terms)
        for use in (_Use("predicate", _atom(head), scope), *_uses(derived.condition, scope)):
            checker.check_atom(use, constants, ":derived", f"derived {_lower(head.name)!r}: ")


def check_pddl_problem(
    problem: pddl.core.Problem,
    domain: pddl.core.Domain,
    text: str = "",
    path: str = "<string>",
) -> None:
    """Check that ``problem`` fits ``domain``: object types, initial atoms, goal, metric.

    :param text: the problem's text, to locate errors.
    :raises InputError: naming the first mismatch (and the other domain's name, if the problem
        names another domain).
    """
    checker = _Checker(Vocabulary.of_pddl(domain), text, path)
    objects = [(_lower(o.name), _type(o.type_tag or OBJECT)) for o in problem.objects]
    init = list(_init_uses(problem.init))
    goal = list(_uses(problem.goal, frozenset()))
    if problem.metric is not None:
        goal += _uses(problem.metric.expression, frozenset())
    with _naming_domain(checker, str(problem.domain_name)):
        _check_problem_parts(checker, objects, {":init": init, ":goal": goal})


def check_problem(problem: Problem, domain: Domain, text: str = "", path: str = "<string>") -> None:
    """Check that the value ``problem`` fits ``domain`` (the rules of :func:`check_pddl_problem`).

    :raises InputError: naming the first mismatch.
    """
    checker = _Checker(Vocabulary.of_domain(domain), text, path)
    objects = [(o.lower(), t.lower()) for o, t in problem.objects]
    none: frozenset[str] = frozenset()

    def uses(kind: str, atoms: Iterable[Atom]) -> list[_Use]:
        return [_Use(kind, _lowered(a), none) for a in sorted(atoms)]

    init = uses("predicate", problem.init.facts) + uses("function", problem.init.fluents)
    goal = uses("predicate", problem.goal.atoms())
    goal += uses("function", (c.fluent for c in problem.goal.numeric))
    with _naming_domain(checker, problem.domain_name):
        _check_problem_parts(checker, objects, {":init": init, ":goal": goal})


def _check_problem_parts(
    checker: _Checker, objects: list[tuple[str, str]], parts: Mapping[str, list[_Use]]
) -> None:
    for obj, typ in objects:
        checker.check_type(typ, f"object {obj!r}", ":objects")
    known = dict(checker.voc.constants)
    known.update(objects)
    for section, found in parts.items():
        for use in found:
            checker.check_atom(use, known, section, "")


@contextmanager
def _naming_domain(checker: _Checker, name: str) -> Iterator[None]:
    """Add "the problem is for domain X" to an error when the problem names another domain."""
    try:
        yield
    except InputError as e:
        if name.lower() == checker.voc.name:
            raise
        line, column = (e.line, e.column) if e.line is not None else (None, None)
        if line is None:
            line, column = locate(checker.text, name, ":domain")
        raise InputError(
            f"the problem is for domain {name!r}, not {checker.voc.name!r}, and does not fit "
            f"it: {e.message}",
            checker.path,
            line,
            column,
        ) from None


def _term(term: Term) -> str:
    name = _lower(term.name)
    return "?" + name if isinstance(term, Variable) else name


def _atom(item: Predicate | NumericFunction) -> Atom:
    return Atom(_lower(item.name), tuple(_term(t) for t in item.terms))


def _lowered(atom: Atom) -> Atom:
    return Atom(atom.name.lower(), tuple(a.lower() for a in atom.args))


def _uses(formula: object, scope: frozenset[str]) -> Iterator[_Use]:
    """Yield every predicate, function and equality of a ``pddl`` formula, effect or expression."""
    if isinstance(formula, Predicate):
        yield _Use("predicate", _atom(formula), scope)
    elif isinstance(formula, NumericFunction):
        yield _Use("function", _atom(formula), scope)
    elif isinstance(formula, EqualTo):
        yield _Use("=", Atom("=", (_term(formula.left), _term(formula.right))), scope)
    elif isinstance(formula, BinaryOp | BinaryFunction):
        for operand in formula.operands:
            yield from _uses(operand, scope)
    elif isinstance(formula, UnaryOp):
        yield from _uses(formula.argument, scope)
    elif isinstance(formula, UnaryMinus):
        yield from _uses(formula.operand, scope)
    elif isinstance(formula, QuantifiedCondition):
        yield from _uses(formula.condition, scope | {_term(v) for v in formula.variables})
    elif isinstance(formula, Forall):
        yield from _uses(formula.effect, scope | {_term(v) for v in formula.variables})
    elif isinstance(formula, When):
        yield from _uses(formula.condition, scope)
        yield from _uses(formula.effect, scope)


def _init_uses(init: Iterable[object]) -> Iterator[_Use]:
    none: frozenset[str] = frozenset()
    for item in sorted(init, key=str):
        yield from _uses(item, none)


def locate(text: str, token: str, section: str | None = None) -> tuple[int | None, int | None]:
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
