"""The options of the operator learner (:class:`~cdi_plan.learn.learner.OperatorLearner`)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

__all__ = ["LearnerConfig", "Mode"]

Mode = Literal["auto", "labelled", "effects"]


@dataclass(frozen=True, slots=True)
class LearnerConfig:
    """Options of :class:`OperatorLearner`."""

    mode: Mode = "auto"
    """``labelled`` needs an action on every transition, ``effects`` ignores actions, ``auto``
    picks per transition."""
    negative_preconditions: bool = False
    """Learn negative preconditions (atoms false in every pre-state)."""
    domain_name: str = "learned"
    """The name of the learned domain."""
    numeric_preconditions: Literal["general", "safe"] = "general"
    """``general``: bounds the data shows matter, relational where tight; ``safe``: every box
    and pairwise bound of the observed pre-states (see :mod:`cdi_plan.learn.numeric`)."""
    min_evidence: float = 3.0
    """Observed states violating a numeric bound (with the boolean preconditions holding) needed
    to keep it in ``general`` mode; one failed execution suffices."""
    precondition_objects: bool = False
    """With ``negative_preconditions``, let them name declared objects
    (:meth:`OperatorLearner.declare_objects`) that are not the operator's parameters: a move
    seen only with the door unlocked gets ``(not (locked door))``, an opening of the gripper
    seen only with nothing held gets ``(not (grasped can))``. Positive preconditions and
    effects stay over the parameters (an atom that merely held throughout the data, like
    ``(locked door)`` before any unlocking, is no requirement)."""
    context_depth: int = 2
    """In effects mode, look for context parameters (the agent, the place, the tool) among the
    objects at most this many atoms away from the effect's objects (0: none); see
    :mod:`cdi_plan.learn.context`."""
    constants: bool = True
    """Let positive preconditions name objects present in every training problem under the
    same name and type (childsnack's ``(at ?t kitchen)``), as domain constants; see
    :mod:`cdi_plan.learn.shared`. Objects changed by an effect without being an argument are
    constants either way."""
    split_kinds: bool = False
    """In effects mode, give one effect several operators when its observations' objects are of
    different kinds (trucks and airplanes, sleds moving forwards and backwards; see
    :mod:`cdi_plan.learn.kinds`). ``cdi-learn-ops`` turns it on by default; it is off here
    because :mod:`cdi_plan.imaginary` names imagined operators by their effects."""
    negative_guards: bool = True
    """Without ``negative_preconditions``, still learn the negative preconditions the data
    shows matter: false in every pre-state, and true in sampled states where the positive
    preconditions held but the operator was never executed (termes' ``(not (is-depot ?p))``;
    :meth:`cdi_plan.learn.evidence.Evidence.negative_guards`)."""
    unseen_bounds: Literal["auto", "hull", "open"] = "auto"
    """Bounds the data never hit, for a fluent an operator moves one way only with no guard
    that way: ``auto`` keeps a consumed resource non-negative and bounds a fluent an operator
    can raise forever at the highest value seen, unless a relational guard compares it with the
    problem's values; ``hull`` bounds every such fluent at the farthest value seen; ``open``
    adds nothing (see :mod:`cdi_plan.learn.unseen`)."""
    inequalities: bool = True
    """In labelled mode, require ``(not (= ?a ?b))`` of two parameters that could name one
    object (their objects share a type) but never did, unless the other preconditions already
    rule it out in the data: a precondition atom over both that no state seen had with one object
    in both places (an irreflexive ``(link ?from ?to)``), or a positive and a negative
    precondition that become one atom when ``?a = ?b`` (see
    :mod:`cdi_plan.learn.implied`)."""
    implied: bool = True
    """In labelled mode, leave out a unary precondition the others imply in every sampled state
    (goldminer's ``(clear ?x)`` where ``(robot-at ?x)``; see :mod:`cdi_plan.learn.implied`)."""
