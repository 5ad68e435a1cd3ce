"""The library's structure: no import cycle, layers that only import downward, small modules.

Imports are read from the source with :mod:`ast` (function-local imports included, since a lazy
import inside a function is still a dependency), so these checks need no import of the package.
The layers are the top-level packages and, inside ``tpp`` and ``optimization``, their subpackages
and top-level modules (:data:`UNITS`): data flows one way, the planning spaces and the problems
do not import each other, and no algorithm imports the application (command line, benchmarks,
reports).
"""

from __future__ import annotations

import ast
import functools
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
_LOW = {"scara", "urdf", "tpp.errors", "tpp.tolerances"}
_PROBLEM = _LOW | {"tpp.problem"}
_CORE = _PROBLEM | {"tpp.core", "tpp.paper", "tpp.metrics"}
_TPP = _CORE | {"tpp.plane", "tpp.cspace", "tpp.load", "tpp.planning", "tpp.generate", "tpp"}
_TRAJECTORY = _TPP | {"optimization.errors", "optimization.core"}
#: Which layers each layer inside ``tpp`` and ``optimization`` may import (itself included):
#: problem values and formats, then the grid core, then the two planning spaces (neither imports
#: the other), then reading and planning any problem, then the generators; the trajectory core,
#: then the plane and the arm (neither imports the other), cycles (on the arm), the one
#: optimisation entry, the result files, reading them back for a controller (the exports),
#: replanning a motion under way (on the exports' reading and the one entry), the package's API,
#: and on top the application.
UNITS: dict[str, set[str]] = {
    "tpp.errors": {"tpp.errors"},
    "tpp.tolerances": {"tpp.tolerances"},
    "tpp.problem": _PROBLEM,
    "tpp.paper": _PROBLEM | {"tpp.paper"},
    "tpp.metrics": _PROBLEM | {"tpp.paper", "tpp.metrics"},
    "tpp.core": _CORE,
    "tpp.plane": _CORE | {"tpp.plane"},
    "tpp.cspace": _CORE | {"tpp.cspace"},
    "tpp.load": _CORE | {"tpp.plane", "tpp.cspace", "tpp.load"},
    "tpp.planning": _CORE | {"tpp.plane", "tpp.cspace", "tpp.planning"},
    "tpp.generate": _TPP - {"tpp"},
    "tpp": _TPP,
    "optimization.errors": _LOW | {"optimization.errors"},
    "optimization.core": _TRAJECTORY,
    "optimization.plane": _TRAJECTORY | {"optimization.plane"},
    "optimization.arm": _TRAJECTORY | {"optimization.arm"},
    "optimization.cycle": _TRAJECTORY | {"optimization.arm", "optimization.cycle"},
    "optimization.solve": _TRAJECTORY
    | {"optimization.plane", "optimization.arm", "optimization.cycle", "optimization.solve"},
    "optimization.result": _TRAJECTORY
    | {"optimization.plane", "optimization.arm", "optimization.cycle", "optimization.solve"}
    | {"optimization.result"},
    "optimization.export": _TRAJECTORY
    | {"optimization.plane", "optimization.arm", "optimization.export"},
    "optimization.replan": _TRAJECTORY
    | {"optimization.plane", "optimization.arm", "optimization.cycle", "optimization.solve"}
    | {"optimization.result", "optimization.export", "optimization.replan"},
    "optimization": _TRAJECTORY
    | {"optimization.plane", "optimization.arm", "optimization.cycle", "optimization.solve"}
    | {"optimization.result", "optimization.export", "optimization.replan", "optimization"},
}
#: The value modules of the problem (the data type is the schema): light, no geometry, no robot.
VALUE_MODULES = (
    "tpp.problem.shapes",
    "tpp.problem.scene",
    "tpp.problem.scenario",
    "tpp.problem.scenario3d",
    "tpp.problem.cycle",
)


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


@functools.cache
def library_graph() -> nx.DiGraph:
    """The import graph of this repository's library packages (built once per test run)."""
    return import_graph(ROOT, PACKAGES)


def cycles(graph: nx.DiGraph) -> list[list[str]]:
    """Import cycles: every strongly connected group of more than one module."""
    return sorted(sorted(c) for c in nx.strongly_connected_components(graph) if len(c) > 1)


def test_the_library_has_no_import_cycle():
    found = cycles(library_graph())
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
    graph = library_graph()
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


def unit(module: str) -> str:
    """The layer of a module: its top-level package, or inside ``tpp`` and ``optimization`` its
    subpackage or top-level module (``tpp.plane``, ``tpp.load``, ``optimization.app``, ...)."""
    parts = module.split(".")
    if parts[0] in ("tpp", "optimization") and len(parts) >= 2:
        return ".".join(parts[:2])
    return parts[0]


def test_every_layer_is_known():
    units = {unit(m) for m in module_names(ROOT, PACKAGES)}
    inner = {u for u in units if u.startswith(("tpp", "optimization"))}
    assert inner - set(UNITS) <= {"optimization.app"}, inner - set(UNITS)


@pytest.mark.parametrize("layer", sorted(UNITS))
def test_layers_inside_the_packages_import_only_downward(layer):
    graph = library_graph()
    wrong = sorted(
        (src, dst)
        for src, dst in graph.edges
        if unit(src) == layer and unit(dst) not in UNITS[layer]
    )
    assert wrong == []


def test_no_algorithm_imports_the_application():
    graph = library_graph()
    wrong = sorted(
        (src, dst)
        for src, dst in graph.edges
        if unit(dst) == "optimization.app" and unit(src) != "optimization.app"
    )
    assert wrong == []


@pytest.mark.parametrize(
    ("source", "target"),
    [
        # The version-2 scenario knows nothing of cycles (a cycle scenario is built on it).
        ("tpp.problem.scenario3d", "tpp.problem.cycle"),
        ("tpp.problem.scenario3d", "tpp.problem.cycle_file"),
        # The version-1 parser knows nothing of version 2.
        ("tpp.problem.scenario_file", "tpp.problem.scenario3d_file"),
        ("tpp.problem.scenario_file", "tpp.problem.scenario3d"),
    ],
)
def test_dependencies_point_one_way_inside_the_problem(source, target):
    graph = library_graph()
    assert target not in nx.descendants(graph, source)


@pytest.mark.parametrize("module", VALUE_MODULES)
def test_the_problem_values_stay_light(module):
    path = module_names(ROOT, PACKAGES)[module]
    imported = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            imported |= {a.name.split(".")[0] for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module:
            imported.add(node.module.split(".")[0])
    assert not imported & {"shapely", "scara", "PIL", "scipy", "pydrake"}, imported


def test_the_layer_check_finds_a_planted_upward_import(tmp_path):
    for package in ("tpp", "optimization"):
        (tmp_path / package / "core").mkdir(parents=True)
        (tmp_path / package / "__init__.py").write_text("")
        (tmp_path / package / "core" / "__init__.py").write_text("")
    (tmp_path / "tpp" / "core" / "grid.py").write_text("def f():\n    from tpp.plane import x\n")
    (tmp_path / "tpp" / "plane").mkdir()
    (tmp_path / "tpp" / "plane" / "__init__.py").write_text("x = 1\n")
    graph = import_graph(tmp_path, ["tpp", "optimization"])
    wrong = [(s, d) for s, d in graph.edges if unit(d) not in UNITS[unit(s)]]
    assert wrong == [("tpp.core.grid", "tpp.plane")]
