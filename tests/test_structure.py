"""The library's structure: no import cycle, layers that only import downward, small modules.

Imports are read from the source with :mod:`ast` (function-local imports included, since a lazy
import inside a function is still a dependency), so these checks need no import of the package.
"""

from __future__ import annotations

import ast
from collections.abc import Iterable, Mapping
from pathlib import Path

import networkx as nx
import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("scara", "tpp", "optimization", "urdf")
#: Which top-level packages each layer may import (data flows one way).
ALLOWED = {
    "scara": {"scara", "urdf"},
    "tpp": {"scara", "tpp"},
    "optimization": {"scara", "tpp", "optimization", "urdf"},
    "urdf": {"urdf"},
}
#: Drake is the optimisation stage's and the robot model's, never the planner's.
NO_DRAKE = ("tpp",)
MAX_MODULE_LINES = 500


def module_names(root: Path, packages: Iterable[str]) -> dict[str, Path]:
    """Map dotted module names to their files for the packages under ``root``."""
    out = {}
    for package in packages:
        for path in sorted((root / package).rglob("*.py")):
            parts = list(path.relative_to(root).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts.pop()
            out[".".join(parts)] = path
    return out


def imported_modules(path: Path, name: str, known: Mapping[str, Path]) -> set[str]:
    """Every module among ``known`` that the file imports, anywhere in it."""
    is_package = path.name == "__init__.py"
    here = name if is_package else name.rpartition(".")[0]
    found: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
        targets: list[str] = []
        if isinstance(node, ast.Import):
            targets = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = here.split(".")[: len(here.split(".")) - (node.level - 1)]
                base = ".".join([*anchor, base] if base else anchor)
            # `from a import b` imports the module a.b when there is one, else a name of a.
            targets = [f"{base}.{alias.name}" for alias in node.names] + [base]
        for target in targets:
            if target in known:
                found.add(target)
    found.discard(name)
    return found


def import_graph(root: Path, packages: Iterable[str]) -> nx.DiGraph:
    """The module import graph of ``packages`` under ``root``."""
    known = module_names(root, packages)
    graph = nx.DiGraph()
    graph.add_nodes_from(known)
    for name, path in known.items():
        graph.add_edges_from((name, dep) for dep in imported_modules(path, name, known))
    return graph


def cycles(graph: nx.DiGraph) -> list[list[str]]:
    """Import cycles: every strongly connected group of more than one module."""
    return sorted(sorted(c) for c in nx.strongly_connected_components(graph) if len(c) > 1)


def test_the_library_has_no_import_cycle():
    found = cycles(import_graph(ROOT, PACKAGES))
    assert found == [], f"import cycles: {found}"


def test_the_cycle_check_finds_a_planted_cycle(tmp_path):
    pkg = tmp_path / "pkg"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "a.py").write_text("from pkg.b import f\n")
    (pkg / "b.py").write_text("def f():\n    from pkg import c\n")
    (pkg / "c.py").write_text("from . import a\n")
    (pkg / "d.py").write_text("import pkg.a\n")
    assert cycles(import_graph(tmp_path, ["pkg"])) == [["pkg.a", "pkg.b", "pkg.c"]]


@pytest.mark.parametrize("package", PACKAGES)
def test_layers_import_only_downward(package):
    graph = import_graph(ROOT, PACKAGES)
    wrong = sorted(
        (src, dst)
        for src, dst in graph.edges
        if src.split(".")[0] == package and dst.split(".")[0] not in ALLOWED[package]
    )
    assert wrong == []


@pytest.mark.parametrize("package", NO_DRAKE)
def test_the_planner_never_imports_drake(package):
    for path in sorted((ROOT / package).rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            names = []
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module:
                names = [node.module]
            assert not any(n.split(".")[0] == "pydrake" for n in names), path


def test_no_library_module_is_over_the_size_limit():
    sizes = {
        name: len(path.read_text().splitlines())
        for name, path in module_names(ROOT, PACKAGES).items()
    }
    assert {n: s for n, s in sizes.items() if s > MAX_MODULE_LINES} == {}
