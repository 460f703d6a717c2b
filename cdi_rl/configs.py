"""Configurations of the learning stack: frozen dataclasses, loadable from TOML.

A run is described by one :class:`TrainConfig` made of sections (``[task]``, ``[sac]``,
``[icm]``, ``[rewards]``, ``[eval]``). Each field has a documented default chosen for the
tabletop tasks (see ``docs/learning-stack.md``). A method (``sac``, ``icm``, ``prm``,
``bimodel``) is a preset of the ``[rewards]`` section (:func:`method_rewards`); a TOML file
overrides the preset field by field. Unknown keys and values of the wrong type are
:class:`~cdi_plan.exceptions.InputError` naming the key. No torch here: importing this module
is cheap.
"""

from __future__ import annotations

import dataclasses
import math
import re
import types
from collections.abc import Mapping
from dataclasses import dataclass, field, fields, is_dataclass
from pathlib import Path
from typing import Any, Literal, TypeVar, Union, get_args, get_origin, get_type_hints

from cdi_plan.exceptions import InputError
from cdi_plan.io.toml import key_line, read_toml
from cdi_rl.presets import PRESETS, method_section

__all__ = [
    "CDI_METHODS",
    "METHODS",
    "CDIConfig",
    "EvalConfig",
    "ICMConfig",
    "Method",
    "RewardsConfig",
    "SACConfig",
    "TaskConfig",
    "TrainConfig",
    "config_from_dict",
    "config_to_dict",
    "load_config",
    "method_rewards",
]

Method = str
"""A learning method: a name of :data:`METHODS` (its presets: :data:`cdi_rl.presets.PRESETS`)."""
METHODS: tuple[str, ...] = tuple(PRESETS)
"""The methods: the paper's four, ``bimodel-paper``, the baselines, the ablations of ``bimodel``."""
CDI_METHODS: tuple[str, ...] = tuple(
    m for m, p in PRESETS.items() if p.get("task", {}).get("scope", "operator") == "operator"
)
"""The methods that learn the failed operator from its failure state (``cdi-adapt``'s); the
others learn the whole task from its start (``[task] scope = "task"``)."""

Combine = Literal["paper", "sum", "extrinsic", "intrinsic"]
Shaping = Literal["none", "machine", "dense"]


@dataclass(frozen=True, slots=True)
class ICMConfig:
    """The Intrinsic Curiosity Module (Pathak et al., 2017)."""

    feature_dim: int = 32
    """Size of the encoding ``φ(s)``."""
    encoder_hidden: tuple[int, ...] = (64,)
    """Hidden layer sizes of the encoder."""
    model_hidden: tuple[int, ...] = (64,)
    """Hidden layer sizes of the inverse and of the forward model."""
    beta: float = 0.2
    """Weight of the forward loss: ``(1 - beta) · L_inverse + beta · L_forward``."""
    eta: float = 1.0
    """Scale of the raw bonus ``eta / 2 · ‖φ̂(s') - φ(s')‖²``."""
    learning_rate: float = 1e-3
    """Adam step size of the ICM."""
    normalise: bool = True
    """Divide the bonus by a running standard deviation of the raw bonuses."""
    clip: float = 5.0
    """Upper bound of the (normalised) bonus; ``0`` disables the clip."""
    update_every: int = 2
    """Update the ICM on every ``k``-th sampled batch (the bonus is computed on every one with
    the current ICM). ``2`` keeps a step with the ICM under 1.25x a plain SAC step (measured:
    1.22x; 1.31x with ``1``); the paper updates the ICM once per episode."""

    def __post_init__(self) -> None:
        _check(0.0 <= self.beta <= 1.0, "icm.beta must lie in [0, 1]")
        _check(self.feature_dim > 0, "icm.feature_dim must be positive")
        _check(min(self.encoder_hidden + self.model_hidden, default=1) > 0,
               "icm.encoder_hidden and icm.model_hidden: layer sizes must be positive")  # fmt: skip
        _check(self.learning_rate > 0, "icm.learning_rate must be positive")
        _check(self.eta >= 0 and self.clip >= 0, "icm.eta and icm.clip may not be negative")
        _check(self.update_every >= 1, "icm.update_every must be at least 1")


