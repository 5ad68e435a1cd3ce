"""``results.csv``: its columns (units in the names), writing, reading, the derived columns.

One row per (scenario, experiment, method[, alpha, seed, samples, budget, resolution]); the
``task`` column names the :class:`~optimization.app.bench.config.Task` that wrote it, so a resumed
run skips the tasks whose rows are there. Columns are in a fixed order; an empty cell means "does
not apply" (or a failure: see ``status``). Floats are written with ``repr`` (shortest round trip),
so equal numbers give equal text.

Experiments (the ``experiment`` column):

- ``optimum``: the exact Euclidean shortest path (:mod:`tpp.plane.visibility`), the reference
  length;
- ``plan``: each planner with shortcut waypoints (length, points, plan time);
- ``paper``: each planner with the paper's waypoints, the paper's table 4 metrics (1 s a point);
- ``trajectory``: the optimisation stage on each planner's path (certified trajectory metrics);
- ``naive``: the TPP polyline followed exactly, stopping at each vertex;
- ``seeds``: PRM over seeds, TPP and TPP* rerun as many times (``seed`` = rerun index);
- ``prm_samples``: PRM over sample counts and seeds; ``alpha``: TPP over alpha;
- ``scaling``: TPP and TPP* on finer grids (``resolution_m``, ``cells``);
- ``ompl``: OMPL planners (``budget_s``, ``seed``; ``status`` solved, failed or invalid).

Derived columns, filled from the other rows whenever the file is written: ``optimum_m`` and
``length_ratio`` (from the scenario's ``optimum`` row), ``lower_bound_s`` (ruckig's time-optimal
rest-to-rest duration between the trajectory's first and last joint positions, when ruckig is
installed) and ``duration_over_bound``.
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

from tpp.problem.files import write_atomic

__all__ = [
    "COLUMNS",
    "TIMING_COLUMNS",
    "Row",
    "derive",
    "dumps_rows",
    "group_by_task",
    "non_timing",
    "read_rows",
    "row",
    "write_rows",
]

Row = dict[str, Any]

#: Column name and type, in the file's order.
COLUMNS: tuple[tuple[str, type], ...] = (
    ("task", str),
    ("scenario", str),
    ("experiment", str),
    ("method", str),
    ("alpha", float),  # TPP's relaxation, in units of 1 cm
    ("seed", int),
    ("samples", int),
    ("budget_s", float),
    ("resolution_m", float),
    ("cells", int),
    ("status", str),
    ("certified", bool),
    ("route", str),
    ("detour", bool),
    ("length_m", float),
    ("optimum_m", float),
    ("length_ratio", float),
    ("points", int),
    ("distance_m", float),
    ("max_jerk_deg_s3", float),
    ("accel_std_deg_s2", float),
    ("energy_j", float),
    ("energy_kwh", float),
    ("paper_energy_kwh", float),
    ("duration_s", float),
    ("reference_duration_s", float),
    ("duration_ratio", float),
    ("lower_bound_s", float),
    ("duration_over_bound", float),
    ("q1_start_rad", float),
    ("q2_start_rad", float),
    ("q1_goal_rad", float),
    ("q2_goal_rad", float),
    ("plan_time_s", float),
    ("optimize_time_s", float),
    ("compute_time_s", float),
    ("wall_time_s", float),
)
_TYPES = dict(COLUMNS)
#: Wall-clock columns: the only ones that may differ between two runs of our own methods.
TIMING_COLUMNS = ("plan_time_s", "optimize_time_s", "compute_time_s", "wall_time_s")
_DERIVED = ("optimum_m", "length_ratio", "lower_bound_s", "duration_over_bound")
_TRAJECTORIES = ("trajectory", "naive")


def row(task: str, scenario: str | None, experiment: str, method: str, **values: Any) -> Row:
    """A row with every column (missing ones None); non-finite floats become None.

    Raises
    ------
    KeyError
        For a value whose name is not a column.
    """
    out: Row = dict.fromkeys(_TYPES)
    out.update(task=task, scenario=scenario or "", experiment=experiment, method=method)
    for name, value in values.items():
        if name not in _TYPES:
            raise KeyError(f"results.csv has no column {name!r}")
        if isinstance(value, float) and not math.isfinite(value):
            value = None
        out[name] = value
    return out


def _text(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    return str(value)


def _value(name: str, text: str) -> Any:
    kind = _TYPES[name]
    if text == "":
        return "" if kind is str else None
    if kind is bool:
        if text not in ("true", "false"):
            raise ValueError(f"results.csv: column {name}: expected true or false, got {text!r}")
        return text == "true"
    return kind(text)


def dumps_rows(rows: Iterable[Row]) -> str:
    """The CSV text of ``rows`` (header first, columns in :data:`COLUMNS` order)."""
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(name for name, _ in COLUMNS)
    for r in rows:
        writer.writerow(_text(r.get(name)) for name, _ in COLUMNS)
    return buffer.getvalue()


def write_rows(path: Path, rows: Iterable[Row]) -> Path:
    """Write ``rows`` to ``path`` atomically (``tpp.problem.files.write_atomic``)."""
    return write_atomic(path, dumps_rows(rows))


def read_rows(path: Path) -> list[Row]:
    """Read a ``results.csv`` back into typed rows.

    Raises
    ------
    ValueError
        If the header is not this version's columns or a cell does not parse.
    """
    with path.open(newline="", encoding="utf-8") as handle:
        reader = csv.reader(handle)
        header = next(reader, None)
        names = [name for name, _ in COLUMNS]
        if header != names:
            raise ValueError(f"{path}: the header is not this version's results.csv columns")
        return [
            {name: _value(name, text) for name, text in zip(names, line, strict=True)}
            for line in reader
        ]


def group_by_task(rows: Iterable[Row]) -> dict[str, list[Row]]:
    """Rows by their ``task``, each group in file order."""
    out: dict[str, list[Row]] = {}
    for r in rows:
        out.setdefault(r["task"], []).append(r)
    return out


def derive(rows: Sequence[Row], *, bound: Any = None) -> list[Row]:
    """Copies of ``rows`` with the derived columns filled (module docstring).

    Parameters
    ----------
    rows : sequence of dict
    bound : callable, optional
        ``(q_start, q_goal) -> duration_s``, the rest-to-rest lower bound (ruckig); without it the
        bound columns stay empty.
    """
    optimum = {
        r["scenario"]: r["length_m"]
        for r in rows
        if r["experiment"] == "optimum" and r["length_m"] is not None
    }
    out = []
    for r in rows:
        r = {**r, **dict.fromkeys(_DERIVED)}
        best = optimum.get(r["scenario"])
        if best is not None and r["length_m"] is not None:
            r["optimum_m"], r["length_ratio"] = best, r["length_m"] / best
        ends = [r[k] for k in ("q1_start_rad", "q2_start_rad", "q1_goal_rad", "q2_goal_rad")]
        if bound is not None and r["experiment"] in _TRAJECTORIES and None not in ends:
            r["lower_bound_s"] = float(bound(ends[:2], ends[2:]))
            if r["duration_s"] is not None and r["lower_bound_s"] > 0.0:
                r["duration_over_bound"] = r["duration_s"] / r["lower_bound_s"]
        out.append(r)
    return out


def non_timing(rows: Iterable[Mapping[str, Any]]) -> list[tuple[Any, ...]]:
    """The rows without their wall-clock columns (for comparing two runs)."""
    keep = [name for name, _ in COLUMNS if name not in TIMING_COLUMNS]
    return [tuple(r[name] for name in keep) for r in rows]
