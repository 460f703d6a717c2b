"""The operator learner on public IPC domains it was not built on: cdi vs SAM / N-SAM.

Classical and numeric domains of ``pypddl-datasets`` 0.0.18 (``DOMAINS`` below; none of them is
in ``tests/fixtures`` or in the other benchmarks), each with its generator's small training
problems and larger test problems. Per domain:

1. the true domain solves the test problems (the ceiling: ``true`` rows);
2. ``cdi-walk`` walks the training problems (``--transitions``, ``--seed``);
3. **labelled**: ``cdi-learn-ops`` and SAM (classical) or N-SAM (numeric) learn from the same
   walk; precision / recall against the true domain (``cdi_plan.evaluate``), and the solving
   check on the test problems (ENHSP, every plan replayed in the true domain: ``valid`` or
   ``invalid``);
4. **effects**: the same walk without its action labels, ``cdi-learn-ops --mode effects``; each
   test problem planned with that domain, every imagined step checked against the true domain
   (``realise.py``: some true action must lead to exactly the imagined next state).

Times: cdi's is ``cdi-learn-ops`` end to end (a fresh process: start-up, imports, reading,
learning, writing), wall clock; SAM's and N-SAM's is their learner call alone
(``learn_action_model``, in their own venv, parsing and imports excluded), wall clock, measured
in the same run. The generators (GPL) and n-sam run in the separate venv ``--probe``; nothing of
them is imported here. Usage::

    python benchmarks/bench_ipc.py [--kind classical numeric] [--domains childsnack ...]
        [--transitions 1000] [--seed 0] [--timeout 60] [--work /tmp/bench_ipc] [--json F]
        [--no-sam] [--no-effects] [--from-json F]
"""

from __future__ import annotations

import argparse
import datetime
import json
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
from bench_numeric import _cdi, learn_cdi, learn_nsam, probe_problem, score, walk  # noqa: E402
from bench_up_numeric import defined, undefined_numeric  # noqa: E402
from bench_vs_sam import _learn_sam  # noqa: E402
from sam_adapter import jsonl_to_trajectories  # noqa: E402


@dataclass(frozen=True)
class Spec:
    """One benchmark domain: its generator's training and test problems."""

    kind: str  # "classical" or "numeric"
    train: tuple[dict[str, Any], ...]
    test: tuple[dict[str, Any], ...]
    module: str = ""  # the generator package, if not the domain's name


def _c(train: list[dict[str, Any]], test: list[dict[str, Any]]) -> Spec:
    return Spec("classical", tuple(train), tuple(test))


def _n(train: list[dict[str, Any]], test: list[dict[str, Any]]) -> Spec:
    return Spec("numeric", tuple(train), tuple(test))


def _each(keys: str, *rows: tuple[Any, ...], seeded: bool = True) -> list[dict[str, Any]]:
    """Return generator parameters: ``keys`` named by the columns of ``rows``.

    With ``seeded``, a row without its own ``seed`` gets its position (1, 2, ...).
    """
    names = keys.split()
    out = []
    for i, row in enumerate(rows):
        params = dict(zip(names, row, strict=True))
        out.append(params | ({"seed": i + 1} if seeded and "seed" not in params else {}))
    return out


