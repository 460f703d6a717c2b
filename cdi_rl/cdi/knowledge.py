"""What the hybrid agent keeps between runs: its domain and its learned executors, on disk.

:class:`Knowledge` is the known domain with the failed groundings ruled out and every discovered
operator added, the discovered executors (policy, machine, tests) and the repairs (failed
groundings that the original executor runs once the literals they need hold). :meth:`save`
writes a folder the next run of the same world plans with, so that it succeeds without learning::

    domain.pddl                known + discovered operators
    repairs.json               repaired grounding -> the operator whose executor runs it
    executors/<op>/            policy.zip (SAC), machine.json, executor.json (I, β, budget, backend)
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

from cdi_plan.domain import Domain, Operator
from cdi_plan.exceptions import InputError
from cdi_plan.io.pddl_read import read_domain
from cdi_plan.io.pddl_write import write_domain
from cdi_plan.learn import constrain
from cdi_plan.model import Atom, parse_atom
from cdi_plan.problem import Goal
from cdi_rl.cdi.values import LearnedPolicy
from cdi_rl.envs.executors import Executor, SymbolicDetector
from cdi_rl.rm.io import read_json, write_json

__all__ = ["Knowledge", "goal_from_json", "goal_to_json"]


@dataclass
class Knowledge:
    """The agent's domain and its learned executors.

    :ivar domain: the known domain with failed groundings ruled out and discovered operators.
    :ivar learned: discovered operator name -> its executor.
    :ivar repairs: repaired operator name (a failed grounding with the preconditions it was
        found to need, ``reach_drop-if-not-locked-door``) -> the failed grounding whose
        executor runs it (``(reach_drop gripper can pick_bin drop_bin)``; an operator name in
        folders saved before).
    """

    domain: Domain
    learned: dict[str, Executor] = field(default_factory=dict)
    repairs: dict[str, str] = field(default_factory=dict)

    def copy(self) -> Knowledge:
        """Return a copy that later additions to either do not change."""
        return Knowledge(self.domain, dict(self.learned), dict(self.repairs))

    def add(
        self,
        failed: Atom | None,
        operator: Operator,
        executor: Executor | None,
        object_types: Mapping[str, str],
    ) -> None:
        """Add a discovered operator (ruling the failed grounding out when given).

        :param executor: its executor (``None``: one the agent already has, see
            :meth:`add_repair`).
        :param object_types: the world's object types (for the constants it names).
        """
        domain = self.domain
        if failed is not None:
            domain = constrain(domain, failed, object_types)
        constants = dict(domain.constants)
        for obj in operator.constants():
            constants.setdefault(obj, object_types.get(obj, "object"))
        ops = [o for o in domain.operators if o.name != operator.name] + [operator]
        self.domain = Domain(
            domain.name,
            domain.types,
            domain.predicates,
            domain.functions,
            tuple(sorted(constants.items())),
            tuple(sorted(ops, key=lambda o: o.name)),
        )
        if executor is not None:
            self.learned[operator.name] = executor

    def add_repair(self, operator: Operator, origin: str, object_types: Mapping[str, str]) -> None:
        """Add a repaired grounding, run by the executor of the known grounding ``origin``."""
        self.add(None, operator, None, object_types)
        self.repairs[operator.name] = origin

    def save(self, folder: Path) -> None:
        """Write ``domain.pddl``, ``repairs.json`` and one sub-folder per learned executor."""
        folder.mkdir(parents=True, exist_ok=True)
        write_domain(folder / "domain.pddl", self.domain)
        if self.repairs:
            text = json.dumps(self.repairs, indent=1, sort_keys=True) + "\n"
            (folder / "repairs.json").write_text(text, "utf-8")
        from cdi_rl.learning.backends import backend_of

        for name, ex in self.learned.items():
            policy = ex.policy
            if not isinstance(policy, LearnedPolicy):
                continue  # a scripted executor: the code that made it makes it again
            sub = folder / "executors" / name
            sub.mkdir(parents=True, exist_ok=True)
            policy.model.save(sub / "policy.zip")
            write_json(sub / "machine.json", policy.machine)
            meta = {
                "name": name,
                "initiation": goal_to_json(ex.initiation),
                "termination": goal_to_json(ex.termination),
                "budget": ex.budget,
                "slots": policy.slots,
                "backend": backend_of(policy.model),
            }
            (sub / "executor.json").write_text(json.dumps(meta, indent=1) + "\n", "utf-8")

    @classmethod
    def load(cls, folder: Path, detector: SymbolicDetector) -> Knowledge:
        """Read a folder written by :meth:`save`.

        :param detector: the world's detector (the learned policies track their machines with it).
        :raises InputError: the folder has no ``domain.pddl``.
        """
        if not (folder / "domain.pddl").exists():
            raise InputError(f"{folder}: no domain.pddl (not a knowledge folder)")
        from cdi_rl.learning.backends import load_sac

        knowledge = cls(read_domain(folder / "domain.pddl"))
        if (folder / "repairs.json").exists():
            knowledge.repairs = dict(json.loads((folder / "repairs.json").read_text("utf-8")))
        executors = folder / "executors"
        for sub in sorted(executors.glob("*")) if executors.exists() else []:
            meta = json.loads((sub / "executor.json").read_text("utf-8"))
            machine = read_json(sub / "machine.json")
            backend = str(meta.get("backend", "sb3"))  # folders before [sac] backend: SB3
            model = load_sac(sub / "policy.zip", backend, device="cpu")
            policy = LearnedPolicy(model, machine, int(meta["slots"]), detector)
            knowledge.learned[meta["name"]] = Executor(
                meta["name"],
                goal_from_json(meta["initiation"]),
                policy,
                goal_from_json(meta["termination"]),
                int(meta["budget"]),
                Atom(meta["name"]),
                policy.start,
            )
        return knowledge


def goal_to_json(test: object) -> dict[str, list[str]]:
    """Return a test (a :class:`~cdi_plan.problem.Goal`) as ``{"positive": [...], ...}``.

    :raises TypeError: the test is not a :class:`~cdi_plan.problem.Goal` (a scripted one).
    """
    if not isinstance(test, Goal):
        raise TypeError("only Goal tests can be saved")
    return {
        "positive": sorted(map(str, test.positive)),
        "negative": sorted(map(str, test.negative)),
    }


def goal_from_json(data: Mapping[str, list[str]]) -> Goal:
    """Return the test :func:`goal_to_json` wrote."""
    return Goal(
        frozenset(parse_atom(a) for a in data["positive"]),
        frozenset(parse_atom(a) for a in data["negative"]),
    )