SACBackend = Literal["sb3", "sbx"]  # the SACs of [sac] backend (cdi_rl.learning.backends)


@dataclass(frozen=True, slots=True)
class SACConfig:
    """Stable-Baselines3 SAC hyper-parameters for the short tabletop tasks."""

    learning_rate: float = 1e-3
    """Adam step size of actor, critics and entropy coefficient."""
    buffer_size: int = 200_000
    """Replay capacity (transitions)."""
    learning_starts: int = 1_000
    """Uniformly random steps before the first gradient step."""
    batch_size: int = 128
    """Transitions per gradient step."""
    tau: float = 0.01
    """Polyak factor of the target critics."""
    gamma: float = 0.97
    """Discount; short horizons (≤ 100 steps) need less than SB3's 0.99."""
    train_freq: int = 1
    """Env steps between updates."""
    gradient_steps: int = 1
    """Gradient steps per update."""
    ent_coef: str | float = "auto"
    """Entropy coefficient, or ``"auto"`` (learned, SB3's default)."""
    net_arch: tuple[int, ...] = (64, 64)
    """Hidden sizes of actor and critics (2.7x faster than 256x256 on CPU, see docs)."""
    device: str = "cpu"
    """Torch device; small nets run faster on the CPU."""
    backend: SACBackend = "sb3"
    """``"sb3"`` (SB3 on torch, the reference) or ``"sbx"`` (JAX; ``pip install 'cdi[sbx]'``)."""
    torch_threads: int = 1
    """Torch intra-op threads (``torch.set_num_threads``); ``0`` keeps torch's choice. One
    thread is ~30x faster than two on a loaded 2-core machine for these small nets."""

    def __post_init__(self) -> None:
        _check(self.learning_rate > 0, "sac.learning_rate must be positive")
        _check(self.batch_size > 0, "sac.batch_size must be positive")
        _check(self.buffer_size > 0, "sac.buffer_size must be positive")
        _check(self.learning_starts >= 0, "sac.learning_starts may not be negative")
        _check(0 < self.tau <= 1, "sac.tau must lie in (0, 1]")
        _check(0 < self.gamma <= 1, "sac.gamma must lie in (0, 1]")
        _check(self.train_freq >= 1, "sac.train_freq must be at least 1")
        _check(self.gradient_steps >= 1 or self.gradient_steps == -1,
               "sac.gradient_steps must be at least 1 (-1: as many as the env steps)")  # fmt: skip
        _check(_entropy_ok(self.ent_coef), "sac.ent_coef must be 'auto', 'auto_X' or X, X > 0")
        _check(min(self.net_arch, default=1) > 0, "sac.net_arch: layer sizes must be positive")
        _check(self.torch_threads >= 0, "sac.torch_threads may not be negative")