# Training problems are small, test problems larger (seeds 101+ for the tests); every test was
# checked to be solved by the true domain with ENHSP within a few seconds on this machine.
DOMAINS: dict[str, Spec] = {
    # --- classical
    "barman": _c(
        _each("num_cocktails num_ingredients num_shots", (1, 2, 2), (1, 2, 3)),
        _each("num_cocktails num_ingredients num_shots seed", (1, 3, 3, 101), (2, 3, 3, 102)),
    ),
    "childsnack": _c(
        _each("num_children num_trays gluten_factor", (2, 1, 0.5), (3, 2, 0.4), (3, 2, 0.7)),
        _each("num_children num_trays gluten_factor seed", (3, 2, 0.4, 101), (4, 2, 0.5, 102)),
    ),
    "driverlog": _c(
        _each("num_locations num_drivers num_packages num_trucks", (3, 1, 2, 1), (4, 2, 2, 2)),
        _each(
            "num_locations num_drivers num_packages num_trucks seed",
            (5, 2, 3, 2, 101),
            (5, 2, 4, 2, 102),
            (6, 3, 5, 2, 103),
        ),
    ),
    "goldminer": _c(
        _each("num_rows num_cols", (2, 3), (3, 3)),
        _each("num_rows num_cols seed", (3, 4, 101), (4, 4, 102)),
    ),
    "gripper": _c(
        _each("num_balls", (2,), (3,), seeded=False),
        _each("num_balls", (5,), (6,), (8,), seeded=False),
    ),
    "hiking": _c(
        _each("num_couples num_cars num_places", (1, 2, 3), (2, 2, 3)),
        _each("num_couples num_cars num_places seed", (2, 2, 4, 101), (2, 3, 4, 102)),
    ),
    "logistics": _c(
        _each("num_cities city_size num_packages num_airplanes", (2, 2, 2, 1), (2, 2, 3, 1)),
        _each(
            "num_cities city_size num_packages num_airplanes seed",
            (3, 2, 4, 1, 101),
            (3, 3, 5, 2, 102),
        ),
    ),
    "parking": _c(
        _each("num_curbs num_cars", (3, 2), (3, 3)),
        _each("num_curbs num_cars seed", (4, 5, 101), (5, 6, 102)),
    ),
    "sokoban": _c(
        _each("width height num_floor num_stones", (5, 5, 7, 1), (5, 5, 8, 1)),
        _each("width height num_floor num_stones seed", (6, 6, 12, 2, 101), (6, 6, 14, 2, 102)),
    ),
    "tidybot": _c(
        _each("world_size num_tables cupboard_size", (4, 1, 3), (5, 1, 3)),
        _each("world_size num_tables cupboard_size seed", (6, 2, 3, 101), (6, 2, 3, 102)),
    ),
    "mystery": _c(
        _each(
            "num_locations num_vehicles num_cargos num_fuel_levels num_space_levels num_goals",
            (3, 1, 2, 4, 2, 1),
            (4, 2, 2, 4, 2, 2),
        ),
        _each(
            "num_locations num_vehicles num_cargos num_fuel_levels num_space_levels num_goals seed",
            (4, 2, 3, 5, 3, 2, 3),
            (5, 2, 3, 6, 3, 2, 4),
        ),
    ),
    "grid": _c(
        _each("width height", (3, 2), (3, 3)), _each("width height seed", (4, 3, 101), (4, 4, 102))
    ),
    "termes": _c(
        _each("size_x size_y min_height max_height num_towers", (3, 3, 1, 1, 1), (3, 3, 1, 2, 1)),
        _each(
            "size_x size_y min_height max_height num_towers seed",
            (4, 3, 2, 2, 1, 101),
            (4, 4, 2, 2, 2, 102),
        ),
    ),
    "tpp": _c(
        _each(
            "num_products num_markets num_trucks num_depots max_level",
            (1, 1, 1, 1, 2),
            (2, 2, 1, 1, 2),
        ),
        _each(
            "num_products num_markets num_trucks num_depots max_level seed",
            (3, 2, 1, 1, 3, 101),
            (4, 3, 2, 1, 3, 102),
        ),
    ),
    "visitall": _c(
        _each("width height", (2, 2), (3, 2)),
        _each("width height seed", (3, 3, 101), (4, 4, 102), (5, 4, 103)),
    ),
    "woodworking": _c(
        _each("num_parts num_machines", (1, 1), (2, 1)),
        _each("num_parts num_machines seed", (2, 2, 101), (3, 2, 102)),
    ),
    # --- numeric
    "block_grouping": _n(
        _each("size num_blocks num_colours", (2, 2, 2), (3, 3, 2)),
        _each("size num_blocks num_colours seed", (3, 4, 2, 101), (4, 5, 3, 102)),
    ),
    "delivery": _n(
        _each("num_rooms num_items num_bots num_arms", (2, 1, 1, 1), (3, 2, 1, 2)),
        _each("num_rooms num_items num_bots num_arms seed", (4, 3, 2, 2, 101), (5, 4, 2, 2, 102)),
    ),
    "drone": _n(
        _each("size_x size_y size_z", (2, 1, 1), (2, 2, 1), seeded=False),
        _each("size_x size_y size_z", (3, 2, 1), (3, 3, 1), seeded=False),
    ),
    "expedition": _n(
        _each("num_waypoints num_sleds", (2, 1), (3, 1), seeded=False),
        _each("num_waypoints num_sleds", (4, 1), (5, 2), seeded=False),
    ),
    "ext_plant_watering": _n(
        _each("size num_plants num_agents", (3, 1, 1), (3, 2, 1), (4, 2, 2)),
        _each("size num_plants num_agents seed", (4, 2, 2, 101), (5, 3, 2, 102)),
    ),
    "fo_counters": _n(
        _each("num_counters", (2,), (3,), seeded=False),
        _each("num_counters", (4,), (6,), seeded=False),
    ),
    "factory_robot": _n(
        _each("num_robots num_stations workload max_temp", (1, 3, 10, 20), (2, 4, 15, 20)),
        _each(
            "num_robots num_stations workload max_temp seed",
            (2, 4, 30, 30, 101),
            (2, 5, 40, 30, 102),
        ),
    ),
    "forestfire": _n(
        _each("width height", (3, 3), (5, 3)),
        _each("width height seed", (5, 4, 101), (5, 5, 102)),
    ),
    "markettrader": _n(
        _each("num_markets", (2,), (3,)), _each("num_markets seed", (3, 101), (4, 102))
    ),
    "mprime": _n(
        _each(
            "num_locations num_vehicles num_cargos num_fuel_levels num_space_levels num_goals",
            (3, 1, 2, 3, 2, 1),
            (4, 2, 2, 3, 2, 2),
        ),
        _each(
            "num_locations num_vehicles num_cargos num_fuel_levels num_space_levels num_goals seed",
            (4, 2, 3, 4, 3, 2, 101),
            (5, 2, 3, 4, 3, 2, 102),
        ),
    ),
    "pathwaysmetric": _n(
        _each("min_reactions num_goals", (3, 1), (4, 1)),
        _each("min_reactions num_goals seed", (5, 1, 101), (6, 2, 102)),
    ),
    "rover": _n(
        _each(
            "num_rovers num_waypoints num_objectives num_cameras num_goals",
            (1, 3, 1, 1, 1),
            (2, 4, 2, 2, 2),
        ),
        _each(
            "num_rovers num_waypoints num_objectives num_cameras num_goals seed",
            (1, 4, 1, 1, 2, 101),
            (2, 4, 2, 1, 2, 102),
        ),
    ),
    "settlersnumeric": _n(
        _each("num_locations num_vehicles num_goals", (2, 1, 1), (3, 1, 1)),
        _each("num_locations num_vehicles num_goals seed", (3, 1, 2, 101), (4, 2, 2, 102)),
    ),
    "sugar": _n(
        _each("num_mills num_goals", (2, 1), (2, 1)),
        _each("num_mills num_goals seed", (2, 2, 101), (3, 2, 102)),
    ),
    "tpp_numeric": Spec(
        "numeric",
        tuple(_each("num_markets num_goods", (1, 1), (2, 2))),
        tuple(_each("num_markets num_goods seed", (2, 3, 101), (3, 4, 102))),
        module="tpp",
    ),
    "petri_net": _n(
        _each("net", ("mesh",), ("mesh",)), _each("net seed", ("mesh", 101), ("mesh", 102))
    ),
    "rainbowttles": _n(
        _each("num_colours num_spare scramble_steps", (2, 1, 3), (2, 2, 5)),
        _each("num_colours num_spare scramble_steps seed", (3, 2, 6, 101), (3, 2, 8, 102)),
    ),
    "line_exchange_snp": _n(
        _each("num_robots mean_load spread segment", (2, 3, 2, 2), (3, 3, 2, 2)),
        _each("num_robots mean_load spread segment seed", (3, 5, 3, 3, 101), (4, 5, 3, 3, 102)),
    ),
    "ztalloc_sum": _n(
        _each("num_registers target", (1, 4), (2, 6)),
        _each("num_registers target seed", (2, 12, 101), (2, 20, 102)),
    ),
    "coins": _n(
        _each("target", (5,), (8,), seeded=False), _each("target", (20,), (31,), seeded=False)
    ),
    "gear_car": _n(
        _each("num_gears distance", (2, 10), (3, 20), seeded=False),
        _each("num_gears distance", (3, 40), (4, 60), seeded=False),
    ),
}

