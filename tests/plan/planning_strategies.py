"""Hypothesis strategies for canonical domains and problems (names already valid PDDL)."""

from __future__ import annotations

import itertools
from fractions import Fraction

from hypothesis import strategies as st

from cdi_plan.domain import OBJECT, Domain, Operator, Signature
from cdi_plan.model import Atom, FluentMap, State
from cdi_plan.problem import Comparison, Goal, Problem

TYPES = ("block", "room")
PREDICATES = (
    Signature("p", ("block",)),
    Signature("q", ("block", "room")),
    Signature("r", ()),
    Signature("s", (OBJECT,)),
)
FUNCTIONS = (Signature("charge", ("room",)),)
CONSTANTS = (("table", "room"),)
OBJECTS = {"block": ("b1", "b2"), "room": ("r1", "r2", "table")}

costs = st.one_of(
    st.integers(min_value=0, max_value=50),
    st.fractions(min_value=0, max_value=50, max_denominator=8).filter(
        lambda f: f == Fraction(f"{float(f):.6f}")
    ),
)


@st.composite
def operators(draw: st.DrawFn, name: str, with_cost: bool) -> Operator:
    ptypes = draw(st.lists(st.sampled_from(TYPES), max_size=3))
    params = tuple((f"?v{i}", t) for i, t in enumerate(ptypes))
    by_type: dict[str, list[str]] = {}
    for v, t in params:
        by_type.setdefault(t, []).append(v)
    terms = {t: by_type.get(t, []) + [c for c, ct in CONSTANTS if ct == t] for t in TYPES}
    terms[OBJECT] = [v for v, _ in params]
    candidates = [
        Atom(sig.name, args)
        for sig in PREDICATES
        for args in itertools.product(*(terms[t] for t in sig.types))
    ]
    pick = (
        st.frozensets(st.sampled_from(candidates), max_size=3)
        if candidates
        else st.just(frozenset())
    )
    add = draw(pick)
    delete = draw(pick) - add
    excluded: frozenset[tuple[str, ...]] = frozenset()
    if params and draw(st.booleans()):
        excluded = frozenset({tuple(OBJECTS[t][0] for _, t in params)})
    return Operator(
        name,
        params,
        draw(pick),
        draw(pick),
        add,
        delete,
        draw(costs) if with_cost else None,
        excluded,
    )


@st.composite
def domains(draw: st.DrawFn) -> Domain:
    with_cost = draw(st.booleans())
    n = draw(st.integers(min_value=1, max_value=4))
    ops = tuple(draw(operators(f"act{i}", with_cost)) for i in range(n))
    constants = set(CONSTANTS)
    for op in ops:
        for grounding in op.excluded:
            constants.update(zip(grounding, (t for _, t in op.parameters), strict=True))
    return Domain(
        "dom",
        tuple((t, OBJECT) for t in TYPES),
        PREDICATES,
        FUNCTIONS,
        tuple(sorted(constants)),
        ops,
    )


def ground_atoms() -> list[Atom]:
    return [
        Atom(sig.name, args)
        for sig in PREDICATES
        for args in itertools.product(
            *(OBJECTS[t] if t != OBJECT else OBJECTS["block"] for t in sig.types)
        )
    ]


@st.composite
def problems(draw: st.DrawFn, domain: Domain) -> Problem:
    atoms = ground_atoms()
    facts = draw(st.frozensets(st.sampled_from(atoms), max_size=6))
    fluents = draw(
        st.dictionaries(
            st.sampled_from([Atom("charge", (r,)) for r in OBJECTS["room"]]),
            st.integers(min_value=0, max_value=20),  # pddl's grammar has no signed numbers
            max_size=2,
        )
    )
    positive = draw(st.frozensets(st.sampled_from(atoms), min_size=1, max_size=3))
    negative = draw(st.frozensets(st.sampled_from(atoms), max_size=2)) - positive
    numeric = tuple(
        sorted(
            draw(
                st.lists(
                    st.builds(
                        Comparison,
                        st.sampled_from([Atom("charge", (r,)) for r in OBJECTS["room"]]),
                        st.sampled_from(["<", "<=", "=", ">=", ">"]),
                        st.integers(min_value=0, max_value=9),
                    ),
                    max_size=2,
                    unique=True,
                )
            )
        )
    )
    constants = {c for c, _ in domain.constants}
    objects = [(o, t) for t, objs in OBJECTS.items() for o in objs if o not in constants]
    return Problem.build(
        "prob",
        domain.name,
        objects,
        State(facts, FluentMap(fluents)),
        Goal(positive, negative, numeric),
        "total-cost" if domain.has_costs else None,
    )
