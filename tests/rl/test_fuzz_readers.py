"""Fuzzing the learning side's readers: TOML configs and experiments, reward-machine JSON.

Random bytes, random TOML or JSON and mutated valid files give a clean parse or one
:class:`~cdi_plan.exceptions.InputError` (one line, naming the file), never another exception;
the commands exit 0 or 2 with one line. Bounded (deadline off, a few hundred examples in all) so
that the file runs in seconds.
"""

from __future__ import annotations

import json
import math
import tempfile
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from click.testing import CliRunner
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from cdi_plan.exceptions import InputError
from cdi_plan.model import FluentMap, State, parse_atom
from cdi_rl.cli.experiment import main as experiment_main
from cdi_rl.cli.rm import main as rm_main
from cdi_rl.cli.train import main as train_main
from cdi_rl.configs import TrainConfig, config_to_dict, load_config
from cdi_rl.experiments.grid import Experiment, load_experiment
from cdi_rl.rm.io import read_json, to_dict
from cdi_rl.rm.machine import RewardMachine
from tests.plan.test_fuzz_readers import mutated

ROOT = Path(__file__).resolve().parents[2]
FAST = settings(
    max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow], database=None
)
CLI = settings(max_examples=20, deadline=None, database=None)

CONFIGS = [
    "[sac]\nlearning_starts = 60\nbatch_size = 16\nnet_arch = [16, 16]\n[icm]\nfeature_dim = 4\n"
    "encoder_hidden = [8]\n[eval]\nevery = 100\ncheckpoint_every = 100\n[task]\nhorizon = 40\n",
    "method = 'prm'\nsteps = 10\n[task]\nnovelty = 'hole'\n[sac]\nnet_arch = [8]\nent_coef = 0.1\n",
    "[cdi]\neta = 0.5\nplanner = 'enhsp'\n[rewards]\nshaping = 'machine'\n",
]
EXPERIMENTS = [(ROOT / "experiments" / f"{n}.toml").read_text() for n in ("small", "hard")]
SECTIONS = {k: v for k, v in config_to_dict(TrainConfig()).items() if isinstance(v, dict)}
TOP_KEYS = [k for k in config_to_dict(TrainConfig()) if k not in SECTIONS]
GRID_KEYS = ["name", "worlds", "novelties", "methods", "seeds", "budget", "eval_every", "n_eval",
             "threshold", "train", "overrides"]  # fmt: skip


# -- random TOML ------------------------------------------------------------------------------

SCALARS = (
    st.integers(-(2**63), 2**63 - 1)
    | st.floats(allow_nan=True, allow_infinity=True)
    | st.booleans()
    | st.text(max_size=8)
    | st.sampled_from(["auto", "auto_0.1", "locked", "tabletop", "paper", "dense", "bimodel"])
)
VALUES = SCALARS | st.lists(SCALARS, max_size=3)


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return "nan" if math.isnan(value) else "inf" if value == math.inf else \
            "-inf" if value == -math.inf else repr(value)  # fmt: skip
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, list):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{ " + ", ".join(f"{json.dumps(k)} = {_toml_value(v)}" for k, v in value.items()) \
            + " }"  # fmt: skip
    return str(value)


def _toml(top: dict[str, Any], tables: dict[str, dict[str, Any]]) -> str:
    lines = [f"{json.dumps(k)} = {_toml_value(v)}" for k, v in top.items()]
    for name, table in tables.items():
        lines += [f"[{json.dumps(name)}]"] + [
            f"{json.dumps(k)} = {_toml_value(v)}" for k, v in table.items()
        ]
    return "\n".join(lines) + "\n"


@st.composite
def config_toml(draw: st.DrawFn) -> str:
    """Return TOML over cdi-train's keys (and a few unknown ones) with random values."""
    keys = st.sampled_from([*TOP_KEYS, "extra"])
    top = draw(st.dictionaries(keys, VALUES | st.sampled_from(["sac", "prm"]), max_size=3))
    names = st.sampled_from([*SECTIONS, "nope"])
    tables: dict[str, dict[str, Any]] = {}
    for name in draw(st.lists(names, max_size=3, unique=True)):
        fields = st.sampled_from([*SECTIONS.get(name, {}), "typo"])
        tables[name] = draw(st.dictionaries(fields, VALUES, max_size=4))
    return _toml({k: v for k, v in top.items() if k not in tables}, tables)


@st.composite
def experiment_toml(draw: st.DrawFn) -> str:
    """Return TOML over an experiment's keys with random (and some plausible) values."""
    plausible = {
        "worlds": st.just(["tabletop"]), "novelties": st.just(["locked", "hole"]),
        "methods": st.sampled_from([["sac"], ["bimodel", "her"], ["prm-oracle"]]),
        "seeds": st.sampled_from([1, 2, [0, 3]]), "budget": st.just(100),
        "eval_every": st.just(50),
    }  # fmt: skip
    top: dict[str, Any] = {}
    for key in GRID_KEYS[:-2]:
        if draw(st.booleans()):
            top[key] = draw(plausible.get(key, VALUES) if draw(st.booleans()) else VALUES)
    sections = st.sampled_from([*SECTIONS, "steps", "seed"])
    for key in ("train", "overrides"):
        if draw(st.booleans()):
            table = {s: draw(st.dictionaries(st.sampled_from([*SECTIONS.get(s, {}), "x"]), VALUES,
                                             max_size=2) | VALUES)
                     for s in draw(st.lists(sections, max_size=2, unique=True))}  # fmt: skip
            top[key] = {"sac": table} if key == "overrides" else table
    return _toml(top, {})


# -- random JSON ------------------------------------------------------------------------------

