"""The floor plan: racekit's packages form layers, and no import (top-level or inside a function) runs back up.

Layers, bottom first: core < tracks, vehicles, sensors, objects < backends < components < envs < run < laptime < tools
< api. A lower layer that needs a higher one names it by a ``"module:attribute"`` string (the family table, the
references hook), never by an import.
"""

from __future__ import annotations

import ast
from pathlib import Path

import racekit

ROOT = Path(racekit.__file__).parent
LAYERS = {
    "conf": 0, "core": 0, "tracks": 1, "vehicles": 1, "sensors": 1, "objects": 1, "backends": 2, "components": 3,
    "envs": 4, "run": 5, "laptime": 6, "tools": 7, "api": 8, "_moved": 8,
}  # fmt: skip


def _module(path: Path) -> str:
    parts = path.relative_to(ROOT.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _layer(module: str) -> int | None:
    parts = module.split(".")
    return LAYERS.get(parts[1]) if len(parts) > 1 else None


def _is_module(name: str) -> bool:
    relative = Path(*name.split(".")[1:]) if "." in name else Path()
    return (ROOT / relative).with_suffix(".py").is_file() or (ROOT / relative / "__init__.py").is_file()


def _imports(path: Path) -> list[tuple[str, int]]:
    """Every racekit module ``path`` imports, with the line, relative imports resolved."""
    module = _module(path)
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    found = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            found += [(a.name, node.lineno) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join([*anchor, *([base] if base else [])])
            # ``from racekit.tracks import _kernels`` imports the submodule, not the package's __init__.
            subs = [f"{base}.{a.name}" for a in node.names if _is_module(f"{base}.{a.name}")]
            found += [(name, node.lineno) for name in subs or [base]]
    return [(name, line) for name, line in found if name.startswith("racekit.")]


def _graph() -> dict[str, set[str]]:
    graph: dict[str, set[str]] = {}
    for path in ROOT.rglob("*.py"):
        graph[_module(path)] = {name for name, _ in _imports(path)}
    return graph


def test_no_import_runs_up_a_layer() -> None:
    upward = []
    for path in sorted(ROOT.rglob("*.py")):
        here = _layer(_module(path))
        for name, line in _imports(path):
            there = _layer(name)
            if here is not None and there is not None and there > here:
                upward.append(f"{path.relative_to(ROOT.parent)}:{line} imports {name}")
    assert upward == []


def test_every_module_has_a_layer() -> None:
    assert [m for m in _graph() if m != "racekit" and _layer(m) is None] == []


def test_no_import_cycles() -> None:
    graph = _graph()
    # A package's own name stands for its __init__; an import of a submodule counts as an import of it.
    modules = set(graph)

    def target(name: str) -> str | None:
        while name and name not in modules:
            name = name.rpartition(".")[0]
        return name or None

    edges = {m: {t for n in names if (t := target(n)) and t != m} for m, names in graph.items()}
    seen: dict[str, int] = {}  # 1 on the current path, 2 done
    cycles: list[str] = []

    def visit(m: str, path: list[str]) -> None:
        seen[m] = 1
        for t in sorted(edges[m]):
            if seen.get(t) == 1:
                cycles.append(" -> ".join([*path[path.index(t) :], t]))
            elif t not in seen:
                visit(t, [*path, t])
        seen[m] = 2

    for m in sorted(edges):
        if m not in seen:
            visit(m, [m])
    assert cycles == []


def test_the_plugins_import_only_the_api() -> None:
    plugins = ROOT.parent / "plugins"
    outside = []
    for path in sorted(plugins.glob("*/racekit_*/**/*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            module = node.module or "" if isinstance(node, ast.ImportFrom) else ""
            if module.startswith("racekit.") and module != "racekit.api":
                outside.append(f"{path.relative_to(plugins)}:{node.lineno} imports {module}")
    assert outside == []
