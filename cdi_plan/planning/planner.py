"""Plan on in-memory :class:`Domain` and :class:`Problem` values: ``plan(domain, problem)``.

Engines:

- ``enhsp`` (default, satisficing: greedy best-first on h-add), ``enhsp-opt`` (cost-optimal:
  A* on h-max), ``enhsp-blind``: the ENHSP jar of ``up-enhsp`` run directly on Java
  (:mod:`cdi_plan.planning.enhsp`);
- ``up:NAME`` or any other ``NAME``: the unified-planning engine of that name
  (:mod:`cdi_plan.planning.up_adapter`), e.g. ``up:enhsp`` or ``pyperplan``.

The engine's plan is mapped back to our names, validated against the domain and the problem,
and its states computed from the domain's effects (:mod:`cdi_plan.planning.validate`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from cdi_plan.domain import Domain, ground
from cdi_plan.io.pddl_check import check_problem
from cdi_plan.io.pddl_names import NameMap
from cdi_plan.io.pddl_write import domain_to_text, problem_to_text
from cdi_plan.model import Atom
from cdi_plan.planning.cache import PlanCache
from cdi_plan.planning.enhsp import ENHSP_SEARCH, RawAnswer, run_enhsp
from cdi_plan.planning.result import PlanResult, PlanStatus
from cdi_plan.planning.validate import InvalidPlanError, plan_cost, simulate
from cdi_plan.problem import Problem

__all__ = [
    "DIRECT_ENGINES",
    "Encoding",
    "Planner",
    "PlannerConfig",
    "encode",
    "plan",
    "result_from_answer",
]

DIRECT_ENGINES = tuple(sorted(ENHSP_SEARCH))
"""The engines run without unified-planning."""


@dataclass(frozen=True, slots=True)
class PlannerConfig:
    """Options of :class:`Planner`."""

    engine: str = "enhsp"
    """The engine (see the module documentation)."""
    timeout: float | None = 60.0
    """Wall-clock seconds per engine call, JVM start included; ``None``: no limit."""
    check: bool = True
    """Check that the problem fits the domain before an engine call (types, predicates,
    objects)."""
    jvm_options: tuple[str, ...] = ()
    """Options for ``java`` when running ENHSP directly, e.g. ``("-XX:TieredStopAtLevel=1",)``
    (client compiler only: small solves start faster; see docs/planning.md). They do not change
    the plan, so they are not part of the cache key."""


@dataclass(frozen=True, slots=True)
class Encoding:
    """The PDDL texts sent to an engine and the way back from its names to ours.

    :ivar domain_text: the domain as canonical PDDL.
    :ivar problem_text: the problem as canonical PDDL.
    :ivar actions: printed operator name -> our operator name.
    :ivar objects: printed object name -> our object name.
    """

    domain_text: str
    problem_text: str
    actions: dict[str, str] = field(default_factory=dict)
    objects: dict[str, str] = field(default_factory=dict)

    def decode(self, action: Atom) -> Atom:
        """Return the engine's printed action in our names (unknown names are kept)."""
        name = self.actions.get(action.name, action.name)
        return Atom(name, tuple(self.objects.get(a, a) for a in action.args))


def encode(domain: Domain, problem: Problem) -> Encoding:
    """Print ``domain`` and ``problem`` with one shared name map, and remember its inverse."""
    names = NameMap()
    domain_text = domain_to_text(domain, names)
    problem_text = problem_to_text(problem, domain, names)
    actions = {names("action", op.name): op.name for op in domain.operators}
    objects = {names("object", o): o for o, _ in (*domain.constants, *problem.objects)}
    return Encoding(domain_text, problem_text, actions, objects)


def _run(config: PlannerConfig, enc: Encoding) -> RawAnswer:
    engine, timeout = config.engine, config.timeout
    if engine in ENHSP_SEARCH:
        return run_enhsp(engine, enc.domain_text, enc.problem_text, timeout, config.jvm_options)
    from cdi_plan.planning.up_adapter import run_up

    return run_up(engine.removeprefix("up:"), enc.domain_text, enc.problem_text, timeout)