_GENERATE = """
import importlib, json, shutil, sys
from pathlib import Path
spec = json.loads(sys.argv[1])
gen = importlib.import_module(spec["module"] + ".generator")
out = Path(spec["out"])
shutil.copy(Path(gen.__file__).parent / "domain.pddl", out / "domain.pddl")
for name, params in spec["problems"].items():
    (out / (name + ".pddl")).write_text(gen.make_problem(**params))
"""


def generate(probe: str, name: str, spec: Spec, out: Path) -> tuple[list[Path], list[Path]]:
    """Write domain.pddl, p*.pddl (training) and t*.pddl (test) under ``out``.

    A numeric fluent a problem leaves undefined is set to 0 (``cdi-walk``'s simulator needs
    every one; in these domains they are read only where a precondition rules them out, as
    ``(drive-cost ?m ?m)``): the same files go to every learner and to the true domain.
    """
    problems = {f"p{i}": p for i, p in enumerate(spec.train)}
    problems |= {f"t{i}": p for i, p in enumerate(spec.test)}
    out.mkdir(parents=True, exist_ok=True)
    module = f"pypddl_datasets.generators.{spec.kind}.ipc.{spec.module or name}"
    payload = json.dumps({"module": module, "out": str(out), "problems": problems})
    r = subprocess.run([probe, "-c", _GENERATE, payload], capture_output=True, text=True)
    if r.returncode:
        raise RuntimeError(f"generator for {name} failed: {r.stderr.strip()[-300:]}")
    train, tests = sorted(out.glob("p*.pddl")), sorted(out.glob("t*.pddl"))
    if spec.kind == "numeric":
        for problem in [*train, *tests]:
            missing = undefined_numeric(out / "domain.pddl", problem)
            problem.write_text(defined(problem.read_text(encoding="utf-8"), missing))
    return train, tests