JSON_VALUES = st.recursive(
    st.none() | st.booleans() | st.integers() | st.floats() | st.text(max_size=8),
    lambda inner: (
        st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=6), inner, max_size=3)
    ),
    max_leaves=10,
)
FORMULAS = st.sampled_from(["(at can bin)", "F (at can bin)", "(a) & X (b)", "((", "G",
                            "(d can) < 3", "true", ""]) | st.text(max_size=6)  # fmt: skip
EDGES = st.fixed_dictionaries(
    {},
    optional={"source": st.integers(-1, 3) | JSON_VALUES, "target": st.integers(-1, 3),
              "guard": FORMULAS, "reward": st.floats() | st.integers() | JSON_VALUES},
)  # fmt: skip
MACHINES = st.fixed_dictionaries(
    {"format": st.sampled_from(["cdi-reward-machine/1", "other"])},
    optional={
        "atoms": st.lists(FORMULAS, max_size=3) | JSON_VALUES,
        "initial": st.integers(-1, 3) | JSON_VALUES,
        "accepting": st.lists(st.integers(-1, 3) | JSON_VALUES, max_size=2),
        "states": st.lists(FORMULAS, max_size=3) | JSON_VALUES,
        "edges": st.lists(EDGES, max_size=3) | JSON_VALUES,
    },
)


def _state(*facts: str) -> State:
    return State(frozenset(parse_atom(a) for a in facts), FluentMap({}))


MACHINE_JSON = json.dumps(
    to_dict(RewardMachine.from_plan(
        [_state("(at can pick)"), _state("(grasped can)"), _state("(at can bin)")],
        [parse_atom("(grab can)"), parse_atom("(put can)")],
    )),
    indent=1,
)  # fmt: skip


# -- the checks ---------------------------------------------------------------------------------


@contextmanager
def _file(content: str | bytes, name: str) -> Iterator[Path]:
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / name
        if isinstance(content, bytes):
            path.write_bytes(content)
        else:
            path.write_text(content, encoding="utf-8", errors="surrogatepass")
        yield path


def _read(read: Callable[[Path], object], content: str | bytes, name: str) -> object:
    """Return what ``read`` makes of the file, or ``None`` after a clean InputError."""
    with _file(content, name) as path:
        try:
            return read(path)
        except InputError as e:
            assert e.path == str(path), (e.path, str(e))
            assert "\n" not in str(e) and e.message, str(e)
            return None


def _config(content: str | bytes) -> None:
    result = _read(load_config, content, "c.toml")
    assert result is None or isinstance(result, TrainConfig)


def _experiment(content: str | bytes) -> None:
    result = _read(load_experiment, content, "e.toml")
    assert result is None or isinstance(result, Experiment)


def _machine(content: str | bytes) -> None:
    result = _read(read_json, content, "m.json")
    assert result is None or isinstance(result, RewardMachine)


@FAST
@given(st.binary(max_size=120))
def test_random_bytes(data: bytes) -> None:
    _config(data)
    _experiment(data)
    _machine(data)


@FAST
@given(config_toml())
def test_random_configs(text: str) -> None:
    _config(text)


@FAST
@given(mutated(CONFIGS))
def test_mutated_configs(text: str) -> None:
    _config(text)


@FAST
@given(experiment_toml() | mutated(EXPERIMENTS))
def test_random_and_mutated_experiments(text: str) -> None:
    _experiment(text)


@FAST
@given(MACHINES | JSON_VALUES)
def test_random_machines(value: object) -> None:
    _machine(json.dumps(value, allow_nan=True))


@FAST
@given(mutated([MACHINE_JSON]))
def test_mutated_machines(text: str) -> None:
    _machine(text)


def test_the_valid_files_read() -> None:
    assert all(isinstance(_read(load_config, t, "c.toml"), TrainConfig) for t in CONFIGS)
    assert all(isinstance(_read(load_experiment, t, "e.toml"), Experiment) for t in EXPERIMENTS)
    assert isinstance(_read(read_json, MACHINE_JSON, "m.json"), RewardMachine)


def _one_line(args: list[str], main: Any, name: str, codes: tuple[int, ...]) -> None:
    res = CliRunner().invoke(main, args)
    assert res.exception is None or isinstance(res.exception, SystemExit), res.exception
    assert res.exit_code in codes, (res.exit_code, res.stderr)
    if res.exit_code == 2:
        assert res.stderr.startswith(f"{name}: ") and res.stderr.count("\n") == 1, res.stderr


@CLI
@given(config_toml() | mutated(CONFIGS) | st.binary(max_size=60))
def test_cdi_train_exits_2_with_one_line_on_any_config(content: str | bytes) -> None:
    with _file(content, "c.toml") as path:  # --novelty base: a good config is refused too
        args = ["--config", str(path), "--novelty", "base", "--out", str(path.parent / "r")]
        _one_line(args, train_main, "cdi-train", (2,))
        assert not (path.parent / "r").exists()


@CLI
@given(experiment_toml() | mutated(EXPERIMENTS) | st.binary(max_size=60))
def test_cdi_experiment_exits_0_or_2_with_one_line(content: str | bytes) -> None:
    with _file(content, "e.toml") as path:
        _one_line([str(path), "--dry-run", "--out", str(path.parent / "o")], experiment_main,
                  "cdi-experiment", (0, 2))  # fmt: skip


@CLI
@given(mutated([MACHINE_JSON]) | st.binary(max_size=60).map(lambda b: b.decode("latin-1")))
def test_cdi_rm_exits_0_or_2_with_one_line(text: str) -> None:
    with _file(text, "m.json") as path:
        _one_line([str(path)], rm_main, "cdi-rm", (0, 2))
