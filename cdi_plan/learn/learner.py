"""The incremental lifted operator learner (pure: no I/O).

Two modes, chosen per transition (``auto``: labelled when the transition names its action):

- **labelled** (SAM-style safe lifting): one operator per action name, parameters from the
  action's arguments;
- **effects** (the CDI setting, unlabelled ``(s, s')`` pairs): one operator per distinct lifted
  effect; operators with identical effects are merged (preconditions intersected, lowest cost
  kept).

Failed executions (``success=False``) rule out their grounding in the lifted operator; a later
success of that grounding adds a grounded operator with the preconditions experienced.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import replace
from fractions import Fraction

from cdi_plan.domain import OBJECT, Domain, Operator, Signature, substitute
from cdi_plan.exceptions import InputError
from cdi_plan.learn.accumulators import Accumulator
from cdi_plan.learn.codec import AtomIndex
from cdi_plan.learn.constraints import constrain
from cdi_plan.learn.context import EQUAL, Context, equality_condition, is_equality
from cdi_plan.learn.evidence import Evidence
from cdi_plan.learn.implied import distinct_pairs, implied_atoms
from cdi_plan.learn.kinds import Kinds, compatible, kinds_of, merged
from cdi_plan.learn.learner_config import LearnerConfig, Mode
from cdi_plan.learn.lifting import CanonicalEffect, canonical_effect, numeric_changes
from cdi_plan.learn.naming import effect_names, readable_variables
from cdi_plan.learn.numeric_rows import NumericModel
from cdi_plan.learn.report import LearningReport, OperatorReport
from cdi_plan.learn.shared import SharedObjects, SharedPreconditions
from cdi_plan.learn.unseen import relational, unseen_bounds
from cdi_plan.learn.vocabulary import Vocabulary
from cdi_plan.model import Atom, Transition, is_variable

__all__ = ["LearnerConfig", "Mode", "OperatorLearner"]

_CACHE_LIMIT = 100_000


class OperatorLearner:
    """Learn a lifted STRIPS domain from transitions added one at a time."""

    def __init__(self, config: LearnerConfig | None = None) -> None:
        self.config = config or LearnerConfig()
        self.vocabulary = Vocabulary()
        self._arities: dict[str, int] = {}  # predicate -> arity, shared with accumulators
        self._precondition_objects: set[str] = set()  # shared with accumulators
        self._action_arities: dict[str, int] = {}
        self._index = AtomIndex()
        self._shared = SharedObjects(self.vocabulary.object_types)
        self._negatives = self.config.negative_preconditions or self.config.negative_guards
        self._changed: set[str] = set()  # predicates some transition changes
        self._evidence = Evidence()
        self._numeric_cache: dict[int, tuple[tuple[object, ...], NumericModel]] = {}
        self._labelled: dict[str, Accumulator] = {}
        self._effects: dict[CanonicalEffect, list[Accumulator]] = {}  # one per kind of objects
        self._kinds: dict[int, Kinds] = {}  # id(accumulator) -> its objects' kinds
        self._grounded: dict[Atom, Accumulator] = {}
        self._failures: dict[Atom, int] = {}
        self._effect_cache: dict[
            tuple[frozenset[Atom], frozenset[Atom]], tuple[CanonicalEffect, tuple[str, ...]]
        ] = {}
        self.transitions = 0
        self.failed = 0
        self.unchanged = 0
        self._domain: Domain | None = None  # domain() until the next input
        self._ops: list[tuple[Operator, Accumulator]] | None = None  # the same for operators

    # -- input ------------------------------------------------------------------------------

    def declare_objects(self, objects: Mapping[str, str]) -> None:
        """Record object types (``{"can": "object", "table": "location"}``)."""
        self._domain = self._ops = None
        self.vocabulary.declare_objects(objects)
        self._shared.declare(objects)
        if self.config.precondition_objects and not set(objects) <= self._precondition_objects:
            self._precondition_objects.update(objects)
            for acc in self._accumulators():
                acc.recompute()

    def add_all(self, transitions: Iterable[Transition]) -> None:
        """Add several transitions."""
        for t in transitions:
            self.add(t)

    def add(self, t: Transition) -> None:
        """Add one transition.

        :raises InputError: it conflicts with earlier data or lacks what the mode needs.
        """
        self._domain = self._ops = None
        self._observe_states(t)
        self.transitions += 1
        if not t.success:
            self._add_failure(t)
            return
        labelled = self.config.mode == "labelled" or (
            self.config.mode == "auto" and t.action is not None
        )
        if labelled:
            self._add_labelled(t)
        else:
            self._add_effects(t)

    def _observe_states(self, t: Transition) -> None:
        if t.success:
            changed = self._changed
            for atom in t.state.facts ^ t.next_state.facts:
                if atom.name not in changed:
                    changed.add(atom.name)
        fresh: dict[str, int] = {}
        for s in (t.state, t.next_state):
            for atom in self.vocabulary.observe(s):
                fresh[atom.name] = atom.arity
        if fresh:
            if self._negatives:
                for acc in self._accumulators():
                    acc.seed_negative(fresh)
            self._arities.update(fresh)
        if self.config.constants:
            version = self._shared.version
            self._shared.observe(t.episode, t.state, t.next_state)
            if version != self._shared.version:
                for acc in self._accumulators():
                    acc.replay_shared()

    def _add_failure(self, t: Transition) -> None:
        if t.action is None:
            raise InputError("a failed transition ('success': false) needs its 'action'")
        self.failed += 1
        self._check_arity(t.action)
        self._evidence.failure(t.action, t.state)
        self._failures[t.action] = self._failures.get(t.action, 0) + 1
        grounded = self._grounded.get(t.action)
        if grounded is not None and grounded.precondition() <= t.state.facts:
            del self._grounded[t.action]  # its experienced preconditions were not enough

    def _check_arity(self, action: Atom) -> None:
        arity = self._action_arities.setdefault(action.name, action.arity)
        if arity != action.arity:
            raise InputError(
                f"action {action} has {action.arity} argument(s) but {action.name!r} had "
                f"{arity} earlier"
            )

    def _add_labelled(self, t: Transition) -> None:
        action = t.action
        if action is None:
            raise InputError("'action' is missing: labelled mode needs it on every transition")
        self._check_arity(action)
        _check_defined(t)
        acc = self._labelled.get(action.name)
        if acc is None:
            acc = self._new(action.name, action.arity)
            self._labelled[action.name] = acc
        acc.observe(action.args, t.state, t.next_state, t.cost)
        self._evidence.observe(t, id(acc), action.args)
        if action in self._failures and action.args:
            grounded = self._grounded.get(action)
            if grounded is None:
                grounded = self._new(action.name, 0, all_constants=True)
                self._grounded[action] = grounded
            grounded.observe((), t.state, t.next_state, t.cost)

    def _add_effects(self, t: Transition) -> None:
        added, deleted = t.added | numeric_changes(t), t.deleted
        if not added and not deleted:
            self.unchanged += 1
            return
        key = (added, deleted)
        cached = self._effect_cache.get(key)
        if cached is None:
            cached = canonical_effect(added, deleted, self.vocabulary.object_types)
            if len(self._effect_cache) < _CACHE_LIMIT:
                self._effect_cache[key] = cached
        effect, order = cached
        kinds: Kinds = frozenset()
        if self.config.split_kinds:
            kinds = kinds_of(order, t.state, lambda name: name not in self._changed)
        variants = self._effects.setdefault(effect, [])
        acc = next((a for a in variants if compatible(self._kinds[id(a)], kinds)), None)
        if acc is None:
            acc = self._new("", len(order))
            if self.config.context_depth > 0:
                acc.context = Context(len(order), depth=self.config.context_depth)
            variants.append(acc)
        else:
            kinds = merged(self._kinds[id(acc)], kinds)
        self._kinds[id(acc)] = kinds
        acc.observe(order, t.state, t.next_state, t.cost)
        self._evidence.observe(t, id(acc), order)

    def _new(self, name: str, arity: int, all_constants: bool = False) -> Accumulator:
        return Accumulator(
            name,
            arity,
            predicates=self._arities,
            index=self._index,
            negative=self._negatives and not all_constants,
            all_constants=all_constants,
            precondition_objects=self._precondition_objects,
            shared=SharedPreconditions(self._shared)
            if self.config.constants and not all_constants
            else None,
        )

    def _accumulators(self) -> list[Accumulator]:
        variants = [a for accs in self._effects.values() for a in accs]
        return [*self._labelled.values(), *variants, *self._grounded.values()]

    # -- output -----------------------------------------------------------------------------

    def domain(self) -> Domain:
        """Return the domain learned so far (computed once per change of the data)."""
        if self._domain is None:
            self._domain = self._learn()
        return self._domain

    def _learn(self) -> Domain:
        ops = self._learned_operators()
        domain = Domain(
            self.config.domain_name,
            predicates=_untyped(self.vocabulary.predicates()),
            functions=self.vocabulary.functions(),
            operators=tuple(op for op, _ in ops),
        )
        for action in sorted(self._failures):
            if action.args and action.name in self._labelled:
                domain = constrain(domain, action, self.vocabulary.object_types)
        constants = dict(domain.constants)
        for op in domain.operators:
            for c in op.constants():
                constants.setdefault(c, self.vocabulary.type_of(c))
        if self.config.constants and self._shared.several_problems():
            # every problem has them: a problem written for the true domain may use one
            # without declaring it (woodworking's colourfragments, a constant there)
            for c in sorted(self._shared.objects):
                constants.setdefault(c, self.vocabulary.type_of(c))
        types = tuple((t, OBJECT) for t in sorted(self.vocabulary.types()))
        return Domain(
            domain.name,
            types,
            domain.predicates,
            domain.functions,
            tuple(sorted(constants.items())),
            domain.operators,
        )

    def _learned_operators(self) -> list[tuple[Operator, Accumulator]]:
        """Return the operators with their accumulators (computed once per change of the data)."""
        if self._ops is None:
            self._ops = self._operators()
        return self._ops

    def _operators(self) -> list[tuple[Operator, Accumulator]]:
        named: list[tuple[str, Accumulator]] = [
            (name, acc) for name, acc in sorted(self._labelled.items())
        ]
        named += [("_".join((a.name, *a.args)), acc) for a, acc in sorted(self._grounded.items())]
        effects = [
            (effect, acc)
            for effect, accs in sorted(
                self._effects.items(), key=lambda kv: _effect_sort_key(kv[0])
            )
            for acc in accs
        ]
        for name, (_, acc) in zip(effect_names([e for e, _ in effects]), effects, strict=True):
            named.append((name, acc))
        signatures = {s.name: s.types for s in self.vocabulary.predicates()}
        models = {id(acc): self._numeric(acc) for _, acc in named}
        numeric = [m for m in models.values() if m.conditions or m.effects]
        guarded = relational(numeric, self._evidence.varying()) if numeric else set()
        ops = [
            (self._operator(name, acc, signatures, models[id(acc)], guarded), acc)
            for name, acc in named
        ]
        grounded = {id(acc): action for action, acc in self._grounded.items()}
        return [
            (self._with_failure_negatives(op, grounded[id(acc)], acc), acc)
            if id(acc) in grounded
            else (op, acc)
            for op, acc in ops
        ]

    def _with_failure_negatives(self, op: Operator, action: Atom, acc: Accumulator) -> Operator:
        """Add the atoms that held where ``action`` failed, never where it succeeded.

        They become negative preconditions of its grounded operator (``(not (locked door))``).
        """
        failed: set[Atom] = set()
        for args, state in self._evidence.failures.get(action.name, []):
            if args == action.args:
                failed |= state.facts
        succeeded: set[Atom] = set()
        for _, pre, _ in acc.observations:
            succeeded |= self._index.decode(pre)
        negatives = frozenset(failed - succeeded)
        return replace(op, negative_precondition=op.negative_precondition | negatives)

    def _operator(
        self,
        name: str,
        acc: Accumulator,
        signatures: Mapping[str, tuple[str, ...]],
        numeric: NumericModel,
        guarded: set[str],
    ) -> Operator:
        types = [self.vocabulary.join(objs) for objs in acc.param_objects]
        context: set[Atom] = set()
        own = acc.precondition()
        if acc.context is not None:
            variables, context = acc.context.preconditions(self._moves, own, acc.pre_states)
            types += [self.vocabulary.join(acc.context.objects[v]) for v in variables]
            position = {v: f"?{acc.arity + i}" for i, v in enumerate(variables)}
            context = {substitute(a, position) for a in context}
        rename = readable_variables(types)
        params = tuple((rename[f"?{i}"], t) for i, t in enumerate(types))
        equal = tuple(equality_condition(a).substitute(rename) for a in context if is_equality(a))
        context = {a for a in context if not is_equality(a)}
        informative = self._informative(own | context)
        pre = {substitute(a, rename) for a in self._one_orientation(informative)}
        add, delete = acc.effects()
        candidates = frozenset(
            a for a in acc.negative_precondition() if self._typed(a, types, signatures)
        )
        if not self.config.negative_preconditions:
            need = self.config.min_evidence
            candidates = self._evidence.negative_guards(acc, candidates, need)
        neg = {substitute(a, rename) for a in candidates}
        distinct: frozenset[tuple[str, str]] = frozenset()
        labelled = self._labelled.get(name) is acc  # the data-wide rules (learn/implied.py)
        if self.config.implied and labelled:
            pre -= implied_atoms(pre, self._changed.__contains__, self._evidence)
        if self.config.inequalities and labelled:
            v = [rename[f"?{i}"] for i in range(acc.arity)]
            distinct = distinct_pairs(v, acc.param_objects, acc.equal_positions, self.vocabulary,
                                      pre, neg, self._evidence.satisfiable)  # fmt: skip
        unseen = unseen_bounds(acc, numeric, self.config.unseen_bounds, guarded, self._evidence)
        return Operator(
            name,
            params,
            frozenset(pre),
            frozenset(neg),
            frozenset(substitute(a, rename) for a in add),
            frozenset(substitute(a, rename) for a in delete),
            acc.costs.minimum,
            numeric_precondition=tuple(c.substitute(rename) for c in (*numeric.conditions, *unseen))
            + equal,
            numeric_effect=tuple(e.substitute(rename) for e in numeric.effects),
            distinct=distinct,
        )

    def _moves(self, name: str) -> bool:
        """Return whether some transition changes predicate or equality pseudo-atom ``name``.

        An equality pseudo-atom (:data:`~cdi_plan.learn.context.EQUAL`) changes with its function.
        """
        if name.startswith(EQUAL):
            return name[len(EQUAL) :] in self._evidence.dynamic
        return name in self._changed

    def _informative(self, atoms: frozenset[Atom] | set[Atom]) -> set[Atom]:
        """Drop the ground atoms over objects that were true in every state seen: they say nothing.

        (Woodworking's ``(grind-treatment-change untreated untreated)``, a fact of every
        problem, next to the preconditions that name ``untreated`` as a constant.) Nullary
        atoms stay: ``(light_on)`` may be the very thing a novelty changes.
        """
        always = self.vocabulary.always or frozenset()
        return {a for a in atoms if not a.args or a not in always}

    def _one_orientation(self, atoms: frozenset[Atom] | set[Atom]) -> set[Atom]:
        """Drop ``(p ?b ?a)`` next to ``(p ?a ?b)`` when ``p`` is static and symmetric.

        A relation no transition changes and every observed state holds both ways round
        (``(connected ?from ?to)``, ``(not-eq ?to ?from)``) says the same in either
        orientation: the one in the parameters' order is kept.
        """
        out = set(atoms)
        for atom in atoms:
            name, args = atom.name, atom.args
            if len(args) != 2 or name in self._changed or name in self.vocabulary.asymmetric:
                continue
            a, b = args
            if is_variable(a) and is_variable(b) and int(a[1:]) > int(b[1:]):
                if Atom(name, (b, a)) in out:
                    out.discard(atom)
        return out

    def _numeric(self, acc: Accumulator) -> NumericModel:
        """Return the (cached) numeric model of an accumulator."""
        action = next((n for n, a in self._labelled.items() if a is acc), None)
        key = (acc.numeric.count, len(acc.constants), self._evidence.version)
        cached = self._numeric_cache.get(id(acc))
        if cached is not None and cached[0] == key:
            return cached[1]
        if not acc.numeric.count:
            return NumericModel()
        from cdi_plan.learn.numeric_model import numeric_model  # numpy: numeric data only

        model = numeric_model(
            acc,
            self._evidence,
            action,
            safe=self.config.numeric_preconditions == "safe",
            min_evidence=self.config.min_evidence,
        )
        self._numeric_cache[id(acc)] = (key, model)
        return model

    def _typed(
        self, atom: Atom, param_types: list[str], signatures: Mapping[str, tuple[str, ...]]
    ) -> bool:
        """Return whether a lifted atom respects its predicate's argument types."""
        sig = signatures.get(atom.name)
        if sig is None:
            return False
        for term, expected in zip(atom.args, sig, strict=True):
            actual = (
                param_types[int(term[1:])]
                if term.startswith("?")
                else self.vocabulary.type_of(term)
            )
            if expected not in (OBJECT, actual):
                return False
        return True

    def report(self) -> LearningReport:
        """Return per-operator statistics and the data the model does not reproduce."""
        ops = []
        for op, acc in self._learned_operators():
            failed = sorted(
                " ".join(a.args) for a in self._failures if a.name == op.name and a.args
            )
            ops.append(
                OperatorReport(
                    name=op.name,
                    source=_source(acc, self._labelled),
                    support=acc.support,
                    distinct=len(acc.observations),
                    cost=acc.costs.minimum,
                    mean_cost=Fraction(acc.costs.total, acc.costs.count)
                    if acc.costs.count
                    else None,
                    excluded=tuple(failed),
                    unexplained=tuple(acc.unexplained()[:10]),
                    numeric_notes=self._numeric(acc).notes,
                )
            )
        pending = sorted(
            {str(a) for a in self._failures if a.name not in self._labelled or not a.args}
        )
        return LearningReport(
            transitions=self.transitions,
            failed=self.failed,
            unchanged=self.unchanged,
            operators=tuple(ops),
            unattributed_failures=tuple(pending),
        )


