"""Deterministic finite automata for LTLf formulas.

Two translators produce the same :class:`Automaton` type:

- :func:`chain_automaton` (and :func:`plan_automaton`): the exact, minimal DFA of a plan formula
  ``G(c) & F(l_1 & X F(… X F(l_k)))``: state ``i`` means "the first ``i`` checkpoints are
  reached", plus a rejecting sink when there is an invariant. Linear in the plan; no LTL tool.
- :func:`progression_automaton`: any formula, by progression; states are the progressed
  formulas, simplified and deduplicated, then merged by partition refinement (Moore) into the
  minimal DFA over the formula's atomic formulas.

A state is labelled by the formula the rest of the trace must satisfy; it accepts when that
formula holds on the empty trace. Edges carry propositional guards over the automaton's atomic
formulas; the guards out of a state are mutually exclusive and cover every letter.
"""

from cdi_rl.automata.chain import chain_automaton, plan_automaton, satisfiable_literals
from cdi_rl.automata.core import Automaton, Edge, check_deterministic
from cdi_rl.automata.progression import progression_automaton

__all__ = [
    "Automaton",
    "Edge",
    "chain_automaton",
    "check_deterministic",
    "plan_automaton",
    "progression_automaton",
    "satisfiable_literals",
]
