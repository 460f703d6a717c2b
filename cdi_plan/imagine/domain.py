"""The imaginary domain ``sigma_im = ⟨E, F, S_im, O_im⟩`` that CDI plans in while it learns.

It starts from the known domain (entities ``E``: its types and constants; predicates ``F``) and
grows from a stream of transitions:

- a **failed** execution of a known operator constrains it (``(not (= ?l table))``, see
  :func:`~cdi_plan.learn.constrain`);
- **successful** transitions feed an effects-mode :class:`~cdi_plan.learn.OperatorLearner`;
  its operators join ``O_im`` under names that stay stable as learning goes on;
- a learned operator that is the same as a known one up to parameter renaming (preconditions,
  effects, exclusions) is **merged** into it, keeping the known name and the lowest cost;
- a learned operator whose effects are those the failed grounding should have had carries the
  failed grounding's exclusion too, until some transition achieves those effects: lifting must
  not re-enable, under a new name, the very grounding that failed;
- with ``prune`` on, dominated operators are dropped (:mod:`.pruning`);
- operator costs start at the known cost (learned: the fewest low-level steps seen) and are
  scaled by the θ rule (:mod:`.costs`) through :meth:`ImaginaryDomain.scale`.

:meth:`ImaginaryDomain.domain` returns the current ``sigma_im`` as a frozen :class:`Domain`
(rebuilt only after a change); :meth:`ImaginaryDomain.to_text` prints it as PDDL at any time.
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass, field, replace
from fractions import Fraction

from cdi_plan.domain import Domain, Operator, Signature, ground
from cdi_plan.exceptions import InputError, LearningError
from cdi_plan.imagine.hypotheses import (
    Hypothesis,
    candidate_literals,
    ground_atoms,
    hypothesis_operator,
    literal_holds,
    literal_name,
)
from cdi_plan.imagine.pruning import effect_matches, prune, shape, subsumes
from cdi_plan.io.pddl_names import NameMap
from cdi_plan.io.pddl_write import domain_to_text, write_domain
from cdi_plan.learn import LearnerConfig, OperatorLearner, constrain
from cdi_plan.model import Atom, Number, State, Transition, is_variable

__all__ = ["ImaginaryConfig", "ImaginaryDomain"]

_EFFECT_MEMORY = 200_000


def _learner_config() -> LearnerConfig:
    return LearnerConfig(
        mode="effects",
        negative_preconditions=True,
        precondition_objects=True,
        domain_name="learned",
    )


@dataclass(frozen=True, slots=True)
class ImaginaryConfig:
    """Options of :class:`ImaginaryDomain`."""

    learner: LearnerConfig = field(default_factory=_learner_config)
    """How operators are learned from transitions (effects mode: ``(s, s')`` pairs)."""
    prune: bool = True
    """Drop dominated operators."""
    name: str | None = None
    """The domain name (default: the known domain's, so its problems plan in ``sigma_im`` as
    they are)."""
    hypotheses: bool = True
    """For a known grounding that failed in a recorded state, offer the imagined repairs (the
    grounding with one more precondition that was false there: :mod:`.hypotheses`)."""
    hypothesis_cost: int = 1
    """What an untested hypothesis costs on top of its operator when its literal's predicate
    is one no known operator mentions (``locked``, ``light_on`` in ``pickplace``): what the
    known model ignores is the likelier cause of a novelty's failure."""
    modelled_hypothesis_cost: int = 10
    """The same for a literal over a predicate the known operators already use (``near``,
    ``gripper_open``): their failure would contradict the known model itself."""
    max_cost_factor: int = 1_000
    """The θ rule's product of factors on one operator stays within ``[1/m, m]``: thousands of
    episodes would otherwise drive costs to 1e16 and past what a planner reads."""


def _cost(op: Operator) -> Fraction:
    return Fraction(1 if op.cost is None else op.cost)


def _exact(value: Fraction) -> Number:
    return value.numerator if value.denominator == 1 else value


class ImaginaryDomain:
    """Build and update ``sigma_im`` from a known domain and a stream of transitions.

    :param known: the known domain ``sigma``.
    :param config: the options.
    :param object_types: the types of objects that are not domain constants (e.g. a problem's
        objects), so learned operators get typed parameters.
    """

    def __init__(
        self,
        known: Domain,
        config: ImaginaryConfig | None = None,
        object_types: Mapping[str, str] | None = None,
    ) -> None:
        self.known = known
        self.config = config or ImaginaryConfig()
        self.object_types = {**dict(known.constants), **dict(object_types or {})}
        self._learner = OperatorLearner(self.config.learner)
        self._learner.declare_objects(self.object_types)
        self._known_arity = {s.name: s.arity for s in known.predicates}
        self._modelled = {
            a.name
            for op in known.operators
            for a in op.precondition | op.negative_precondition | op.add | op.delete
        }
        self._failures: dict[Atom, int] = {}  # known grounding -> step of its last failure
        self._failure_states: dict[Atom, frozenset[Atom]] = {}  # -> facts where it failed
        self._refutations: dict[Atom, list[frozenset[Atom]]] = {}  # -> where it failed again
        self._resolutions: dict[Atom, frozenset[Atom]] = {}  # -> facts where it then worked
        self._origins: dict[str, str] = {}
        self._learned_failures: dict[Atom, int] = {}  # the same for learned operators
        self._achieved: dict[tuple[frozenset[Atom], frozenset[Atom]], int] = {}  # -> last step
        self._step = 0
        self._factors: dict[str, Fraction] = {}
        self._stable: dict[tuple[object, ...], list[tuple[Operator, str]]] = {}
        self._used_names = {op.name for op in known.operators}
        self._domain: Domain | None = None
        self._repairs: tuple[tuple[Hypothesis, Operator], ...] | None = None
        self.version = 0
        """Incremented at every change of ``sigma_im``."""

    # -- input ------------------------------------------------------------------------------

    def _changed(self) -> None:
        self._domain = self._repairs = None
        self.version += 1

    def fail(self, action: Atom, state: State | None = None) -> None:
        """Record that the grounding ``action`` of a known or learned operator failed.

        A known operator is constrained (see the module documentation); a learned one gets the
        grounding excluded until a later transition achieves its effects. With the failure
        state ``state`` (``s_f``) of a known grounding, ``sigma_im`` also offers the imagined
        repairs of :mod:`.hypotheses` until a transition achieves its effects. A later failure
        of the same grounding in another state *refutes*: only the repairs whose literal is
        false there too remain (testing a repair where it holds, as :mod:`cdi_rl.cdi` does,
        refutes it).

        :raises LearningError: ``sigma_im`` has no operator of that name and arity.
        """
        self._step += 1
        if action.name in self.known_names:
            constrain(self.known, action, self.object_types)  # validates; rebuilt later
            if state is not None and action not in self._failure_states:
                self._failure_states[action] = state.facts
                self._resolutions.pop(action, None)
            elif state is not None and state.facts != self._failure_states[action]:
                again = self._refutations.setdefault(action, [])
                if state.facts not in again:
                    again.append(state.facts)
                    self._changed()
            previous = self._failures.get(action)
            self._failures[action] = self._step
            if previous is not None and all(w < previous for w in self._achieved.values()):
                return  # the same failure again, nothing achieved since: no change
        else:
            op = next((o for o in self.domain().operators if o.name == action.name), None)
            if op is None or len(op.parameters) != action.arity:
                raise LearningError(
                    f"cannot record the failure of {action}: sigma_im has no operator "
                    f"{action.name!r} with {action.arity} parameter(s)"
                )
            self._learned_failures[action] = self._step
        self._changed()

    def forgive(self, action: Atom) -> None:
        """Undo :meth:`fail` for a grounding of a learned operator (no-op if not failed)."""
        if self._learned_failures.pop(action, None) is not None:
            self._changed()

    def observe(self, transition: Transition) -> None:
        """Add one transition: a failure constrains, a success is learned from.

        :raises InputError: a failed transition has no action, or an atom's arity contradicts
            the known domain.
        """
        if not transition.success:
            if transition.action is None:
                raise InputError("a failed transition needs the action that failed")
            self.fail(transition.action)
            return
        for state in (transition.state, transition.next_state):
            for atom in state.facts:
                arity = self._known_arity.get(atom.name)
                if arity is not None and arity != atom.arity:
                    raise InputError(
                        f"{atom} has {atom.arity} argument(s), but the known domain's "
                        f"predicate {atom.name!r} takes {arity}"
                    )
        before = self._learner.transitions - self._learner.unchanged
        self._resolve(transition)
        self._learner.add(transition)
        self._step += 1
        effect = (transition.added, transition.deleted)
        if effect in self._achieved or len(self._achieved) < _EFFECT_MEMORY:
            self._achieved[effect] = self._step
            if self._failures or self._learned_failures:
                self._changed()  # it may lift a carried exclusion
        if self._learner.transitions - self._learner.unchanged != before:
            self._changed()

    def _resolve(self, t: Transition) -> None:
        """Mark the recorded failures whose effects ``t`` achieves from a state that allows them."""
        for action in self._failure_states:
            if action in self._resolutions:
                continue
            op = self.known.operator(action.name)
            add, delete = self._ground_effect(op, action.args)
            if add <= t.added and delete <= t.deleted and op.applicable(t.state, action.args):
                self._resolutions[action] = t.state.facts
                self._changed()

    def observe_all(self, transitions: Iterable[Transition]) -> None:
        """Add several transitions."""
        for t in transitions:
            self.observe(t)

    def scale(self, operators: Iterable[str], factor: Number) -> None:
        """Multiply the cost of the named operators by ``factor`` (the θ rule's update).

        Names not in ``sigma_im`` are remembered and apply if the operator appears later.
        """
        f = Fraction(factor)
        if f <= 0:
            raise ValueError(f"a cost factor must be positive, not {factor}")
        top = Fraction(self.config.max_cost_factor)
        for name in set(operators):
            product = self._factors.get(name, Fraction(1)) * f
            self._factors[name] = min(max(product, 1 / top), top)
        self._changed()

    # -- output -----------------------------------------------------------------------------

    @property
    def failures(self) -> tuple[Atom, ...]:
        """Return the failed groundings of known operators, in order of first failure."""
        return tuple(self._failures)

    def origin(self, name: str) -> str:
        """Return the known operator that ``name`` stands for (itself unless a hypothesis)."""
        self.domain()
        return self._origins.get(name, name)

    def hypotheses(self) -> tuple[Hypothesis, ...]:
        """Return the repairs ``sigma_im`` offers now (see :mod:`cdi_plan.imagine.hypotheses`)."""
        return tuple(h for h, _ in self.hypothesis_operators())

    def hypothesis_operators(self) -> tuple[tuple[Hypothesis, Operator], ...]:
        """Return the repairs with their (parameterless) operators, unscaled."""
        if self._repairs is None:
            self._repairs = tuple(self._hypotheses(self._constrained_known()))
        return self._repairs

    def domain(self) -> Domain:
        """Return the current ``sigma_im``."""
        if self._domain is None:
            self._domain = self._build()
        return self._domain

    def to_text(self, names: NameMap | None = None) -> str:
        """Return ``sigma_im`` as canonical PDDL."""
        return domain_to_text(self.domain(), names)

    def write(self, path: str | os.PathLike[str], names: NameMap | None = None) -> NameMap:
        """Write ``sigma_im`` as PDDL (atomically); return the name map for problems."""
        return write_domain(path, self.domain(), names)

    # -- assembly ---------------------------------------------------------------------------

    def _constrained_known(self) -> Domain:
        domain = self.known
        for action in self._failures:
            domain = constrain(domain, action, self.object_types)
        return domain

    def _stable_name(self, op: Operator) -> str:
        bucket = self._stable.setdefault(shape(op), [])
        for seen, name in bucket:
            if next(effect_matches(seen, op), None) is not None:
                return name
        name, i = op.name, 1
        while name in self._used_names:
            i += 1
            name = f"{op.name}-{i}"
        self._used_names.add(name)
        bucket.append((op, name))
        return name

    @property
    def known_names(self) -> frozenset[str]:
        """Return the names of the known operators."""
        return frozenset(op.name for op in self.known.operators)

    def experienced(self, action: Atom) -> bool:
        """Return whether some transition achieved the ground effects of ``action``.

        A grounding of a learned operator that nothing ever achieved is the learner's
        generalisation ("enters any location"), not experience.
        """
        op = next((o for o in self.domain().operators if o.name == action.name), None)
        if op is None or len(op.parameters) != action.arity:
            return False
        add, delete = self._ground_effect(op, action.args)
        return self._achieved_since(add, delete, -1)

    def _achieved_since(self, add: frozenset[Atom], delete: frozenset[Atom], step: int) -> bool:
        """Return whether a transition after ``step`` added ``add`` and deleted ``delete``."""
        return any(
            when > step and add <= a and delete <= d for (a, d), when in self._achieved.items()
        )

    @staticmethod
    def _ground_effect(
        op: Operator, args: tuple[str, ...]
    ) -> tuple[frozenset[Atom], frozenset[Atom]]:
        b = op.binding(args)
        add = frozenset(ground(a, b) for a in op.add)
        return add, frozenset(ground(a, b) for a in op.delete) - add

    def _pending_exclusions(self, known: Domain) -> list[tuple[frozenset[Atom], frozenset[Atom]]]:
        """Return the ground effects of failed known groundings not achieved since they failed."""
        out = []
        for action, step in self._failures.items():
            add, delete = self._ground_effect(known.operator(action.name), action.args)
            if not self._achieved_since(add, delete, step):
                out.append((add, delete))
        return out

    def _learned(self, known: Domain) -> list[Operator]:
        learned = self._learner.domain()
        ops = [replace(op, name=self._stable_name(op)) for op in learned.operators]
        for add, delete in self._pending_exclusions(known):
            ops = [_carry_exclusion(op, add, delete) for op in ops]
        by_name = {op.name: i for i, op in enumerate(ops)}
        for action, step in self._learned_failures.items():
            i = by_name.get(action.name)
            if i is None or len(ops[i].parameters) != action.arity:
                continue
            add, delete = self._ground_effect(ops[i], action.args)
            if not self._achieved_since(add, delete, step):
                ops[i] = ops[i].exclude(action.args)
        return ops

    def _build(self) -> Domain:
        known = self._constrained_known()
        learned_domain = self._learner.domain()
        operators = list(known.operators)
        for op in self._learned(known):
            # the paper's merge: a learned operator with a known one's effects keeps the known
            # preconditions (the intersection) and the lower cost
            twin = next((i for i, k in enumerate(operators) if subsumes(k, op)), None)
            if twin is None:
                operators.append(op)
            elif _cost(op) < _cost(operators[twin]):
                operators[twin] = operators[twin].with_cost(op.cost)
        operators = [self._scaled(op) for op in operators]
        if self.config.prune:
            operators = list(prune(operators, keep_first=len(known.operators)))
        constants = dict(_merge_pairs(known.constants, learned_domain.constants))
        self._origins = {}
        for hyp, op in self.hypothesis_operators():
            if any(o.name == op.name for o in operators):
                continue
            operators.append(self._scaled(op))
            self._origins[op.name] = hyp.action.name
            for obj in op.constants():
                constants.setdefault(obj, self.object_types.get(obj, "object"))
        operators.sort(key=lambda o: o.name)  # canonical: the order PDDL printing uses
        return Domain(
            self.config.name or self.known.name,
            _merge_pairs(known.types, learned_domain.types),
            _merge_signatures(known.predicates, learned_domain.predicates),
            _merge_signatures(known.functions, learned_domain.functions),
            tuple(sorted(constants.items())),
            tuple(operators),
        )

    def _hypotheses(self, known: Domain) -> list[tuple[Hypothesis, Operator]]:
        """Return the hypotheses of the recorded failures with their operators.

        Before a failure is resolved: every candidate literal some learned operator achieves;
        after: the candidates that held where the grounding then worked (confirmed, at the
        operator's own cost).
        """
        if not self.config.hypotheses or not self._failure_states:
            return []
        learned = self._learned(known)
        reach = {(a.name, True) for op in learned for a in op.add}
        reach |= {(a.name, False) for op in learned for a in op.delete - op.add}
        vocabulary = list(ground_atoms(self.known, self.object_types))
        out: list[tuple[Hypothesis, Operator]] = []
        for action, failure in self._failure_states.items():
            op = self.known.operator(action.name)
            resolved = self._resolutions.get(action)
            if resolved is not None:
                reach_all = {(a.name, v) for a in vocabulary for v in (True, False)}
                literals = candidate_literals(op, action, failure, vocabulary, reach_all)
                literals = [lit for lit in literals if literal_holds(lit, resolved)]
            else:
                literals = candidate_literals(op, action, failure, vocabulary, reach)
            again = self._refutations.get(action, ())
            literals = [lit for lit in literals if not any(literal_holds(lit, s) for s in again)]
            for literal in literals:
                hyp = Hypothesis(action, literal, confirmed=resolved is not None)
                modelled = literal[0].name in self._modelled
                extra = (
                    0
                    if hyp.confirmed
                    else self.config.modelled_hypothesis_cost
                    if modelled
                    else self.config.hypothesis_cost
                )
                name = f"{op.name}-if-{literal_name(literal)}"
                out.append(
                    (hyp, hypothesis_operator(op, action, literal, name=name, extra_cost=extra))
                )
        return out

    def _scaled(self, op: Operator) -> Operator:
        factor = self._factors.get(op.name)
        if factor is None:
            return op
        return op.with_cost(_exact(_cost(op) * factor))


def _carry_exclusion(op: Operator, add: frozenset[Atom], delete: frozenset[Atom]) -> Operator:
    """Exclude in ``op`` every grounding whose effects are exactly ``add`` and ``delete``.

    Only an operator all of whose parameters occur in its effects can be constrained this way
    (an exclusion fixes every parameter); others are returned unchanged.
    """
    if len(op.add) != len(add) or len(op.delete - op.add) != len(delete):
        return op
    effect_vars = {t for a in op.add | op.delete for t in a.args if is_variable(t)}
    if effect_vars != set(op.variables):
        return op
    lifted = [(a, add) for a in sorted(op.add)] + [(a, delete) for a in sorted(op.delete - op.add)]
    for binding in _bindings(lifted, {}):
        grounding = tuple(binding[v] for v in op.variables)
        if {ground(a, binding) for a in op.add} == add and {
            ground(a, binding) for a in op.delete - op.add
        } == delete:
            op = op.exclude(grounding)
    return op


def _bindings(
    lifted: list[tuple[Atom, frozenset[Atom]]], binding: dict[str, str]
) -> Iterator[dict[str, str]]:
    """Yield the bindings that map each lifted atom onto some atom of its target set."""
    if not lifted:
        yield dict(binding)
        return
    (atom, targets), rest = lifted[0], lifted[1:]
    for target in targets:
        if target.name != atom.name or target.arity != atom.arity:
            continue
        extended = dict(binding)
        if all(_unify(t, g, extended) for t, g in zip(atom.args, target.args, strict=True)):
            yield from _bindings(rest, extended)


def _unify(term: str, obj: str, binding: dict[str, str]) -> bool:
    if not is_variable(term):
        return term == obj
    bound = binding.setdefault(term, obj)
    return bound == obj


def _merge_pairs(
    first: tuple[tuple[str, str], ...], second: tuple[tuple[str, str], ...]
) -> tuple[tuple[str, str], ...]:
    """Union of ``(name, type)`` pairs; a name in ``first`` keeps its entry."""
    out = dict(first)
    for name, typ in second:
        out.setdefault(name, typ)
    return tuple(sorted(out.items()))


def _merge_signatures(
    first: tuple[Signature, ...], second: tuple[Signature, ...]
) -> tuple[Signature, ...]:
    """Union of signatures; a symbol in ``first`` keeps its signature."""
    names = {s.name for s in first}
    return (*first, *sorted(s for s in second if s.name not in names))
