"""Random walks through PDDL problems, simulated with unified-planning's sequential simulator.

Each step picks an action uniformly at random among those applicable in the current state: the
groundings of every action are enumerated once per problem, and each step draws them in a random
order (a lazy Fisher-Yates shuffle) until one is applicable; groundings that a static precondition
rules out in the initial state are dropped first. The first applicable grounding of a
uniformly random permutation is uniform over the applicable groundings, and on average only
``n / (k + 1)`` of the ``n`` groundings are tested when ``k`` are applicable. (unified-planning's
own ``get_applicable_actions`` tests all of them every step and, in 1.3, crashes on some rovers
problems while grounding.)

A walk restarts from the initial state every ``episode_length`` steps and whenever no action is
applicable (a dead end). It yields the records of the transitions format (``docs/transitions.md``):
:func:`cdi_plan.io.transitions.transition_to_json` writes them, numbers exactly.
"""

from __future__ import annotations

import itertools
import os
import random
from collections.abc import Container, Iterator, Mapping, Sequence
from fractions import Fraction

import unified_planning.model as up_model
from unified_planning.engines.sequential_simulator import UPSequentialSimulator
from unified_planning.exceptions import UPInvalidActionError
from unified_planning.model.walkers import StateEvaluator

from cdi_plan.exceptions import InputError
from cdi_plan.io.transitions import Record
from cdi_plan.model import EMPTY_FLUENTS, Atom, FluentMap, Number, State, Transition
from cdi_plan.planning.up_reader import quiet_environment, read_problem

__all__ = ["MAX_GROUNDINGS", "random_walk"]

MAX_GROUNDINGS = 2_000_000
"""Problems with more action groundings than this are refused (the walk would be too slow)."""


def random_walk(
    domain: str | os.PathLike[str],
    problems: Sequence[str | os.PathLike[str]],
    n: int,
    *,
    seed: int = 0,
    episode_length: int = 50,
) -> Iterator[Record]:
    """Yield ``n`` random-walk transitions over ``problems``, one episode per problem in turn.

    Episode ``k`` walks problem ``k mod len(problems)``. A problem whose initial state has no
    applicable action is skipped from then on. Record ``i`` (from 1) is line ``i`` of the
    transitions file the walk makes: its state lists every true atom and every numeric fluent,
    its action is the grounding applied, its episode ``"0"``, ``"1"``, ...; the first record of
    an episode carries the type of every object (its most specific type), and ``cost`` is set
    when the problem defines action costs and the action's cost is positive.

    :param domain: the PDDL domain file.
    :param problems: one or more PDDL problem files of that domain.
    :param n: the number of transitions to yield (``>= 0``).
    :param seed: seed of the random choices; the same inputs and seed give the same walk.
    :param episode_length: the number of steps after which the walk resets (``>= 1``).
    :raises InputError: a file cannot be read, the simulator does not support the problem, or no
        problem has an applicable action in its initial state.
    """
    if n < 0 or episode_length < 1:
        raise InputError(f"need n >= 0 and episode_length >= 1, got {n} and {episode_length}")
    if not problems:
        raise InputError("no problem file given")
    if n == 0:
        return
    sims = [_ProblemSim(domain, p) for p in problems]
    rng = random.Random(seed)
    live = list(range(len(sims)))
    produced, episode = 0, 0
    while produced < n:
        if not live:
            raise InputError("no action is applicable in the initial state", sims[0].path)
        index = live[episode % len(live)]
        steps = 0
        for transition, objects in sims[index].episode(
            rng, str(episode), min(episode_length, n - produced)
        ):
            steps += 1
            yield Record(produced + steps, transition, objects)
        if steps == 0:
            live.remove(index)
            continue
        produced += steps
        episode += 1


