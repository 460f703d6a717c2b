"""Where the runs of a grid execute: local processes (default) or Ray tasks.

Both call :func:`cdi_rl.experiments.runs.execute` once per run and give the outcomes in the
order of the specs; runs are seeded, so a run gives the same rows on either backend. Each worker
uses one torch thread (``OMP_NUM_THREADS=1``, ``torch.set_num_threads(1)``): with small networks
one thread per run and one run per core is the fastest use of a machine.
"""

from __future__ import annotations

import multiprocessing
import os
import sys
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from pathlib import Path
from typing import Any

from cdi_rl.experiments.methods import Method, get_method
from cdi_rl.experiments.runs import Outcome, RunResult, execute, write_result
from cdi_rl.experiments.spec import RunSpec

__all__ = ["BACKENDS", "run_local", "run_ray", "run_specs"]

BACKENDS = ("local", "ray")
"""The backend names of ``cdi-experiment --backend``."""
OnDone = Callable[[Outcome], None]


def run_specs(
    specs: Sequence[RunSpec],
    root: str | Path,
    *,
    backend: str = "local",
    workers: int | None = None,
    address: str | None = None,
    on_done: OnDone | None = None,
) -> list[Outcome]:
    """Run every spec on ``backend`` (``"local"`` or ``"ray"``); see :func:`run_local`."""
    if backend == "local":
        return run_local(specs, root, workers=workers, on_done=on_done)
    if backend == "ray":
        return run_ray(specs, root, workers=workers, address=address, on_done=on_done)
    raise ValueError(f"unknown backend {backend!r}; known: {', '.join(BACKENDS)}")


def default_workers() -> int:
    """Return the cores this process may use."""
    try:
        return max(len(os.sched_getaffinity(0)), 1)
    except AttributeError:  # pragma: no cover - not on Linux
        return max(os.cpu_count() or 1, 1)


def one_thread() -> None:
    """Limit this process to one torch / OpenMP thread (a worker's initialiser)."""
    os.environ["OMP_NUM_THREADS"] = "1"
    os.environ["MKL_NUM_THREADS"] = "1"
    if "torch" in sys.modules:
        sys.modules["torch"].set_num_threads(1)


def run_local(
    specs: Sequence[RunSpec],
    root: str | Path,
    *,
    workers: int | None = None,
    on_done: OnDone | None = None,
) -> list[Outcome]:
    """Run the specs in ``workers`` processes (default: the usable cores; 1: in this process).

    Processes are spawned (not forked), each starting with one torch thread.
    """
    n = min(workers or default_workers(), max(len(specs), 1))
    methods = [get_method(s.method) for s in specs]
    if n == 1:
        outcomes = []
        for spec, method in zip(specs, methods, strict=True):
            outcomes.append(execute(spec, root, method))
            if on_done is not None:
                on_done(outcomes[-1])
        return outcomes
    ctx = multiprocessing.get_context("spawn")
    results: dict[int, Outcome] = {}
    with ProcessPoolExecutor(n, mp_context=ctx, initializer=one_thread) as pool:
        futures: dict[Future[Outcome], int] = {
            pool.submit(execute, s, str(root), m): i
            for i, (s, m) in enumerate(zip(specs, methods, strict=True))
        }
        pending = set(futures)
        while pending:
            finished, pending = wait(pending, return_when=FIRST_COMPLETED)
            for f in finished:
                results[futures[f]] = f.result()
                if on_done is not None:
                    on_done(results[futures[f]])
    return [results[i] for i in range(len(specs))]


def _ray_execute(spec: RunSpec, root: str, method: Method) -> Outcome:
    one_thread()
    return execute(spec, root, method)


def run_ray(
    specs: Sequence[RunSpec],
    root: str | Path,
    *,
    workers: int | None = None,
    address: str | None = None,
    on_done: OnDone | None = None,
) -> list[Outcome]:
    """Run the specs as Ray tasks (one CPU each), scheduled by Ray.

    Uses the Ray instance already initialised in this process if there is one; else connects to
    ``address`` (e.g. ``"auto"`` or ``"ray://head:10001"``; ``RAY_ADDRESS`` when ``None``) or,
    without either, starts a local instance with ``workers`` CPUs. On a cluster, ``root`` must
    be a folder every node sees (a shared file system); the driver also writes each finished
    run's ``result.json`` under ``root`` itself.

    :raises ImportError: ray is not installed (``pip install 'cdi[ray]'``).
    """
    try:
        import ray
    except ImportError as e:
        raise ImportError("the Ray backend needs ray: pip install 'cdi[ray]'") from e
    started = not ray.is_initialized()
    if started:
        ray.init(**_init_args(address, workers))
    try:
        task = ray.remote(num_cpus=1)(_ray_execute)
        root_s = str(Path(root).resolve())
        refs = {task.remote(s, root_s, get_method(s.method)): i for i, s in enumerate(specs)}
        results = _gather(ray, refs, on_done)
    finally:
        if started:
            ray.shutdown()
    return [results[i] for i in range(len(specs))]


def _gather(ray: Any, refs: dict[Any, int], on_done: OnDone | None) -> dict[int, Outcome]:
    """Collect the tasks' outcomes as they finish; write missing ``result.json`` files here."""
    results: dict[int, Outcome] = {}
    pending = list(refs)
    while pending:
        finished, pending = ray.wait(pending, num_returns=1)
        outcome: Outcome = ray.get(finished[0])
        if isinstance(outcome, RunResult) and not (outcome.out / "result.json").exists():
            outcome.out.mkdir(parents=True, exist_ok=True)
            write_result(outcome)
        results[refs[finished[0]]] = outcome
        if on_done is not None:
            on_done(outcome)
    return results


def _init_args(address: str | None, workers: int | None) -> dict[str, Any]:
    address = address or os.environ.get("RAY_ADDRESS") or None
    args: dict[str, Any] = {"log_to_driver": False, "include_dashboard": False}
    if address is not None:
        return {**args, "address": address}
    # a local instance: its workers must import this package as this process does
    import cdi_rl

    package_root = str(Path(cdi_rl.__file__).resolve().parent.parent)
    path = os.pathsep.join([package_root, *filter(None, [os.environ.get("PYTHONPATH")])])
    env = {"PYTHONPATH": path, "OMP_NUM_THREADS": "1"}
    return {**args, "num_cpus": workers or default_workers(), "runtime_env": {"env_vars": env}}