@dataclass(frozen=True, slots=True)
class RewardsConfig:
    """How the reward SAC learns from is computed at sample time."""

    machine: Literal["plan", "goal"] = "plan"
    """``"plan"``: the machine of the imagined plan (one checkpoint per step); ``"goal"``: one
    checkpoint, the failed operator's effects (the sparse task reward)."""
    checkpoint: float = 1.0
    """``R_m`` paid on reaching a checkpoint."""
    goal: float = 1.0
    """Paid in addition on reaching the last checkpoint."""
    step: float = 0.0
    """Paid on every other step of a live machine (e.g. ``-0.01``)."""
    combine: Combine = "paper"
    """``"paper"``: ``R_m`` on a transition that reaches the next checkpoint, else the
    curiosity bonus; ``"sum"``: ``R_m + w·R_int``; ``"extrinsic"``: ``R_m``; ``"intrinsic"``:
    ``w·R_int``."""
    intrinsic_weight: float = 0.01
    """``w``: the weight of the curiosity bonus (the paper's ``R_intrinsic`` is small next to
    the checkpoint rewards)."""
    curiosity: bool = True
    """Train an ICM and compute its bonus (needed by every ``combine`` but ``"extrinsic"``)."""
    crm: bool = True
    """Counterfactual relabelling: each sampled transition is replayed from a machine state
    drawn uniformly among the live ones."""
    shaping: Shaping = "dense"
    """Potential-based shaping ``F = gamma_s·Φ(s',u') - Φ(s,u)``: ``"machine"``:
    ``Φ = sign·κ·d(u)`` (``d(u)``: checkpoints left); ``"dense"``:
    ``Φ = sign·κ·(d(u) - 1 + δ_u(s))`` with ``δ_u`` the gripper's distance to the next
    checkpoint's waypoint over the length of that leg (DESIGN's ``κ·(u - d_u(s)/d_max)``);
    ``"none"``. ``Φ = 0`` on acceptance and ``sign·κ·(d_0 + 2)`` in dead states (below every live
    state, so that dying never pays)."""
    shaping_scale: float = 1.0
    """``κ``: scale of the potential (one leg of the plan is worth ``κ``)."""
    shaping_sign: float = -1.0
    """``sign``: ``-1`` makes ``Φ`` grow towards acceptance (the useful sign); ``+1`` is the
    pitfall kept for experiments (it rewards moving away)."""
    shaping_gamma: float = 1.0
    """``gamma_s`` of the shaping term; ``0`` takes SAC's ``gamma``. Equal discounts give exact
    policy invariance but, with ``Φ < 0``, a living bonus ``(1 - gamma)·|Φ|`` per step as large as
    the progress signal; ``1`` (default) pays exactly the progress ``Φ(s') - Φ(s)`` (see
    docs/learning-stack.md for the measured difference)."""
    terminate_on_dead: bool = True
    """End the episode when the machine can no longer accept (e.g. the can was dropped)."""

    def __post_init__(self) -> None:
        _check(self.shaping_sign in (1.0, -1.0), "rewards.shaping_sign must be +1 or -1")
        _check(0.0 <= self.shaping_gamma <= 1.0, "rewards.shaping_gamma must lie in [0, 1]")
        _check(self.intrinsic_weight >= 0, "rewards.intrinsic_weight may not be negative")
        needs = self.combine != "extrinsic"
        _check(
            self.curiosity or not needs,
            f"rewards.combine = {self.combine!r} needs rewards.curiosity = true",
        )


MAX_SEED = 2**32 - 1
"""The largest seed (NumPy's limit, which SB3 seeds)."""

POOL_TRIES = 10
"""Reset seeds tried per failure state wanted (``cdi_rl.learning.failures.TRIES``)."""


@dataclass(frozen=True, slots=True)
class TaskConfig:
    """The task: the failed operator of a novelty, started in the failure state."""

    world: str = "tabletop"
    """The world (``cdi_rl.envs.world_names()``)."""
    novelty: str = "locked"
    """The novelty injected."""
    failure_seed: int = 0
    """Seed of the base-plan episode whose failure state ``s_f`` the agent meets (and, without
    a ``pool``, every training episode starts from)."""
    horizon: int = 100
    """Steps per episode (time-limit truncation)."""
    record: bool = True
    """Record the symbolic transitions experienced (``transitions.jsonl``, for the learner)."""
    pool: int = 0
    """Failure states sampled from other episodes to train from (``cdi_rl.learning.failures``;
    training episodes reset into uniform draws); 0: every episode starts in ``s_f``."""
    held_out: int = 0
    """Held-out failure states every evaluation runs once from (the same for every method and
    learning seed; disjoint from the pool); 0: evaluate from ``s_f``."""
    pool_seed: int = 1_000
    """First reset seed of the pool's episodes (seeds ``pool_seed, pool_seed + 1, ...``)."""
    held_out_seed: int = 100_000
    """First reset seed of the held-out episodes."""
    scope: Literal["operator", "task"] = "operator"
    """What ``cdi-train`` learns: ``operator``, the failed operator from its failure states (to
    ``β``); ``task``, the whole task from each episode's start (to the task's goal; the pure-RL
    baselines ``sac-task`` and ``ltlgo``: training episodes start where the pool's episodes
    start, evaluations where the held-out ones do). ``cdi-adapt`` takes ``operator`` only."""

    def __post_init__(self) -> None:
        _check(self.horizon > 0, "task.horizon must be positive")
        _check(self.pool >= 0 and self.held_out >= 0, "task.pool and task.held_out must be >= 0")
        _check(min(self.pool_seed, self.held_out_seed, self.failure_seed) >= 0, "negative seed")
        pool = range(self.pool_seed, self.pool_seed + POOL_TRIES * self.pool)
        held = range(self.held_out_seed, self.held_out_seed + POOL_TRIES * self.held_out)
        _check(not (set(pool) & set(held)), f"task.pool_seed and task.held_out_seed ranges "
               f"overlap: the pool tries seeds {pool.start}-{pool.stop - 1}, the held-out set "
               f"{held.start}-{held.stop - 1}")  # fmt: skip
        _check(self.failure_seed not in held, "task.failure_seed is one of the held-out seeds")


