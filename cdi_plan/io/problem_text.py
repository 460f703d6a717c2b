"""Print a :class:`~cdi_plan.problem.Problem` as canonical PDDL.

Names go through the same :class:`~cdi_plan.pddl_build.NameMap` as the domain, so a problem
printed with the map its domain was printed with refers to the same identifiers. Objects, facts
and fluents are sorted: the same problem always gives the same text.
"""

from __future__ import annotations

from cdi_plan.domain import OBJECT, Domain
from cdi_plan.model import Atom
from cdi_plan.pddl_build import TOTAL_COST, NameMap, format_number
from cdi_plan.problem import Problem

__all__ = ["problem_to_text"]


def _atom(atom: Atom, names: NameMap, kind: str = "predicate") -> str:
    parts = [names(kind, atom.name), *(names("object", a) for a in atom.args)]
    return f"({' '.join(parts)})"


def _objects(problem: Problem, domain: Domain, names: NameMap) -> list[str]:
    constants = {c for c, _ in domain.constants}
    by_type: dict[str, list[str]] = {}
    for obj, typ in problem.objects:
        if obj not in constants:
            by_type.setdefault(typ, []).append(names("object", obj))
    lines = []
    for typ in sorted(by_type):
        objs = " ".join(sorted(by_type[typ]))
        printed = names("type", typ)  # 'object' prints as the domain's declared root, if any
        lines.append(f"{objs} - {printed}" if printed != OBJECT else objs)
    return lines


def _goal(problem: Problem, names: NameMap) -> str:
    goal = problem.goal
    parts = [_atom(a, names) for a in sorted(goal.positive)]
    parts += [f"(not {_atom(a, names)})" for a in sorted(goal.negative)]
    parts += [
        f"({c.op} {_atom(c.fluent, names, 'function')} {format_number(c.value)})"
        for c in goal.numeric
    ]
    if len(parts) == 1:
        return parts[0]
    return f"(and {' '.join(parts)})"


def problem_to_text(problem: Problem, domain: Domain, names: NameMap | None = None) -> str:
    """Return the canonical PDDL text of ``problem`` for ``domain``, ending with a newline.

    When the domain has action costs the initial state sets ``(total-cost)`` to 0 and the metric
    is ``(:metric minimize (total-cost))``.
    """
    names = names if names is not None else NameMap()
    init = sorted(_atom(a, names) for a in problem.init.facts)
    init += sorted(
        f"(= {_atom(f, names, 'function')} {format_number(v)})"
        for f, v in problem.init.fluents.items()
    )
    costs = domain.has_costs or problem.metric == TOTAL_COST
    if costs:
        init.append(f"(= ({TOTAL_COST}) 0)")
    lines = [
        f"(define (problem {names('problem', problem.name)})",
        f"    (:domain {names('domain', domain.name)})",
    ]
    objects = _objects(problem, domain, names)
    if objects:
        lines.append("    (:objects " + "\n        ".join(objects) + ")")
    lines.append("    (:init " + "\n        ".join(init) + ")" if init else "    (:init)")
    lines.append(f"    (:goal {_goal(problem, names)})")
    if costs:
        lines.append(f"    (:metric minimize ({TOTAL_COST}))")
    lines.append(")")
    return "\n".join(lines) + "\n"