class _ProblemSim:
    """A parsed problem with its simulator, groundings and fluent names."""

    def __init__(self, domain: str | os.PathLike[str], problem: str | os.PathLike[str]) -> None:
        self.path = str(problem)
        self.problem = read_problem(domain, problem, quiet_environment())
        _check_supported(self.problem, str(domain), self.path)
        self.sim = UPSequentialSimulator(self.problem)
        self.evaluator = StateEvaluator(self.problem)
        self.groundings = _groundings(self.problem, self.path)
        self.literals = {a: _simple_literals(a, None) for a in self.problem.actions}
        self.objects = {o.name: _type_name(o.type) for o in self.problem.all_objects}
        self.costs = _action_costs(self.problem)
        self.fluents = _fluent_keys(self.problem, self.path)

    def episode(
        self, rng: random.Random, episode: str, length: int
    ) -> Iterator[tuple[Transition, Mapping[str, str]]]:
        """Yield up to ``length`` transitions from the initial state (fewer at a dead end).

        Each comes with the object types, given on the first transition of the episode only.
        """
        state = self.sim.get_initial_state()
        values = self.snapshot(state)
        for step in range(length):
            chosen = self._step(rng, state, values)
            if chosen is None:
                return
            action, params, next_state = chosen
            next_values = self.snapshot(next_state)
            transition = Transition(
                values,
                next_values,
                _atom(action.name, params),
                self._cost(action, params, state),
                episode,
            )
            yield transition, (self.objects if step == 0 else {})
            state, values = next_state, next_values

    def _step(
        self, rng: random.Random, state: up_model.State, values: State
    ) -> tuple[up_model.Action, tuple[up_model.FNode, ...], up_model.State] | None:
        """Apply a uniformly random applicable grounding; return it and the next state.

        Groundings are drawn without replacement. A grounding failing one of its action's simple
        boolean precondition literals in ``values`` is skipped (a necessary condition, checked in
        Python); the simulator's ``apply`` decides the rest and returns ``None`` when the grounding
        is not applicable.
        """
        ground = self.groundings
        for j in range(len(ground)):
            r = rng.randrange(j, len(ground))
            ground[j], ground[r] = ground[r], ground[j]
            action, params, names = ground[j]
            if not all(_literal_holds(lit, names, values.facts) for lit in self.literals[action]):
                continue
            try:
                next_state = self.sim.apply(state, action, params)
            except UPInvalidActionError:  # the grounding simplifies to an invalid action
                next_state = None
            if next_state is not None:
                return action, params, next_state
        return None

    def snapshot(self, state: up_model.State) -> State:
        """Return the true atoms and the numeric values of ``state``."""
        facts: list[Atom] = []
        numbers: dict[Atom, Number] = {}
        for atom, fluent in self.fluents:
            value = state.get_value(fluent)
            if value.is_bool_constant():
                if value.bool_constant_value():
                    facts.append(atom)
            else:
                numbers[atom] = _number(value.constant_value())
        return State(frozenset(facts), FluentMap(numbers) if numbers else EMPTY_FLUENTS)

    def _cost(
        self, action: up_model.Action, params: tuple[up_model.FNode, ...], state: up_model.State
    ) -> Number | None:
        expr = self.costs.get(action)
        if expr is None:
            return None
        ground = expr.substitute(dict(zip(action.parameters, params, strict=True)))
        value = _number(self.evaluator.evaluate(ground, state).constant_value())
        return value if value > 0 else None


def _check_supported(problem: up_model.Problem, domain: str, path: str) -> None:
    kind = problem.kind
    if kind.has_undefined_initial_numeric():
        missing = _undefined_numeric(problem)
        raise InputError(
            f"numeric fluent {missing} has no initial value; the simulator needs every numeric "
            "fluent set in :init",
            path,
        )
    supported = UPSequentialSimulator.supported_kind()
    unsupported = sorted(set(kind.features) - set(supported.features))
    if unsupported:
        names = ", ".join(f.lower() for f in unsupported)
        raise InputError(f"the simulator does not support these PDDL features: {names}", domain)


def _undefined_numeric(problem: up_model.Problem) -> str:
    explicit = problem.explicit_initial_values
    for fluent in problem.fluents:
        if fluent.type.is_bool_type():
            continue
        for exp in _fluent_exps(problem, fluent):
            if exp not in explicit:
                return str(_atom(fluent.name, exp.args))
    return "?"


def _fluent_exps(problem: up_model.Problem, fluent: up_model.Fluent) -> Iterator[up_model.FNode]:
    em = problem.environment.expression_manager
    domains = [list(problem.objects(p.type)) for p in fluent.signature]
    for combo in itertools.product(*domains):
        yield em.FluentExp(fluent, [em.ObjectExp(o) for o in combo])


def _fluent_keys(problem: up_model.Problem, path: str) -> list[tuple[Atom, up_model.FNode]]:
    keys = []
    for fluent in problem.fluents:
        if not (fluent.type.is_bool_type() or fluent.type.is_int_type()):
            if not fluent.type.is_real_type():
                raise InputError(f"fluent {fluent.name} has unsupported type {fluent.type}", path)
        for exp in _fluent_exps(problem, fluent):
            keys.append((_atom(fluent.name, exp.args), exp))
    keys.sort(key=lambda kv: kv[0])
    return keys


_Grounding = tuple[up_model.Action, tuple[up_model.FNode, ...], tuple[str, ...]]


