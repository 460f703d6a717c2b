"""LTLf: formulas, their text form, finite-trace semantics and progression.

See ``docs/reward_machines.md`` for the grammar and the semantics of the empty trace.
"""

from cdi_rl.ltl.ast import (
    COMPARISONS,
    FALSE,
    TRUE,
    Always,
    And,
    Atomic,
    Compare,
    Const,
    Eventually,
    Formula,
    Implies,
    Next,
    Not,
    Or,
    Prop,
    Until,
    WeakNext,
    atomics,
    children,
    subformulas,
)
from cdi_rl.ltl.progression import ALIVE, END, conj, disj, neg, progress, simplify
from cdi_rl.ltl.semantics import Letter, evaluate_atomic, evaluate_now, holds, holds_empty
from cdi_rl.ltl.syntax import KEYWORDS, format_number, parse, to_str

__all__ = [
    "ALIVE",
    "COMPARISONS",
    "END",
    "FALSE",
    "KEYWORDS",
    "TRUE",
    "Always",
    "And",
    "Atomic",
    "Compare",
    "Const",
    "Eventually",
    "Formula",
    "Implies",
    "Letter",
    "Next",
    "Not",
    "Or",
    "Prop",
    "Until",
    "WeakNext",
    "atomics",
    "children",
    "conj",
    "disj",
    "evaluate_atomic",
    "evaluate_now",
    "format_number",
    "holds",
    "holds_empty",
    "neg",
    "parse",
    "progress",
    "simplify",
    "subformulas",
    "to_str",
]