@dataclass(frozen=True, slots=True)
class EvalConfig:
    """Periodic evaluation and checkpoints."""

    every: int = 2_000
    """Env steps between evaluations (also after the last step)."""
    episodes: int = 1
    """Episodes per evaluation. The task starts in one state and the policy is deterministic,
    so one episode decides; more only help with several failure states or stochastic worlds."""
    checkpoint_every: int = 5_000
    """Env steps between checkpoints (policy, optimisers, replay, ICM, machine, RNGs)."""

    def __post_init__(self) -> None:
        _check(self.every > 0 and self.episodes > 0, "eval.every and eval.episodes must be > 0")
        _check(self.checkpoint_every > 0, "eval.checkpoint_every must be positive")


@dataclass(frozen=True, slots=True)
class CDIConfig:
    """Curiosity-Driven Imagination (``cdi-adapt``; ``cdi-train`` ignores this section)."""

    eta: float = 0.8
    """Success rate of the deterministic policy (``[eval]``) at which the operator is
    abstracted and learning stops."""
    theta: float = 1.05
    """The cost rule's factor ``θ``."""
    window: int = 5
    """The cost rule's window ``T_e`` (episodes)."""
    replan_base: float = 2.0
    """``f_p``: re-plan at episodes ``0, s, s·b, s·b², ...`` (``b`` this ratio) ..."""
    replan_scale: float = 1.0
    """... with ``s`` this first episode."""
    replan_on_change: int = 1_000
    """Also re-plan when ``sigma_im`` changed and this many env steps passed since the last
    plan (0: only on the schedule). An ENHSP call costs about a second (JVM start)."""
    patience: int = 3_000
    """Env steps a step of the imagined plan may be attempted in all without being achieved:
    then a learned operator counts as failed and a hypothesis gets twice as dear (0: never;
    known operators are left to the θ rule)."""
    slots: int = 10
    """Width of the machine one-hot: the longest imagined plan used has ``slots - 2`` steps."""
    hypotheses: bool = True
    """Offer the failed operator's imagined repairs (``cdi_plan.imagine.hypotheses``)."""
    delegate_repairs: bool = True
    """Once a repair is confirmed, learn only to reach its preconditions: ``o_f``'s executor
    runs the rest (``o_discovery`` prepares the repaired operator, both join the domain)."""
    delegate_needs: Literal["all", "seen"] = "all"
    """What of the rest of the plan's needs the delegated ``β`` keeps beside the repair's
    preconditions: ``all`` (``cdi_plan.regress.before``), or ``seen``, those that held where
    the repair was confirmed (a need that cannot hold with the repair's preconditions, an open
    hand while holding the key, is left to the re-plan after the discovered operator)."""
    test_repairs: bool = True
    """Run the failed operator's executor where a repair's literal first holds (a snapshot,
    replayed on a copy of the world at the episode's end): confirmed or refuted."""
    prior_episodes: int = 3
    """Episodes of the base plan in the base world recorded as prior experience (``T_k``)."""
    planner: str = "enhsp-opt"
    """The engine of the task and imaginary plans (``cdi-plan --planner`` names). Cost-optimal
    by default: the θ rule and the dearer hypotheses act through operator costs, which a
    satisficing search (``enhsp``) mostly ignores."""
    planner_timeout: float = 30.0
    """Seconds per plan."""
    planner_fallback: str = "enhsp"
    """The engine tried when ``planner`` times out (``""``: none)."""
    explore: Literal["landmarks", "none"] = "landmarks"
    """``"landmarks"``: before learning, poke every perceived landmark from ``s_f``
    (:mod:`cdi_rl.cdi.exploration`; the steps count towards the budget); ``"none"``: curiosity
    alone."""

    def __post_init__(self) -> None:
        _check(0.0 < self.eta <= 1.0, "cdi.eta must lie in (0, 1]")
        _check(self.theta > 0 and self.window > 0, "cdi.theta and cdi.window must be > 0")
        _check(self.replan_base > 1 and self.replan_scale > 0, "cdi.replan_base must be > 1")
        _check(self.slots >= 3, "cdi.slots must be at least 3")
        _check(self.prior_episodes >= 0 and self.replan_on_change >= 0, "negative count")