def _result(
    domain: Domain, problem: Problem, engine: str, enc: Encoding, raw: RawAnswer
) -> PlanResult:
    if raw.status is not PlanStatus.FOUND:
        return PlanResult(raw.status, engine=engine, time=raw.seconds, message=raw.message)
    steps = tuple(enc.decode(a) for a in raw.actions)
    try:
        states = simulate(domain, problem, steps)
    except InvalidPlanError as e:
        return PlanResult(
            PlanStatus.ERROR,
            engine=engine,
            time=raw.seconds,
            message=f"{engine} returned a plan that is invalid in the domain: {e}",
        )
    return PlanResult(
        PlanStatus.FOUND, steps, states, plan_cost(domain, steps), engine, raw.seconds
    )


def result_from_answer(
    domain: Domain, problem: Problem, engine: str, raw: RawAnswer
) -> PlanResult | None:
    """Turn an engine's answer on the user's own files into a validated result.

    The files' names are matched case-insensitively with ours. ``None`` when the answer cannot
    be used (the engine failed to read the files, or its plan does not replay here): plan on
    the printed files instead.
    """
    if raw.status is PlanStatus.ERROR:
        return None
    actions = {op.name.lower(): op.name for op in domain.operators}
    objects = {o.lower(): o for o, _ in (*domain.constants, *problem.objects)}
    result = _result(domain, problem, engine, Encoding("", "", actions, objects), raw)
    return None if result.status is PlanStatus.ERROR else result


class Planner:
    """A configured engine with an optional plan cache.

    :param config: the options (defaults: ``enhsp``, 60 s).
    :param cache: the cache to use; ``None`` for none. Share one between planners freely: the
        engine is part of the key.
    """

    def __init__(self, config: PlannerConfig | None = None, cache: PlanCache | None = None) -> None:
        self.config = config or PlannerConfig()
        self.cache = cache

    def plan(self, domain: Domain, problem: Problem) -> PlanResult:
        """Plan for ``problem`` in ``domain``.

        Unsolvable, timeout and engine errors are results; see :class:`PlanStatus`.

        :raises InputError: the problem does not fit the domain (with ``check``).
        :raises PlanningError: the engine, Java or unified-planning is missing.
        """
        engine = self.config.engine
        if self.cache is not None:
            hit = self.cache.get(engine, domain, problem)
            if hit is not None:
                return hit
        if self.config.check:
            check_problem(problem, domain)
        if problem.goal.satisfied(problem.init):
            result = PlanResult(
                PlanStatus.FOUND,
                (),
                (),
                0,
                engine,
                0.0,
                message="the initial state satisfies the goal",
            )
        else:
            result = self._solve(domain, problem)
        if self.cache is not None:
            self.cache.put(engine, domain, problem, result)
        return result

    def _solve(self, domain: Domain, problem: Problem, retries: int = 16) -> PlanResult:
        """Run the engine; rule out groundings it reads against PDDL, and run it again.

        A grounding that adds and deletes the same atom (``reach_drop(g, o, bin, bin)``) keeps
        the atom in PDDL (delete, then add), but ENHSP applies the delete last. When the
        engine's plan does not replay here because of such a step, that grounding is excluded
        (it changes nothing on that atom anyway) and the engine is asked again.
        """
        engine = self.config.engine
        current = domain
        for _ in range(retries):
            enc = encode(current, problem)
            raw = _run(self.config, enc)
            result = _result(domain, problem, engine, enc, raw)
            if result.status is not PlanStatus.ERROR or raw.status is not PlanStatus.FOUND:
                return result
            steps = [enc.decode(a) for a in raw.actions]
            bad = next((a for a in steps if _colliding(current, a)), None)
            if bad is None:
                return result
            current = _excluding(current, bad)
        return result


def _colliding(domain: Domain, action: Atom) -> bool:
    """Return whether a grounding adds and deletes the same atom (``reach(?a, ?a)``)."""
    try:
        op = domain.operator(action.name)
    except KeyError:
        return False
    if len(op.parameters) != action.arity:
        return False
    b = op.binding(action.args)
    return bool({ground(a, b) for a in op.add} & {ground(d, b) for d in op.delete})


def _excluding(domain: Domain, action: Atom) -> Domain:
    return domain.with_operators(
        o.exclude(action.args) if o.name == action.name else o for o in domain.operators
    )


def plan(
    domain: Domain,
    problem: Problem,
    *,
    engine: str = "enhsp",
    timeout: float | None = 60.0,
    cache: PlanCache | None = None,
    jvm_options: tuple[str, ...] = (),
) -> PlanResult:
    """Plan for ``problem`` in ``domain`` with ``engine``; see :meth:`Planner.plan`."""
    config = PlannerConfig(engine, timeout, jvm_options=jvm_options)
    return Planner(config, cache).plan(domain, problem)