def _groundings(problem: up_model.Problem, path: str) -> list[_Grounding]:
    """Return every grounding of every action that its static preconditions do not rule out.

    A static fluent is one no action changes, so a grounding that violates a static literal in
    the initial state is never applicable: dropping it changes no walk, only its speed.
    """
    em = problem.environment.expression_manager
    static_true = _static_true_atoms(problem)
    total = 0
    per_action = []
    for action in problem.actions:
        domains = [list(problem.objects(p.type)) for p in action.parameters]
        count = 1
        for d in domains:
            count *= len(d)
        total += count
        per_action.append((action, domains, _simple_literals(action, _static_fluents(problem))))
    if total > MAX_GROUNDINGS:
        raise InputError(
            f"{total} action groundings, more than the {MAX_GROUNDINGS} supported", path
        )
    out = []
    for action, domains, literals in per_action:
        for combo in itertools.product(*domains):
            names = tuple(str(o.name) for o in combo)
            if all(_literal_holds(lit, names, static_true) for lit in literals):
                out.append((action, tuple(em.ObjectExp(o) for o in combo), names))
    return out


_Term = int | str  # a parameter's index or an object's name
_Literal = tuple[bool, str, tuple[_Term, ...]]  # (positive, fluent name or "=", terms)


def _static_fluents(problem: up_model.Problem) -> set[up_model.Fluent]:
    changed = {e.fluent.fluent() for a in problem.actions for e in a.effects}
    return {f for f in problem.fluents if f.type.is_bool_type() and f not in changed}


def _static_true_atoms(problem: up_model.Problem) -> set[Atom]:
    static = _static_fluents(problem)
    return {
        _atom(exp.fluent().name, exp.args)
        for exp, value in problem.initial_values.items()
        if exp.fluent() in static and value.is_true()
    }


def _simple_literals(action: up_model.Action, only: set[up_model.Fluent] | None) -> list[_Literal]:
    """Return the precondition conjuncts of ``action`` that are boolean literals or equalities.

    :param only: keep only literals of these fluents (equalities are always kept); all if ``None``.
    """
    if not isinstance(action, up_model.InstantaneousAction):
        return []
    index = {p.name: i for i, p in enumerate(action.parameters)}
    literals = []
    for cond in _conjuncts(action.preconditions):
        positive = not cond.is_not()
        atom = cond if positive else cond.arg(0)
        if atom.is_fluent_exp() and atom.fluent().type.is_bool_type():
            if only is not None and atom.fluent() not in only:
                continue
            name = str(atom.fluent().name)
        elif atom.is_equals() and all(a.type.is_user_type() for a in atom.args):
            name = "="
        else:
            continue
        terms = [_term(a, index) for a in atom.args]
        if None not in terms:
            literals.append((positive, name, tuple(t for t in terms if t is not None)))
    return literals


def _conjuncts(conditions: Sequence[up_model.FNode]) -> Iterator[up_model.FNode]:
    for cond in conditions:
        if cond.is_and():
            yield from _conjuncts(cond.args)
        else:
            yield cond


def _term(arg: up_model.FNode, index: Mapping[str, int]) -> _Term | None:
    if arg.is_parameter_exp():
        return index[arg.parameter().name]
    if arg.is_object_exp():
        return str(arg.object().name)
    return None


def _literal_holds(literal: _Literal, names: Sequence[str], true_atoms: Container[Atom]) -> bool:
    positive, name, terms = literal
    args = tuple(names[t] if isinstance(t, int) else t for t in terms)
    if name == "=":
        return (args[0] == args[1]) == positive
    return (Atom(name, args) in true_atoms) == positive


def _action_costs(problem: up_model.Problem) -> dict[up_model.Action, up_model.FNode]:
    for metric in problem.quality_metrics:
        if isinstance(metric, up_model.metrics.MinimizeActionCosts):
            costs = {}
            for action in problem.actions:
                expr = metric.get_action_cost(action)
                if expr is not None:
                    costs[action] = expr
            return costs
    return {}


def _atom(name: str, args: Sequence[up_model.FNode]) -> Atom:
    return Atom(name, tuple(str(a.object().name) for a in args))


def _type_name(t: up_model.Type) -> str:
    return str(t.name) if t.is_user_type() else "object"


def _number(value: object) -> Number:
    if isinstance(value, bool) or not isinstance(value, (int, Fraction)):
        raise TypeError(f"not an exact number: {value!r}")
    if isinstance(value, Fraction) and value.denominator == 1:
        return value.numerator
    return value
