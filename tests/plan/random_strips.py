"""Random hidden STRIPS models and their random walks, for property tests."""

from __future__ import annotations

import itertools
import random
from collections.abc import Callable, Iterable

from cdi_plan.domain import Operator
from cdi_plan.model import Atom, State, Transition

PREDICATES = {"p": 1, "q": 2, "r": 0, "s": 1}
OBJECTS = ("o1", "o2", "o3")


def random_operator(rng: random.Random, name: str) -> Operator:
    arity = rng.randint(0, 2)
    params = tuple((f"?{i}", "object") for i in range(arity))
    variables = [v for v, _ in params]

    def lifted() -> set[Atom]:
        out = set()
        for pred, k in PREDICATES.items():
            for args in itertools.product(variables, repeat=k):
                if rng.random() < 0.25:
                    out.add(Atom(pred, args))
        return out

    add = lifted()
    return Operator(
        name, params, frozenset(lifted()), frozenset(), frozenset(add), frozenset(lifted() - add)
    )


def random_walk(seed: int, steps: int = 60) -> list[Transition]:
    rng = random.Random(seed)
    ops = [random_operator(rng, f"a{i}") for i in range(3)]
    ground = [
        Atom(p, args)
        for p, k in PREDICATES.items()
        for args in itertools.product(OBJECTS, repeat=k)
    ]

    def groundings(op: Operator) -> Iterable[tuple[str, ...]]:
        return itertools.product(OBJECTS, repeat=len(op.parameters))

    return [
        Transition(s, s2, Atom(op.name, args), cost=rng.randint(1, 9))
        for op, args, s, s2 in random_steps(rng, ops, ground, steps, groundings)
    ]


def random_steps(
    rng: random.Random,
    ops: list[Operator],
    ground: list[Atom],
    steps: int,
    groundings: Callable[[Operator], Iterable[tuple[str, ...]]],
) -> list[tuple[Operator, tuple[str, ...], State, State]]:
    """Walk from random states (a fresh one at each dead end): ``(op, args, s, s')`` per step."""
    state = State(frozenset(a for a in ground if rng.random() < 0.5))
    out = []
    for _ in range(steps):
        options = [
            (op, args) for op in ops for args in groundings(op) if op.applicable(state, args)
        ]
        if not options:
            state = State(frozenset(a for a in ground if rng.random() < 0.5))
            continue
        op, args = rng.choice(options)
        nxt = op.apply(state, args)
        out.append((op, args, state, nxt))
        state = nxt
    return out


def reproduced(ops: Iterable[Operator], t: Transition) -> bool:
    """Return whether some grounding of one of ``ops`` turns ``t.state`` into ``t.next_state``."""
    objects = sorted(t.state.objects() | t.next_state.objects())
    return any(
        op.applicable(t.state, args) and op.apply(t.state, args) == t.next_state
        for op in ops
        for args in itertools.product(objects, repeat=len(op.parameters))
    )
