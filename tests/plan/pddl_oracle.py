"""An independent STRIPS semantics over `pddl` package objects, to check unified-planning's walks.

Only what the typed STRIPS fixtures use: conjunctions of atoms, negated atoms and equalities in
preconditions; added and deleted atoms in effects (PDDL order: delete, then add). Atoms are the
strings ``cdi-walk`` writes, ``(name arg ...)`` in lower case.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import pddl
from pddl.logic.base import And, Not
from pddl.logic.predicates import EqualTo, Predicate


def _ops(formula: object) -> list[object]:
    if formula is None:
        return []
    if isinstance(formula, And):
        return [x for op in formula.operands for x in _ops(op)]
    return [formula]


@dataclass(frozen=True)
class Oracle:
    domain: pddl.core.Domain

    @classmethod
    def load(cls, path: str) -> Oracle:
        return cls(pddl.parse_domain(path))

    def action(self, name: str) -> pddl.core.Action:
        for a in self.domain.actions:
            if a.name.lower() == name:
                return a
        raise KeyError(name)

    def supertypes(self, t: str) -> set[str]:
        types = {k.lower(): (v.lower() if v else "object") for k, v in self.domain.types.items()}
        out = {t, "object"}
        while t in types:
            t = types[t]
            out.add(t)
        return out

    def _ground(self, term: object, binding: Mapping[str, str]) -> str:
        name = str(term.name).lower()  # type: ignore[attr-defined]
        return binding.get(name, name)

    def _atom(self, pred: Predicate, binding: Mapping[str, str]) -> str:
        args = [self._ground(t, binding) for t in pred.terms]
        return "(" + " ".join([pred.name.lower(), *args]) + ")"

    def binding(self, action: str) -> tuple[pddl.core.Action, dict[str, str]]:
        name, *args = action.strip("()").split()
        op = self.action(name)
        params = [str(v.name).lower() for v in op.parameters]
        assert len(params) == len(args), action
        return op, dict(zip(params, args, strict=True))

    def well_typed(self, action: str, objects: Mapping[str, str]) -> bool:
        op, _ = self.binding(action)
        args = action.strip("()").split()[1:]
        for var, arg in zip(op.parameters, args, strict=True):
            wanted = {t.lower() for t in var.type_tags} or {"object"}
            if not wanted & self.supertypes(objects[arg]):
                return False
        return True

    def applicable(self, action: str, true_atoms: set[str]) -> bool:
        op, b = self.binding(action)
        for lit in _ops(op.precondition):
            positive = not isinstance(lit, Not)
            atom = lit.argument if isinstance(lit, Not) else lit
            if isinstance(atom, EqualTo):
                holds = self._ground(atom.left, b) == self._ground(atom.right, b)
            elif isinstance(atom, Predicate):
                holds = self._atom(atom, b) in true_atoms
            else:
                raise NotImplementedError(type(atom))
            if holds != positive:
                return False
        return True

    def successor(self, action: str, true_atoms: set[str]) -> set[str]:
        op, b = self.binding(action)
        adds, dels = set(), set()
        for lit in _ops(op.effect):
            if isinstance(lit, Not):
                dels.add(self._atom(lit.argument, b))
            elif isinstance(lit, Predicate):
                adds.add(self._atom(lit, b))
            else:
                raise NotImplementedError(type(lit))
        return (true_atoms - dels) | adds

    def applicable_groundings(self, true_atoms: set[str], objects: Mapping[str, str]) -> set[str]:
        import itertools

        out = set()
        for op in self.domain.actions:
            doms = []
            for var in op.parameters:
                wanted = {t.lower() for t in var.type_tags} or {"object"}
                doms.append([o for o, t in objects.items() if wanted & self.supertypes(t)])
            for combo in itertools.product(*doms):
                action = "(" + " ".join([op.name.lower(), *combo]) + ")"
                if self.applicable(action, true_atoms):
                    out.add(action)
        return out


def initial_atoms(problem_path: str) -> set[str]:
    problem = pddl.parse_problem(problem_path)
    out = set()
    for atom in problem.init:
        args = [str(t.name).lower() for t in atom.terms]
        out.add("(" + " ".join([atom.name.lower(), *args]) + ")")
    return out