@dataclass(frozen=True, slots=True)
class TrainConfig:
    """A whole training run."""

    method: Method = "bimodel"
    """Learning method; presets ``[rewards]`` (:func:`method_rewards`)."""
    steps: int = 50_000
    """Env steps in all."""
    seed: int = 0
    """Seed of SAC, the ICM and the env."""
    task: TaskConfig = field(default_factory=TaskConfig)
    """The task."""
    sac: SACConfig = field(default_factory=SACConfig)
    """SAC."""
    icm: ICMConfig = field(default_factory=ICMConfig)
    """Curiosity."""
    rewards: RewardsConfig = field(default_factory=RewardsConfig)
    """Reward computation."""
    eval: EvalConfig = field(default_factory=EvalConfig)
    """Evaluation and checkpoints."""
    cdi: CDIConfig = field(default_factory=CDIConfig)
    """Curiosity-Driven Imagination (used by ``cdi-adapt`` only)."""

    def __post_init__(self) -> None:
        _check(self.method in METHODS, f"method must be one of {', '.join(METHODS)}")
        _check(self.steps > 0, "steps must be positive")
        _check(0 <= self.seed <= MAX_SEED, f"'seed' must lie in [0, {MAX_SEED}], not {self.seed}")


def method_rewards(method: str, overrides: Mapping[str, Any] | None = None) -> RewardsConfig:
    """Return the ``[rewards]`` preset of ``method`` with ``overrides`` applied.

    :raises InputError: an unknown method or key.
    """
    return _build(RewardsConfig, method_section(method, "rewards", overrides), "rewards", None)


def config_from_dict(
    data: Mapping[str, Any], *, path: str | None = None, **overrides: Any
) -> TrainConfig:
    """Build a :class:`TrainConfig` from nested mappings (as TOML gives).

    ``overrides`` (``method``, ``steps``, ``seed``, ``novelty``, ``world``; ``None`` values
    ignored) win over ``data``. The method's presets are applied under ``[task]``, ``[rewards]``
    and ``[cdi]`` (:data:`AIDS`); the config's own keys win over them.

    :raises InputError: an unknown key or a value of the wrong type, named with its section.
    """
    top = dict(data)
    sections = {f.name for f in fields(TrainConfig) if is_dataclass(f.default_factory)}
    for key in ("novelty", "world"):
        if overrides.get(key) is not None:
            top["task"] = {**dict(top.get("task", {})), key: overrides.pop(key)}
    top.update({k: v for k, v in overrides.items() if v is not None})
    method = top.get("method", _default("method"))
    built = {k: v for k, v in top.items() if k not in sections}
    if method not in METHODS:
        raise InputError(f"unknown method {method!r}; known: {', '.join(METHODS)}", path=path)
    for name in sections - {"task", "rewards", "cdi"}:
        if name in top:
            built[name] = _build(_section_type(name), _table(top[name], name, path), name, path)
    for name in ("task", "rewards", "cdi"):  # the method's presets, the config's keys over them
        table = method_section(method, name, _table(top.get(name, {}), name, path))
        built[name] = _build(_section_type(name), table, name, path)
    return _build(TrainConfig, built, "", path)


