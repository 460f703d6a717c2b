"""The delegated β: what of the rest of the plan's needs it keeps."""

from __future__ import annotations


def test_seen_needs_drops_what_never_held_where_the_repair_worked() -> None:
    from cdi_plan.model import parse_atom
    from cdi_plan.problem import Goal
    from cdi_rl.cdi.loop import seen_needs

    a = parse_atom
    pre = frozenset({a("(holding robot key)"), a("(in robot west)")})
    beta = Goal(pre | {a("(hand_open robot)"), a("(at parcel mid)")},
                frozenset({a("(at key west)"), a("(locked d2)")}))  # fmt: skip
    worked = [frozenset(pre | {a("(at parcel mid)"), a("(locked d2)")})]
    out = seen_needs(beta, pre, frozenset({a("(at key west)")}), worked)
    assert out.positive == pre | {a("(at parcel mid)")}  # an open hand never held with the key
    assert out.negative == {a("(at key west)")}  # (locked d2) held there: not required false
    assert seen_needs(beta, pre, frozenset(), [frozenset(beta.positive)]).positive == beta.positive
