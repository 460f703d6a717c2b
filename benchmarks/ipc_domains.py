"""The public IPC domains of ``bench_ipc.py``: generator parameters of training and test problems.

Classical and numeric domains of ``pypddl-datasets`` 0.0.18 (GPL: the generators run in the
probe venv, nothing of them is imported here); none of them is in ``tests/fixtures`` or in the
other benchmarks.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any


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
    "drone": _n(  # training sizes vary, so that max_x is not the same as max_z
        _each("size_x size_y size_z", (2, 1, 1), (3, 2, 1), seeded=False),
        _each("size_x size_y size_z", (3, 3, 1), (4, 2, 1), seeded=False),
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
