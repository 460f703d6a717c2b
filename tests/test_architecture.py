"""The import graph: no cycles between modules, no upward import between packages.

Every ``import`` counts, also one inside a function or under ``TYPE_CHECKING``: a lazy import is
still a dependency of the design. The layers of ``cdi_rl``, bottom first, are those of
``docs/architecture.md``; ``cdi_plan`` imports nothing of ``cdi_rl``.
"""

from __future__ import annotations

import ast
from collections.abc import Iterator
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("cdi_plan", "cdi_rl")

STACK = ("ltl", "automata", "rm", "learning", "cdi", "experiments", "cli")
"""The layers of ``cdi_rl``, bottom first: each may import the ones below it."""
BESIDE = ("presets", "configs", "envs")
"""Parts that the layers from ``learning`` up may import; each imports none but ``configs`` the
``presets``."""


def _layers() -> dict[str, frozenset[str]]:
    out = {f"cdi_rl.{b}": frozenset() for b in BESIDE}
    out["cdi_rl.configs"] = frozenset({"cdi_rl.presets"})
    for i, part in enumerate(STACK):
        below = set(STACK[:i]) | (set(BESIDE) if i >= STACK.index("learning") else set())
        out[f"cdi_rl.{part}"] = frozenset(f"cdi_rl.{b}" for b in below)
    return out


LAYERS = _layers()
"""Each part of ``cdi_rl`` and the parts it may import (``cdi_plan`` always)."""


def _modules() -> dict[str, Path]:
    out = {}
    for package in PACKAGES:
        for path in sorted((ROOT / package).rglob("*.py")):
            parts = path.relative_to(ROOT).with_suffix("").parts
            name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
            out[name] = path
    return out


MODULES = _modules()


def _imports(name: str, path: Path) -> Iterator[str]:
    """Yield the project modules that module ``name`` imports."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                up = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join([*up, base] if base else up)
            targets = [f"{base}.{a.name}" if f"{base}.{a.name}" in MODULES else base
                       for a in node.names]  # fmt: skip
        else:
            continue
        for target in targets:
            while target and target not in MODULES:
                target = target.rpartition(".")[0]
            if target and target != name:
                yield target


GRAPH = {name: sorted(set(_imports(name, path))) for name, path in MODULES.items()}


def _part(name: str) -> str | None:
    return next((p for p in LAYERS if name == p or name.startswith(p + ".")), None)


def _cycle() -> list[str] | None:
    """Return one import cycle of the graph, or ``None``."""
    colour: dict[str, int] = {}
    stack: list[str] = []

    def visit(node: str) -> list[str] | None:
        colour[node] = 1
        stack.append(node)
        for nxt in GRAPH.get(node, []):
            if colour.get(nxt) == 1:
                return [*stack[stack.index(nxt) :], nxt]
            if nxt not in colour and (found := visit(nxt)) is not None:
                return found
        stack.pop()
        colour[node] = 2
        return None

    for node in GRAPH:
        if node not in colour and (found := visit(node)) is not None:
            return found
    return None


def test_the_graph_is_read() -> None:
    assert "cdi_rl.cdi.hybrid" in GRAPH
    assert "cdi_rl.envs.executors" in GRAPH["cdi_rl.envs.world"]


def test_no_import_cycle() -> None:
    cycle = _cycle()
    assert cycle is None, "import cycle: " + " -> ".join(cycle or [])


def test_cdi_plan_imports_nothing_of_cdi_rl() -> None:
    bad = [(a, b) for a, deps in GRAPH.items() if a.startswith("cdi_plan")
           for b in deps if b.startswith("cdi_rl")]  # fmt: skip
    assert not bad


def test_every_cdi_rl_module_belongs_to_a_part() -> None:
    loose = [m for m in GRAPH if m.startswith("cdi_rl.") and _part(m) is None]
    assert not loose, f"modules outside the layers of cdi_rl: {loose}"


@pytest.mark.parametrize("part", sorted(LAYERS))
def test_no_upward_import(part: str) -> None:
    bad = []
    for name, deps in GRAPH.items():
        if _part(name) != part:
            continue
        for dep in deps:
            target = _part(dep)
            if target is not None and target != part and target not in LAYERS[part]:
                bad.append(f"{name} -> {dep}")
    assert not bad, "imports across the layers: " + ", ".join(bad)


def test_no_module_over_500_lines() -> None:
    long = {n: c for n, p in MODULES.items() if (c := len(p.read_text().splitlines())) > 500}
    assert not long, f"modules over 500 lines: {long}"
