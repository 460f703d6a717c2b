"""GenerateLTLFormula: the LTLf formula of an imaginary plan's symbolic trace.

A plan's trace is its states ``s_0 … s_n`` (``s_t`` is the state after step ``t``). Step ``t``'s
label is a conjunction of literals: what the step achieves, read off ``(s_{t-1}, s_t)``. The plan
formula asks for the labels in order, each at a strictly later position than the one before::

    G(c_1 & … & c_m) & F(l_1 & X F(l_2 & X F(… & X F(l_k))))

with the ``G`` part left out when there is no invariant, and ``true`` for a plan of no step.
See ``docs/reward_machines.md`` for the exact rules.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Literal

from cdi_plan.exceptions import InputError
from cdi_plan.model import Atom, State
from cdi_rl.ltl import (
    TRUE,
    Always,
    And,
    Compare,
    Eventually,
    Formula,
    Next,
    Not,
    Prop,
    conj,
    evaluate_now,
)

__all__ = [
    "NumericMode",
    "PlanFormula",
    "chain_formula",
    "chain_suffixes",
    "plan_formula",
    "step_label",
]

NumericMode = Literal["bound", "equal", "none"]
"""How a changed numeric fluent enters a label: see :func:`plan_formula`."""


@dataclass(frozen=True, slots=True)
class PlanFormula:
    """The ordered checkpoints of a plan and the invariant that must keep holding.

    :ivar checkpoints: one label per step that achieves something, in plan order; each is a
        conjunction of literals (``true`` never occurs: steps that change nothing are left out).
    :ivar invariant: ``true`` or a conjunction of positive atoms that must hold at every position.
    :ivar steps: for each checkpoint, the 1-based index of the plan step that achieves it.
    :ivar actions: for each checkpoint, the action of that step, or ``None`` when not given.
    """

    checkpoints: tuple[Formula, ...]
    invariant: Formula = TRUE
    steps: tuple[int, ...] = ()
    actions: tuple[Atom | None, ...] = ()

    def __post_init__(self) -> None:
        if self.steps and len(self.steps) != len(self.checkpoints):
            raise ValueError("steps must give one plan step per checkpoint")
        if self.actions and len(self.actions) != len(self.checkpoints):
            raise ValueError("actions must give one action per checkpoint")

    @property
    def formula(self) -> Formula:
        """Return the plan's LTLf formula (``true`` for a plan with no checkpoint)."""
        return chain_formula(self.checkpoints, self.invariant)


def chain_formula(checkpoints: Sequence[Formula], invariant: Formula = TRUE) -> Formula:
    """Return ``G(invariant) & F(l_1 & X F(l_2 & … X F(l_k)))``.

    The ``G`` conjunct is dropped when ``invariant`` is ``true``; no checkpoint gives
    ``G(invariant)`` (or ``true``).
    """
    return chain_suffixes(checkpoints, invariant)[0]


def chain_suffixes(checkpoints: Sequence[Formula], invariant: Formula = TRUE) -> list[Formula]:
    """Return ``chain_formula(checkpoints[i:], invariant)`` for ``i = 0 … k``, in linear time."""
    chains: list[Formula] = [TRUE]
    for label in reversed(checkpoints):
        rest = chains[-1]
        if rest == TRUE:
            chains.append(Eventually(label))
        else:
            head = label.args if isinstance(label, And) else (label,)
            chains.append(Eventually(And((*head, Next(rest))) if label != TRUE else Next(rest)))
    chains.reverse()
    if invariant == TRUE:
        return chains
    keep = Always(invariant)
    return [keep if c == TRUE else And((keep, c)) for c in chains]