def strip_actions(jsonl: Path, out: Path) -> None:
    """Write the walk without its action labels (the paper's ``(s, s')`` data)."""
    with jsonl.open(encoding="utf-8") as src, out.open("w", encoding="utf-8") as dst:
        for line in src:
            record = json.loads(line)
            record.pop("action", None)
            dst.write(json.dumps(record) + "\n")


def learn_effects(jsonl: Path, out: Path) -> dict[str, Any]:
    """Learn in effects mode with ``cdi-learn-ops``; wall clock end to end."""
    start = time.perf_counter()
    r = subprocess.run(
        [*_cdi("cdi-learn-ops"), str(jsonl), "--mode", "effects", "-o", str(out)],
        capture_output=True,
        text=True,
    )
    wall = time.perf_counter() - start
    if r.returncode:
        return {"error": r.stderr.strip()[-300:], "cli_wall": wall}
    return {"cli_wall": wall}


def learn_sam(probe: str, true: Path, jsonl: Path, work: Path, timeout: float) -> dict[str, Any]:
    """Learn with SAM in its venv; its learner call's wall clock (``learn_s``)."""
    trajectories, _ = jsonl_to_trajectories(jsonl, work / "trajectories")
    try:
        info = _learn_sam(probe, "sam", true, trajectories, work / "sam.pddl", timeout)
    except (RuntimeError, subprocess.TimeoutExpired) as e:
        return {"error": str(e)[:300]}
    return {"learn_s": info["learn_s"], "parse_s": info["parse_s"], "info": info}


def bench_domain(args: argparse.Namespace, name: str) -> dict[str, Any]:
    spec = DOMAINS[name]
    work = Path(args.work) / name
    train, tests = generate(args.probe, name, spec, work)
    true = work / "domain.pddl"
    jsonl = work / "walk.jsonl"
    start = time.perf_counter()
    walk(true, train, args.transitions, jsonl, args.seed)
    row: dict[str, Any] = {"domain": name, "kind": spec.kind, "tests": [t.name for t in tests]}
    row["walk_s"] = time.perf_counter() - start
    row["true"] = {"solving": score(true, true, tests, args.timeout)["solving"]}
    if args.true_only:
        return row
    row["cdi"] = learn_cdi(jsonl, work / "cdi.pddl")
    learners = ["cdi"]
    if not args.no_sam:
        other = "nsam" if spec.kind == "numeric" else "sam"
        if other == "sam":
            row[other] = learn_sam(args.probe, true, jsonl, work, args.sam_timeout)
        else:
            row[other] = learn_nsam(args.probe, true, jsonl, work / "nsam.pddl")
        learners.append(other)
    for who in learners:
        path = work / f"{who}.pddl"
        if "error" not in row[who] and path.exists():
            row[who] |= score(path, true, tests, args.timeout)
    if not args.no_effects:
        row["effects"] = bench_effects(args, work, true, jsonl, tests)
    return row


