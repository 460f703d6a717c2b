"""A plan cache keyed by the exact engine, domain and problem.

The imaginary domain is re-planned far more often than it changes, so a hit must cost far less
than a JVM start: the key is the frozen ``(engine, domain, problem)`` values themselves (hashing
them walks the operators once; equality short-circuits on identity), with no printing involved.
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
        self._hits = 0
        self._misses = 0

    def get(self, engine: str, domain: Domain, problem: Problem) -> PlanResult | None:
        """Return the stored result, marked ``cached`` with the look-up time, or ``None``."""
        start = time.perf_counter()
        key = (engine, domain, problem)
        result = self._data.get(key)
        if result is None:
            self._misses += 1
            return None
        self._data.move_to_end(key)
        self._hits += 1
        return result.as_cached(time.perf_counter() - start)

    def put(self, engine: str, domain: Domain, problem: Problem, result: PlanResult) -> None:
        """Store ``result`` if it is definite (found or unsolvable)."""
        if result.status not in (PlanStatus.FOUND, PlanStatus.UNSOLVABLE):
            return
        key = (engine, domain, problem)
        self._data[key] = result
        self._data.move_to_end(key)
        while len(self._data) > self.maxsize:
            self._data.popitem(last=False)

    def clear(self) -> None:
        """Drop every entry and reset the counters."""
        self._data.clear()
        self._hits = self._misses = 0

    def __len__(self) -> int:
        return len(self._data)

    @property
    def stats(self) -> CacheStats:
        """Return the counters."""
        return CacheStats(self._hits, self._misses, len(self._data), self.maxsize)