def plan_formula(
    states: Sequence[State],
    actions: Sequence[Atom | None] | None = None,
    *,
    deletes: bool = True,
    numeric: NumericMode = "bound",
    preconditions: Sequence[Formula | None] | None = None,
    invariant: Literal["static", "none"] | Iterable[Atom] = "static",
) -> PlanFormula:
    """Build the plan formula of a symbolic trace ``s_0 … s_n``.

    Step ``t``'s label is the conjunction, in this order, of: the atoms added by the step (each
    group sorted); with ``deletes``, the
    negations of the atoms it deleted; for each numeric fluent whose value changed to ``v``
    (``numeric="bound"``) ``f >= v`` if it grew, ``f <= v`` if it shrank, ``f = v`` if it was
    unknown, or (``numeric="equal"``) ``f = v``; with ``preconditions``, the conjuncts of step
    ``t``'s precondition that still hold in ``s_t`` (a precondition the step deletes cannot
    be asked for at the checkpoint). A step whose label is empty is no checkpoint.

    :param states: the plan's symbolic trace, the initial state first; one state is a plan with
        no step, whose formula is ``true`` (a machine that accepts at once).
    :param actions: the ``n`` step actions, recorded with the checkpoints.
    :param deletes: require deleted atoms to be false at the checkpoint.
    :param numeric: how changed fluents enter the labels (``"none"``: they do not).
    :param preconditions: one precondition formula (or ``None``) per step.
    :param invariant: ``"static"``: the atoms true in every ``s_t`` must hold throughout
        (``G``); ``"none"``: no invariant; or the atoms to keep, each true in every ``s_t``.
    :raises InputError: no state, lengths that disagree, or an invariant atom that some state
        of the plan violates.
    """
    n = _steps(states, actions, preconditions)
    checkpoints: list[Formula] = []
    steps: list[int] = []
    for t in range(1, n + 1):
        pre = preconditions[t - 1] if preconditions is not None else None
        label = step_label(states[t - 1], states[t], deletes=deletes, numeric=numeric, pre=pre)
        if label != TRUE:
            checkpoints.append(label)
            steps.append(t)
    acts = tuple(actions[t - 1] for t in steps) if actions is not None else (None,) * len(steps)
    return PlanFormula(tuple(checkpoints), _invariant(states, invariant), tuple(steps), acts)


def _steps(
    states: Sequence[State],
    actions: Sequence[Atom | None] | None,
    preconditions: Sequence[Formula | None] | None,
) -> int:
    """Return the number of steps, checking that the per-step sequences agree with it."""
    if not states:
        raise InputError("a plan trace needs at least its initial state")
    n = len(states) - 1
    if actions is not None and len(actions) != n:
        raise InputError(f"{len(actions)} actions for a trace of {n} steps")
    if preconditions is not None and len(preconditions) != n:
        raise InputError(f"{len(preconditions)} preconditions for a trace of {n} steps")
    return n


def step_label(
    before: State,
    after: State,
    *,
    deletes: bool = True,
    numeric: NumericMode = "bound",
    pre: Formula | None = None,
) -> Formula:
    """Return the label of one step ``(before, after)``; see :func:`plan_formula`."""
    literals: list[Formula] = [Prop(a) for a in sorted(after.facts - before.facts)]
    if deletes:
        literals += [Not(Prop(a)) for a in sorted(before.facts - after.facts)]
    if numeric != "none":
        literals += _numeric_literals(before, after, numeric)
    if pre is not None:
        conjuncts = pre.args if isinstance(pre, And) else (pre,)
        literals += [c for c in conjuncts if evaluate_now(c, after)]
    unique = tuple(dict.fromkeys(literals))
    return unique[0] if len(unique) == 1 else (And(unique) if unique else TRUE)


def _numeric_literals(before: State, after: State, mode: NumericMode) -> list[Formula]:
    out: list[Formula] = []
    for fluent in sorted(after.fluents):
        new, old = after.fluents[fluent], before.fluents.get(fluent)
        if new == old:
            continue
        op = "=" if mode == "equal" or old is None else (">=" if new > old else "<=")
        out.append(Compare(fluent, op, new))
    return out


def _invariant(
    states: Sequence[State], invariant: Literal["static", "none"] | Iterable[Atom]
) -> Formula:
    if isinstance(invariant, str) and invariant not in ("static", "none"):
        raise InputError(f"invariant must be 'static', 'none' or atoms, not {invariant!r}")
    if invariant == "none":
        return TRUE
    common = frozenset.intersection(*(s.facts for s in states))
    if invariant == "static":
        keep = sorted(common)
    else:
        keep = sorted(set(invariant))
        broken = [str(a) for a in keep if a not in common]
        if broken:
            raise InputError(f"invariant atoms false in some plan state: {', '.join(broken)}")
    return conj(Prop(a) for a in keep)