def bench_effects(
    args: argparse.Namespace, work: Path, true: Path, jsonl: Path, tests: list[Path]
) -> dict[str, Any]:
    from realise import realise

    unlabelled = work / "walk_effects.jsonl"
    strip_actions(jsonl, unlabelled)
    learned = work / "cdi_effects.pddl"
    out = learn_effects(unlabelled, learned)
    if "error" in out:
        return out
    out["plans"] = []
    for test in tests:
        r = realise(learned, true, test, args.timeout)
        out["plans"].append((r.status, r.steps, r.realised, r.message[:120], round(r.seconds, 1)))
    return out


# --------------------------------------------------------------------------------- tables


def _solving(res: dict[str, Any]) -> tuple[int, int, int]:
    """Return (valid, invalid, problems)."""
    statuses = [s for s, _, _ in res.get("solving", [])]
    return statuses.count("valid"), statuses.count("invalid"), len(statuses)


def _pr(res: dict[str, Any], category: str | None) -> str:
    table = res.get("syntax")
    if not table:
        return "-"
    p, r = table[category or "all"] if (category or "all") in table else table["null"]
    return f"{p:.2f}/{r:.2f}"


def _time(who: str, res: dict[str, Any]) -> str:
    if who == "cdi":
        return f"{res['cli_wall']:.2f}" if "cli_wall" in res else "-"
    key = "learn_s" if who == "sam" else "seconds"
    return f"{res[key]:.2f}" if key in res else "-"


_LABEL = {"true": "true domain", "cdi": "cdi", "sam": "SAM", "nsam": "N-SAM"}


def print_tables(rows: list[dict[str, Any]]) -> None:
    for kind in ("classical", "numeric"):
        mine = [r for r in rows if r["kind"] == kind and "cdi" in r]
        if not mine:
            continue
        print(f"\n### {kind}, labelled\n")
        extra = " num pre P/R | num eff P/R |" if kind == "numeric" else ""
        print(f"| domain | learner | P/R |{extra} valid/tests | invalid | learn s | note |")
        print("|---|---|---|" + ("---|---|" if extra else "") + "---:|---:|---:|---|")
        for row in mine:
            for who in ("true", "cdi", "sam", "nsam"):
                if who not in row:
                    continue
                print(_line(row, who, kind))
        _summary(mine, kind)
    effects = [r for r in rows if "effects" in r]
    if effects:
        print("\n### effects mode: imagined plans checked step by step in the true domain\n")
        print("| domain | kind | plans | realisable | unrealisable | no plan | learn s |")
        print("|---|---|---:|---:|---:|---|---:|")
        for row in effects:
            print(_effects_line(row))


def _line(row: dict[str, Any], who: str, kind: str) -> str:
    res = row[who]
    valid, invalid, total = _solving(res)
    ceiling = _solving(row["true"])[0]
    if who == "true":
        slowest = max((t for _, t, _ in res["solving"]), default=0)
        cells = ["-"] + (["-", "-"] if kind == "numeric" else [])
        note = f"slowest {slowest:.0f} s"
        return (
            f"| {row['domain']} | true domain | {' | '.join(cells)} | {valid}/{total} | "
            f"{invalid} | - | {note} |"
        )
    if "error" in res:
        cells = ["-"] + (["-", "-"] if kind == "numeric" else [])
        return (
            f"| {row['domain']} | {_LABEL[who]} | {' | '.join(cells)} | - | - | - | "
            f"failed: {res['error'][:80]} |"
        )
    cells = [_pr(res, None)]
    if kind == "numeric":
        cells += [_pr(res, "num_pre"), _pr(res, "num_eff")]
    others = [s for s, _, _ in res.get("solving", []) if s not in ("valid", "invalid")]
    note = ", ".join(f"{others.count(s)} {s}" for s in dict.fromkeys(others))
    return (
        f"| {row['domain']} | {_LABEL[who]} | {' | '.join(cells)} | {valid}/{total} "
        f"(ceiling {ceiling}) | {invalid} | {_time(who, res)} | {note} |"
    )


