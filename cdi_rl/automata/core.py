"""The automaton type: a complete DFA with propositional guards over atomic formulas."""

from __future__ import annotations

from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass

from cdi_rl.ltl import FALSE, Atomic, Formula, Letter, atomics, evaluate_now, to_str

__all__ = ["Automaton", "Edge", "check_deterministic"]


@dataclass(frozen=True, slots=True)
class Edge:
    """A transition ``source → target`` taken on letters that satisfy ``guard``."""

    source: int
    target: int
    guard: Formula


@dataclass(frozen=True, slots=True)
class Automaton:
    """A complete DFA over letters (symbolic states, or sets of true atomic formulas).

    :ivar atoms: the atomic formulas the guards read, in a fixed order (checked when a
        :class:`~cdi_rl.rm.machine.RewardMachine` compiles the guards).
    :ivar states: for each state, the formula the rest of the trace must satisfy.
    :ivar initial: the initial state.
    :ivar accepting: the accepting states.
    :ivar edges: the transitions, grouped by source state.
    """

    atoms: tuple[Atomic, ...]
    states: tuple[Formula, ...]
    initial: int
    accepting: frozenset[int]
    edges: tuple[Edge, ...]

    def __post_init__(self) -> None:
        n = len(self.states)
        if not 0 <= self.initial < n or any(not 0 <= u < n for u in self.accepting):
            raise ValueError("initial and accepting states must be state indices")
        for edge in self.edges:
            if not (0 <= edge.source < n and 0 <= edge.target < n):
                raise ValueError(f"edge {edge.source} -> {edge.target} leaves the automaton")

    @property
    def formula(self) -> Formula:
        """Return the formula the automaton recognises (its initial state's)."""
        return self.states[self.initial]

    def outgoing(self, state: int) -> tuple[Edge, ...]:
        """Return the edges leaving ``state``."""
        return tuple(e for e in self.edges if e.source == state)

    def successor(self, state: int, letter: Letter) -> int:
        """Return the state reached from ``state`` on ``letter``.

        :raises ValueError: no guard holds (the automaton is not complete).
        """
        for edge in self.outgoing(state):
            if evaluate_now(edge.guard, letter):
                return edge.target
        raise ValueError(f"no edge out of state {state} accepts the letter")

    def run(self, trace: Sequence[Letter]) -> list[int]:
        """Return the states visited on ``trace``, the initial state first."""
        visited = [self.initial]
        for letter in trace:
            visited.append(self.successor(visited[-1], letter))
        return visited

    def accepts(self, trace: Sequence[Letter]) -> bool:
        """Return whether the automaton accepts ``trace``."""
        return self.run(trace)[-1] in self.accepting

    def distances(self) -> tuple[int | None, ...]:
        """Return, per state, the fewest edges to an accepting state (``None``: unreachable)."""
        into: dict[int, list[int]] = {}
        for edge in self.edges:
            if edge.guard != FALSE:
                into.setdefault(edge.target, []).append(edge.source)
        dist: list[int | None] = [None] * len(self.states)
        queue = deque(sorted(self.accepting))
        for u in queue:
            dist[u] = 0
        while queue:
            v = queue.popleft()
            for u in into.get(v, ()):
                if dist[u] is None:
                    dist[u] = dist[v] + 1  # type: ignore[operator]
                    queue.append(u)
        return tuple(dist)

    def dead(self) -> frozenset[int]:
        """Return the states from which no accepting state can be reached."""
        return frozenset(u for u, d in enumerate(self.distances()) if d is None)


def check_deterministic(automaton: Automaton, max_atoms: int = 16) -> None:
    """Check that exactly one guard out of each state holds on every letter.

    Letters are the subsets of the atomic formulas each state's guards read.

    :raises ValueError: a letter satisfies no guard or several.
    """
    for u in range(len(automaton.states)):
        out = automaton.outgoing(u)
        own = sorted({a for e in out for a in atomics(e.guard)}, key=to_str)
        if len(own) > max_atoms:
            raise ValueError(f"state {u} reads {len(own)} atoms: more than max_atoms")
        for bits in range(1 << len(own)):
            letter = frozenset(a for t, a in enumerate(own) if bits >> t & 1)
            hits = [e.target for e in out if evaluate_now(e.guard, letter)]
            if len(hits) != 1:
                raise ValueError(f"state {u}: letter {set(map(to_str, letter))} -> {hits}")