def load_config(path: str | Path, **overrides: Any) -> TrainConfig:
    """Read a TOML file into a :class:`TrainConfig` (see :func:`config_from_dict`).

    :raises InputError: the file is missing, not UTF-8, not TOML, or has an unknown key or a
        bad value.
    """
    data, text = read_toml(path)
    try:
        return config_from_dict(data, path=str(path), **overrides)
    except InputError as e:
        raise e.located(str(path), key_line(text, e.message)) from None


def config_to_dict(config: Any) -> dict[str, Any]:
    """Return a config as nested plain dicts (tuples as lists), ready for TOML or JSON."""
    out: dict[str, Any] = {}
    for f in fields(config):
        value = getattr(config, f.name)
        if is_dataclass(value):
            out[f.name] = config_to_dict(value)
        else:
            out[f.name] = list(value) if isinstance(value, tuple) else value
    return out


# -- building -----------------------------------------------------------------------------

T = TypeVar("T")


def _default(name: str) -> Any:
    return next(f.default for f in fields(TrainConfig) if f.name == name)


def _section_type(name: str) -> type[Any]:
    hints = get_type_hints(TrainConfig)
    return hints[name]  # type: ignore[no-any-return]


def _table(value: Any, name: str, path: str | None) -> dict[str, Any]:
    if dataclasses.is_dataclass(value):
        return {f.name: getattr(value, f.name) for f in fields(value)}
    if not isinstance(value, Mapping):
        raise InputError(f"'{name}' must be a table, not {value!r}", path=path)
    return dict(value)


def _build(cls: type[T], data: Mapping[str, Any], section: str, path: str | None) -> T:
    hints = get_type_hints(cls)
    known = [f.name for f in fields(cls)]  # type: ignore[arg-type]
    kwargs: dict[str, Any] = {}
    for key, value in data.items():
        name = f"{section}.{key}" if section else key
        if key not in known:
            raise InputError(f"unknown key '{name}'; known: {', '.join(known)}", path=path)
        kwargs[key] = _coerce(value, hints[key], name, path)
    try:
        return cls(**kwargs)
    except ValueError as e:
        raise InputError(str(e), path=path) from e


def _coerce(value: Any, hint: Any, name: str, path: str | None) -> Any:
    if is_dataclass(value) or (isinstance(hint, type) and is_dataclass(hint)):
        return value
    origin = get_origin(hint)
    if origin is Literal:
        if value not in get_args(hint):
            allowed = ", ".join(repr(a) for a in get_args(hint))
            raise InputError(f"'{name}' must be one of {allowed}, not {value!r}", path=path)
        return value
    if origin is tuple:
        if not isinstance(value, (list, tuple)):
            raise InputError(f"'{name}' must be a list, not {value!r}", path=path)
        item = get_args(hint)[0]
        return tuple(_coerce(v, item, f"{name}[]", path) for v in value)
    if origin in (Union, types.UnionType):
        for arm in get_args(hint):
            try:
                return _coerce(value, arm, name, path)
            except InputError:
                continue
        raise InputError(f"'{name}' has the wrong type: {value!r}", path=path)
    return _scalar(value, hint, name, path)


def _scalar(value: Any, hint: Any, name: str, path: str | None) -> Any:
    if hint is float and isinstance(value, (int, float)) and not isinstance(value, bool):
        if not math.isfinite(value):
            raise InputError(f"'{name}' must be a finite number, not {value!r}", path=path)
        return float(value)
    if hint in (int, str, bool) and type(value) is hint:
        return value
    expected = getattr(hint, "__name__", str(hint))
    raise InputError(f"'{name}' must be {expected}, not {value!r}", path=path)


def _entropy_ok(value: str | float) -> bool:
    """Return whether ``value`` is an entropy coefficient: ``auto``, ``auto_X`` or ``X > 0``."""
    if isinstance(value, str):
        m = re.fullmatch(r"auto(?:_(\d*\.?\d+(?:[eE]-?\d+)?))?", value)
        return m is not None and (m.group(1) is None or float(m.group(1)) > 0)
    return value > 0


def _check(ok: bool, message: str) -> None:
    if not ok:
        raise ValueError(message)