def _check_defined(t: Transition) -> None:
    """Reject a labelled transition that makes a known fluent unknown (no effect can)."""
    for fluent in t.state.fluents:
        if fluent not in t.next_state.fluents:
            raise InputError(
                f"{fluent} is defined before {t.action} but undefined after: a numeric effect "
                "cannot undefine a fluent; give its value in 'next_state'"
            )


def _untyped(signatures: tuple[Signature, ...]) -> tuple[Signature, ...]:
    """Return the signatures with every argument of the root type.

    The types an argument position held in the data are no bound on the problems to come:
    barman's walks only ever put ingredients in shots, and a test goal
    ``(contains shot2 cocktail1)`` would not even parse with ``(contains ?s - shot
    ?i - ingredient)``. The operators' parameters keep their types, and so do numeric
    functions: a simulator wants a value of ``(sled_capacity ?s)`` for every object of its
    argument type, and problems give them for sleds only.
    """
    return tuple(Signature(s.name, (OBJECT,) * s.arity) for s in signatures)


def _source(acc: Accumulator, labelled: dict[str, Accumulator]) -> str:
    if acc.all_constants:
        return "grounded"
    return "labelled" if any(acc is a for a in labelled.values()) else "effects"


def _effect_sort_key(effect: CanonicalEffect) -> tuple[list[str], list[str], tuple[str, ...]]:
    types, add, delete = effect
    return sorted(map(str, add)), sorted(map(str, delete)), types
