"""An experiment: a grid of worlds x novelties x methods x seeds, read from TOML.

::

    name = "small"                   # optional, shown in the report
    worlds = ["tabletop"]
    novelties = ["hole", "elevated", "obstacle", "locked", "lightoff"]
    methods = ["bimodel", "prm", "icm", "sac", "her"]
    seeds = 3                        # 0, 1, 2; or a list such as [0, 5, 7]
    budget = 40000                   # env steps per run
    eval_every = 2000                # env steps between evaluations
    n_eval = 1                       # deterministic episodes per evaluation
    threshold = 0.8                  # T_adapt: first evaluation with success >= threshold

    [train]                          # cdi-train sections applied to every run
    sac = { net_arch = [64, 64] }
    [overrides.bimodel]              # cdi-train sections for one method only
    icm = { update_every = 1 }

Every run's :class:`~cdi_rl.configs.TrainConfig` is built (and checked) when the file is read.
No torch here.
"""

from __future__ import annotations

import dataclasses
import re
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from cdi_plan.exceptions import InputError
from cdi_plan.io.toml import read_toml
from cdi_rl.configs import TrainConfig, config_from_dict
from cdi_rl.experiments.spec import RunSpec

__all__ = ["GRID_KEYS", "Experiment", "experiment_from_dict", "load_experiment"]

GRID_KEYS = (
    "name",
    "worlds",
    "novelties",
    "methods",
    "seeds",
    "budget",
    "eval_every",
    "n_eval",
    "threshold",
    "train",
    "overrides",
)
"""The top-level keys of an experiment file."""
SET_BY_GRID = ("method", "steps", "seed", "task.world", "task.novelty", "eval.every",
               "eval.episodes")  # fmt: skip
"""cdi-train keys the grid sets; ``[train]`` and ``[overrides]`` may not set them."""


@dataclass(frozen=True, slots=True)
class Experiment:
    """A grid of runs.

    :ivar name: shown in the report.
    :ivar worlds: worlds, in order.
    :ivar novelties: novelties, in order.
    :ivar methods: methods, in order.
    :ivar seeds: seeds, in order.
    :ivar budget: env steps per run.
    :ivar eval_every: env steps between evaluations.
    :ivar n_eval: deterministic episodes per evaluation.
    :ivar threshold: success rate that counts as adapted.
    :ivar runs: every run, worlds outermost, seeds innermost.
    :ivar path: the file it was read from, if any.
    """

    name: str
    worlds: tuple[str, ...]
    novelties: tuple[str, ...]
    methods: tuple[str, ...]
    seeds: tuple[int, ...]
    budget: int
    eval_every: int
    n_eval: int
    threshold: float
    runs: tuple[RunSpec, ...]
    path: str | None = None


def load_experiment(path: str | Path) -> Experiment:
    """Read an experiment file (see the module docstring).

    :raises InputError: the file is missing, not UTF-8 or not TOML; a key is unknown, missing
        or of the wrong type; a world, novelty or method is unknown (named with file and line).
    """
    p = Path(path)
    data, text = read_toml(p)
    try:
        return experiment_from_dict(data, path=str(p))
    except InputError as e:
        key = _quoted_key(e.message)
        line = _line_of(text, key) if key else None
        raise e.located(str(p), line) from None


def experiment_from_dict(data: Mapping[str, Any], *, path: str | None = None) -> Experiment:
    """Build an :class:`Experiment` from a mapping (as TOML gives).

    :raises InputError: as :func:`load_experiment`, without the line.
    """
    from cdi_rl.envs import novelty_names, world_names
    from cdi_rl.experiments.methods import method_names

    for key in data:
        if key not in GRID_KEYS:
            raise InputError(f"unknown key '{key}'; known: {', '.join(GRID_KEYS)}", path=path)
    worlds = _names(data, "worlds", world_names(), path)
    novelties = _names(data, "novelties", novelty_names(), path)
    methods = _names(data, "methods", method_names(), path)
    seeds = _seeds(data.get("seeds"), path)
    budget = _positive_int(data, "budget", path)
    every = _positive_int(data, "eval_every", path)
    n_eval = _positive_int(data, "n_eval", path, default=1)
    threshold = _threshold(data.get("threshold", 0.8), path)
    base = {"steps": budget, "eval": {"every": every, "episodes": n_eval}}
    configs = _configs(data, base, methods, worlds, novelties, path)
    runs = tuple(
        RunSpec(w, n, m, s, dataclasses.replace(configs[m, w, n], seed=s), threshold)
        for w in worlds
        for n in novelties
        for m in methods
        for s in seeds
    )
    name = data.get("name", Path(path).stem if path else "experiment")
    if not isinstance(name, str):
        raise InputError(f"'name' must be a string, not {name!r}", path=path)
    return Experiment(
        name, worlds, novelties, methods, seeds, budget, every, n_eval, threshold, runs, path
    )


