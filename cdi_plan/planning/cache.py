"""A plan cache keyed by the exact engine, domain and problem.

The imaginary domain is re-planned far more often than it changes, so a hit must cost far less
than a JVM start. The key is the frozen ``(engine, domain, problem)`` values themselves, with no
printing involved. A look-up first compares the most recent keys by identity (the imaginary
domain hands out the same :class:`Domain` object until it changes): microseconds at any size.
Otherwise the values are hashed and compared in full, which walks every operator (about 20 ms for
1,000 operators; still far below a solve).
Only definite answers (``found`` and ``unsolvable``) are stored: a timeout or a crash is retried.
"""

from __future__ import annotations

import time
from collections import OrderedDict
from dataclasses import dataclass

from cdi_plan.domain import Domain
from cdi_plan.planning.result import PlanResult, PlanStatus
from cdi_plan.problem import Problem

__all__ = ["CacheStats", "PlanCache"]

CacheKey = tuple[str, Domain, Problem]
_RECENT = 8


@dataclass(frozen=True, slots=True)
class CacheStats:
    """Counters of a :class:`PlanCache`.

    :ivar hits: look-ups answered from the cache.
    :ivar misses: look-ups that were not.
    :ivar size: entries held.
    :ivar maxsize: the most entries held before the least recently used is dropped.
    """

    hits: int
    misses: int
    size: int
    maxsize: int


class PlanCache:
    """A least-recently-used map from ``(engine, domain, problem)`` to a :class:`PlanResult`.

    :param maxsize: the most entries kept (at least 1).
    """

    def __init__(self, maxsize: int = 1024) -> None:
        if maxsize < 1:
            raise ValueError(f"maxsize must be at least 1, not {maxsize}")
        self.maxsize = maxsize
        self._data: OrderedDict[CacheKey, PlanResult] = OrderedDict()
        self._recent: list[tuple[str, Domain, Problem, PlanResult]] = []
        self._hits = 0
        self._misses = 0

    def _remember(self, engine: str, domain: Domain, problem: Problem, result: PlanResult) -> None:
        self._recent = [
            r for r in self._recent if not (r[1] is domain and r[2] is problem and r[0] == engine)
        ]
        self._recent.insert(0, (engine, domain, problem, result))
        del self._recent[_RECENT:]

    def get(self, engine: str, domain: Domain, problem: Problem) -> PlanResult | None:
        """Return the stored result, marked ``cached`` with the look-up time, or ``None``."""
        start = time.perf_counter()
        for e, d, p, stored in self._recent:
            if d is domain and p is problem and e == engine:
                self._hits += 1
                return stored.as_cached(time.perf_counter() - start)
        key = (engine, domain, problem)
        result = self._data.get(key)
        if result is None:
            self._misses += 1
            return None
        self._data.move_to_end(key)
        self._hits += 1
        self._remember(engine, domain, problem, result)
        return result.as_cached(time.perf_counter() - start)

    def put(self, engine: str, domain: Domain, problem: Problem, result: PlanResult) -> None:
        """Store ``result`` if it is definite (found or unsolvable)."""
        if result.status not in (PlanStatus.FOUND, PlanStatus.UNSOLVABLE):
            return
        key = (engine, domain, problem)
        self._data[key] = result
        self._data.move_to_end(key)
        if len(self._data) > self.maxsize:
            while len(self._data) > self.maxsize:
                self._data.popitem(last=False)
            self._recent = [r for r in self._recent if (r[0], r[1], r[2]) in self._data]
        self._remember(engine, domain, problem, result)

    def clear(self) -> None:
        """Drop every entry and reset the counters."""
        self._data.clear()
        self._recent.clear()
        self._hits = self._misses = 0

    def __len__(self) -> int:
        return len(self._data)

    @property
    def stats(self) -> CacheStats:
        """Return the counters."""
        return CacheStats(self._hits, self._misses, len(self._data), self.maxsize)
