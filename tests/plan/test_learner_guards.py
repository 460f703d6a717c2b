"""Numeric guards that generalise: the simplest guard the data supports, products only for cause."""

from __future__ import annotations

import random

from cdi_plan.learn import OperatorLearner
from cdi_plan.model import Atom, FluentMap, State, Transition
from cdi_plan.numeric import Expr, NumericCondition

X, Y, C = "x", "y", "carrying"


def _state(
    agent: tuple[int, int], carrying: int, things: dict[str, tuple[int, int]], border: bool = False
) -> State:
    values: dict[Atom, int] = {
        Atom(X, ("a",)): agent[0],
        Atom(Y, ("a",)): agent[1],
        Atom(C, ("a",)): carrying,
        Atom("size"): 9,
    }
    if border:
        values[Atom("minx")] = 1
    for name, (x, y) in things.items():
        values[Atom(X, (name,))] = x
        values[Atom(Y, (name,))] = y
    return State(frozenset(), FluentMap(values))


def watering_walk(seed: int, steps: int = 1500, border: bool = False) -> list[Transition]:
    """An agent walks a 9x9 grid, loads water at the tap, pours it on the plants it stands on.

    Plants sit near the origin, so ``carrying >= x(a) * x(p)`` separates the pourings from the
    other groundings about as well as the true ``x(a) = x(p), y(a) = y(p)`` does. With
    ``border``, the plants watered lie on the border ``x = minx`` (a static fluent), and plant
    ``p2``, off the border, is never watered: ``x(a) <= minx`` fits the pourings too.
    """
    rng = random.Random(seed)
    out: list[Transition] = []
    for episode in range(steps // 50):
        things = {"tap": (rng.randint(1, 9), rng.randint(1, 9))}
        things |= {f"p{i}": (rng.randint(1, 3), rng.randint(1, 3)) for i in range(3)}
        if border:
            things |= {"p0": (1, rng.randint(1, 3)), "p1": (1, rng.randint(1, 3)), "p2": (3, 3)}
        agent, carrying = (rng.randint(1, 9), rng.randint(1, 9)), 0
        for _ in range(50):
            before = _state(agent, carrying, things, border)
            at = [name for name, pos in things.items() if pos == agent]
            plants = [p for p in at if p != "tap" and carrying >= 1 and not (border and p == "p2")]
            if plants and rng.random() < 0.7:
                action, carrying = Atom("pour", ("a", plants[0])), carrying - 1
            elif "tap" in at and carrying < 4 and rng.random() < 0.7:
                action, carrying = Atom("load", ("a", "tap")), carrying + 1
            else:  # walk towards a random thing now and then, so that pouring happens
                goal = things[rng.choice(sorted(things))]
                dx = (goal[0] > agent[0]) - (goal[0] < agent[0])
                dy = 0 if dx else (goal[1] > agent[1]) - (goal[1] < agent[1])
                if rng.random() < 0.3 or (dx, dy) == (0, 0):
                    dx, dy = rng.choice([(1, 0), (-1, 0), (0, 1), (0, -1)])
                nxt = (min(9, max(1, agent[0] + dx)), min(9, max(1, agent[1] + dy)))
                if nxt == agent:
                    continue
                name = {(1, 0): "right", (-1, 0): "left", (0, 1): "up", (0, -1): "down"}
                action, agent = Atom(name[(dx, dy)], ("a",)), nxt
            after = _state(agent, carrying, things, border)
            out.append(Transition(before, after, action, episode=str(episode)))
    return out


def _learn(data: list[Transition]) -> OperatorLearner:
    learner = OperatorLearner()
    learner.declare_objects({"a": "agent", "tap": "tap", **{f"p{i}": "plant" for i in range(3)}})
    learner.add_all(data)
    return learner


def _coordinates(var: str, target: str, axis: str) -> NumericCondition:
    return NumericCondition(
        Expr.of([((Atom(axis, (var,)),), 1), ((Atom(axis, (target,)),), -1)]), "="
    )


def test_equal_coordinates_are_preferred_to_products_of_unrelated_fluents() -> None:
    domain = _learn(watering_walk(0)).domain()
    pour = domain.operator("pour")
    conditions = set(pour.numeric_precondition)
    agent, plant = (v for v, _ in pour.parameters)
    for axis in (X, Y):
        assert any(
            {c, NumericCondition(-c.expr, "=")} & conditions
            for c in [_coordinates(agent, plant, axis)]
        ), pour.numeric_precondition
    assert all(all(len(m) <= 1 for m, _ in c.expr.terms) for c in conditions), conditions


def test_equal_coordinates_stay_next_to_a_bound_of_the_border_the_walk_watered() -> None:
    # x(a) <= minx takes all the evidence of x(a) = x(p) here; larger problems need the latter
    pour = _learn(watering_walk(0, border=True)).domain().operator("pour")
    agent, plant = (v for v, _ in pour.parameters)
    equal = _coordinates(agent, plant, X)
    conditions = set(pour.numeric_precondition)
    assert {equal, NumericCondition(-equal.expr, "=")} & conditions, conditions


def test_the_learned_guards_hold_in_every_training_pre_state() -> None:
    data = watering_walk(1)
    domain = _learn(data).domain()
    for t in data:
        assert t.action is not None
        op = domain.operator(t.action.name)
        assert op.applicable(t.state, t.action.args), (op.numeric_precondition, t)
        assert op.apply(t.state, t.action.args) == t.next_state


def test_a_rare_operator_gets_its_guard_from_its_own_executions() -> None:
    # pouring is a few percent of the steps: the shared sample of states holds few of them
    data = watering_walk(2)
    pours = sum(1 for t in data if t.action and t.action.name == "pour")
    assert pours < 0.1 * len(data)
    pour = _learn(data).domain().operator("pour")
    assert any(c.op == "=" for c in pour.numeric_precondition), pour.numeric_precondition


def test_a_product_the_effect_consumes_is_a_guard() -> None:
    # fuel >= distance * burn: the effect decreases fuel by that product
    rng = random.Random(3)
    data = []
    for _ in range(400):
        fuel, distance, burn = rng.randint(0, 40), rng.randint(1, 6), rng.randint(1, 4)
        state = State(
            frozenset(),
            FluentMap(
                {
                    Atom("fuel", ("p",)): fuel,
                    Atom("distance", ("c1", "c2")): distance,
                    Atom("burn", ("p",)): burn,
                }
            ),
        )
        if fuel >= distance * burn:
            after = dict(state.fluents)
            after[Atom("fuel", ("p",))] = fuel - distance * burn
            fly = Atom("fly", ("p", "c1", "c2"))
            data.append(Transition(state, State(frozenset(), FluentMap(after)), fly))
        else:  # the same state, a failed attempt: the executor could not fly
            data.append(Transition(state, state, Atom("fly", ("p", "c1", "c2")), success=False))
    learner = OperatorLearner()
    learner.add_all(data)
    fly = learner.domain().operator("fly")
    products = [c for c in fly.numeric_precondition if any(len(m) == 2 for m, _ in c.expr.terms)]
    assert products, fly.numeric_precondition
    plane, c1, c2 = (v for v, _ in fly.parameters)
    fuel, dist, burn = Atom("fuel", (plane,)), Atom("distance", (c1, c2)), Atom("burn", (plane,))
    want = Expr.of([((fuel,), 1), (tuple(sorted((burn, dist))), -1)])
    assert any(c.expr in (want, -want) for c in products), products


def _rates(seed: int) -> list[Transition]:
    """``raise(c)``: ``rate + 1 <= 10`` in truth, but no walk of 30 steps gets near 10."""
    rng = random.Random(seed)
    out = []
    for episode in range(6):
        rate = 0
        for _ in range(30):
            before = State(
                frozenset({Atom("counter", ("c",))}), FluentMap({Atom("rate", ("c",)): rate})
            )
            step = rng.choice([1, -1]) if rate else 1
            rate += step
            after = State(
                frozenset({Atom("counter", ("c",))}), FluentMap({Atom("rate", ("c",)): rate})
            )
            name = "raise" if step > 0 else "lower"
            out.append(Transition(before, after, Atom(name, ("c",)), episode=str(episode)))
    return out


def test_a_bound_the_walks_never_reached_is_closed_by_default_and_open_on_request() -> None:
    from cdi_plan.learn import LearnerConfig

    data = _rates(0)
    seen = max(t.state.fluents[Atom("rate", ("c",))] for t in data if t.action.name == "raise")
    open_ = OperatorLearner(LearnerConfig(unseen_bounds="open"))
    open_.add_all(data)
    assert open_.domain().operator("raise").numeric_precondition == ()
    for mode in ("auto", "hull"):
        hull = OperatorLearner(LearnerConfig(unseen_bounds=mode))  # type: ignore[arg-type]
        hull.add_all(data)
        raise_ = hull.domain().operator("raise")
        (cond,) = raise_.numeric_precondition
        (var,) = raise_.variables
        rate = Atom("rate", (var,))
        assert cond == NumericCondition(Expr.of([((rate,), 1), ((), -seen)]), "<="), mode
        # lower has a guard the data shows (rate >= 1): nothing is added to it
        lower = hull.domain().operator("lower")
        assert all(c.op == ">=" for c in lower.numeric_precondition)
        for t in data:  # sound on the data
            op = hull.domain().operator(t.action.name)
            assert op.applicable(t.state, t.action.args)


def _flights(seed: int) -> list[Transition]:
    """``fly`` uses one unit of battery; the walks never get near an empty battery."""
    rng = random.Random(seed)
    out = []
    for episode in range(5):
        battery, x = 40, 0
        for _ in range(20):
            before = State(
                frozenset(), FluentMap({Atom("battery", ("d",)): battery, Atom("x", ("d",)): x})
            )
            x += rng.choice([1, -1])
            battery -= 1
            after = State(
                frozenset(), FluentMap({Atom("battery", ("d",)): battery, Atom("x", ("d",)): x})
            )
            out.append(Transition(before, after, Atom("fly", ("d",)), episode=str(episode)))
    return out


def test_a_consumed_resource_is_kept_non_negative_by_default() -> None:
    from cdi_plan.learn import LearnerConfig

    data = [t for t in _flights(0)]
    learner = OperatorLearner()
    learner.add_all(data)
    fly = learner.domain().operator("fly")
    (var,) = fly.variables
    battery = Atom("battery", (var,))
    want = NumericCondition(Expr.of([((battery,), 1), ((), -1)]), ">=")  # battery - 1 >= 0
    assert want in fly.numeric_precondition
    hull = OperatorLearner(LearnerConfig(unseen_bounds="hull"))
    hull.add_all(data)
    low = min(t.state.fluents[Atom("battery", ("d",))] for t in data)
    want = NumericCondition(Expr.of([((Atom("battery", (var,)),), 1), ((), -low)]), ">=")
    assert want in hull.domain().operator("fly").numeric_precondition


def test_an_operator_that_deletes_its_own_precondition_gets_no_hull() -> None:
    from cdi_plan.learn import LearnerConfig

    def board(person: str, n: int) -> Transition:
        before = State(frozenset({Atom("waiting", (person,))}), FluentMap({Atom("onboard"): n}))
        after = State(frozenset(), FluentMap({Atom("onboard"): n + 1}))
        return Transition(before, after, Atom("board", (person,)))

    learner = OperatorLearner(LearnerConfig(unseen_bounds="hull"))
    learner.add_all([board(f"p{i}", i) for i in range(5)])
    assert learner.domain().operator("board").numeric_precondition == ()


def test_a_counter_nothing_lowers_is_left_open() -> None:
    # give(p) adds one to what p got; a goal may ask for more than the walks gave
    data = []
    for n in range(6):
        before = State(frozenset(), FluentMap({Atom("got", ("p",)): n}))
        after = State(frozenset(), FluentMap({Atom("got", ("p",)): n + 1}))
        data.append(Transition(before, after, Atom("give", ("p",))))
    learner = OperatorLearner()
    learner.add_all(data)
    assert learner.domain().operator("give").numeric_precondition == ()