def _threshold(value: Any, path: str | None) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise InputError(f"'threshold' must be a number, not {value!r}", path=path)
    if not 0 < value <= 1:
        raise InputError(f"'threshold' must lie in (0, 1], not {value!r}", path=path)
    return float(value)


def _configs(
    data: Mapping[str, Any],
    base: dict[str, Any],
    methods: tuple[str, ...],
    worlds: tuple[str, ...],
    novelties: tuple[str, ...],
    path: str | None,
) -> dict[tuple[str, str, str], TrainConfig]:
    """Return the config (seed 0) of each ``(method, world, novelty)``: base, [train], overrides."""
    from cdi_rl.experiments.methods import method_preset

    common = _table(data.get("train", {}), "train", path)
    overrides = _table(data.get("overrides", {}), "overrides", path)
    for name in overrides:
        if name not in methods:
            raise InputError(f"'overrides.{name}' is not one of the methods", path=path)
    configs = {}
    for m in methods:
        extra = _table(overrides.get(m, {}), f"overrides.{m}", path)
        tables = _merge(_merge(base, common, "train", path), extra, f"overrides.{m}", path)
        for w in worlds:
            for n in novelties:
                configs[m, w, n] = config_from_dict(
                    tables, path=path, method=method_preset(m), world=w, novelty=n
                )
    return configs


def _names(
    data: Mapping[str, Any], key: str, known: tuple[str, ...], path: str | None
) -> tuple[str, ...]:
    if key not in data:
        raise InputError(f"'{key}' is missing", path=path)
    value = data[key]
    if isinstance(value, str):
        value = [value]
    if not isinstance(value, list) or not value or not all(isinstance(v, str) for v in value):
        raise InputError(f"'{key}' must be a non-empty list of names, not {value!r}", path=path)
    for v in value:
        if v not in known:
            raise InputError(f"'{key}': unknown {v!r}; known: {', '.join(known)}", path=path)
    if len(set(value)) != len(value):
        raise InputError(f"'{key}' names one entry twice", path=path)
    return tuple(value)


def _seeds(value: Any, path: str | None) -> tuple[int, ...]:
    if value is None:
        raise InputError("'seeds' is missing", path=path)
    if isinstance(value, int) and not isinstance(value, bool) and value > 0:
        return tuple(range(value))
    if (
        isinstance(value, list)
        and value
        and all(isinstance(v, int) and not isinstance(v, bool) and v >= 0 for v in value)
        and len(set(value)) == len(value)
    ):
        return tuple(value)
    raise InputError(
        f"'seeds' must be a positive count or a list of distinct seeds, not {value!r}", path=path
    )


def _positive_int(
    data: Mapping[str, Any], key: str, path: str | None, default: int | None = None
) -> int:
    value = data.get(key, default)
    if value is None:
        raise InputError(f"'{key}' is missing", path=path)
    if isinstance(value, bool) or not isinstance(value, int) or value <= 0:
        raise InputError(f"'{key}' must be a positive integer, not {value!r}", path=path)
    return value


def _table(value: Any, name: str, path: str | None) -> dict[str, Any]:
    if not isinstance(value, Mapping):
        raise InputError(f"'{name}' must be a table, not {value!r}", path=path)
    return dict(value)


def _merge(
    base: dict[str, Any], extra: Mapping[str, Any], name: str, path: str | None
) -> dict[str, Any]:
    """Return ``base`` with ``extra``'s sections merged in; grid keys are refused."""
    out = {k: dict(v) if isinstance(v, dict) else v for k, v in base.items()}
    for key, value in extra.items():
        if isinstance(value, Mapping):
            for sub in value:
                _refuse(f"{key}.{sub}", name, path)
            earlier = out.get(key, {})
            if not isinstance(earlier, Mapping):
                raise InputError(f"'{name}.{key}' must not be a table", path=path)
            out[key] = {**earlier, **value}
        else:
            _refuse(key, name, path)
            out[key] = value
    return out


def _refuse(key: str, name: str, path: str | None) -> None:
    if key in SET_BY_GRID:
        raise InputError(f"'{name}.{key}' is set by the grid; remove it", path=path)


def _quoted_key(message: str) -> str | None:
    """Return the last part of the first ``'key'`` an error message names."""
    match = re.search(r"'([A-Za-z_][\w.\[\]]*)'", message)
    return match.group(1).replace("[]", "").split(".")[-1] if match else None


def _line_of(text: str, key: str) -> int | None:
    """Return the 1-based line where ``key`` is first assigned (``key =`` or ``{ key =``)."""
    pattern = re.compile(rf"(^|[{{,\s]){re.escape(key)}\s*=")
    for number, line in enumerate(text.splitlines(), 1):
        code = line.split("#", 1)[0]
        if pattern.search(code) or code.strip() in (f"[{key}]", f"[overrides.{key}]"):
            return number
    return None