def _summary(rows: list[dict[str, Any]], kind: str) -> None:
    """Print the mean P/R, the valid plans against the ceiling, the invalid ones, the mean time."""
    for who in ("cdi", "sam", "nsam"):
        mine = [r for r in rows if who in r and "syntax" in r[who]]
        if not mine:
            continue
        cells = [_mean_pr([r[who]["syntax"]["all"] for r in mine])]
        if kind == "numeric":
            cells += [_mean_pr([r[who]["syntax"][c] for r in mine]) for c in ("num_pre", "num_eff")]
        valid = sum(_solving(r[who])[0] for r in mine)
        invalid = sum(_solving(r[who])[1] for r in mine)
        ceiling = sum(_solving(r["true"])[0] for r in mine)
        times = [float(t) for r in mine if (t := _time(who, r[who])) != "-"]
        mean_time = f"{sum(times) / len(times):.2f}" if times else "-"
        print(
            f"| **all** | {_LABEL[who]} | {' | '.join(cells)} | {valid} (ceiling {ceiling}) | "
            f"{invalid} | {mean_time} | {len(mine)} domains |"
        )


def _mean_pr(pairs: list[list[float]]) -> str:
    precision = sum(p for p, _ in pairs) / len(pairs)
    return f"{precision:.2f}/{sum(r for _, r in pairs) / len(pairs):.2f}"


def _effects_line(row: dict[str, Any]) -> str:
    res = row["effects"]
    if "error" in res:
        return f"| {row['domain']} | {row['kind']} | failed: {res['error'][:80]} | | | | |"
    statuses = [p[0] for p in res["plans"]]
    found = [s for s in statuses if s in ("realisable", "unrealisable")]
    others = [s for s in statuses if s not in ("realisable", "unrealisable")]
    rest = ", ".join(f"{others.count(s)} {s}" for s in dict.fromkeys(others)) or "-"
    return (
        f"| {row['domain']} | {row['kind']} | {len(found)}/{len(statuses)} | "
        f"{statuses.count('realisable')} | {statuses.count('unrealisable')} | {rest} | "
        f"{res['cli_wall']:.2f} |"
    )


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    ap.add_argument("--kind", nargs="+", default=["classical", "numeric"])
    ap.add_argument("--domains", nargs="+", choices=list(DOMAINS))
    ap.add_argument("--transitions", type=int, default=1000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--timeout", type=float, default=60.0, help="seconds per ENHSP call")
    ap.add_argument("--sam-timeout", type=float, default=900.0)
    ap.add_argument("--probe", default="/tmp/probe/bin/python", help="the n-sam venv's Python")
    ap.add_argument("--work", default="/tmp/bench_ipc")
    ap.add_argument("--json", help="also write the raw results here (after every domain)")
    ap.add_argument("--no-sam", action="store_true", help="skip SAM / N-SAM")
    ap.add_argument("--no-effects", action="store_true", help="skip effects mode")
    ap.add_argument(
        "--true-only", action="store_true", help="only walk and solve with the true domain"
    )
    ap.add_argument("--from-json", help="only print the tables of results saved with --json")
    args = ap.parse_args()
    if args.from_json:
        print_tables(json.loads(Path(args.from_json).read_text()))
        return 0
    problem = probe_problem(args.probe)
    if problem:
        print(problem)
        return 2
    names = args.domains or [n for n, s in DOMAINS.items() if s.kind in args.kind]
    print(
        f"# {datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M} UTC, "
        f"{args.transitions} transitions, walk seed {args.seed}, ENHSP timeout {args.timeout:g} s"
    )
    rows = []
    for name in names:
        t = time.perf_counter()
        try:
            rows.append(bench_domain(args, name))
        except RuntimeError as e:
            print(f"{name}: skipped: {e}", flush=True)
            continue
        print(f"{name}: done in {time.perf_counter() - t:.0f} s", file=sys.stderr, flush=True)
        if args.json:
            Path(args.json).write_text(json.dumps(rows, indent=2, default=str))
    for row in rows:
        times = ", ".join(
            f"{status} {seconds:.0f} s" for status, seconds, _ in row["true"]["solving"]
        )
        print(f"- {row['domain']}: walk {row['walk_s']:.0f} s; true domain: {times}")
    print_tables(rows)
    return 0


if __name__ == "__main__":
    sys.exit(main())
