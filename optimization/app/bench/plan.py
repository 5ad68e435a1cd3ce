"""Planner benchmark: the paper's table 4 on the generator's scenarios, against the exact optimum.

``scara-tpp bench plan --count 100 --seed 2023`` prints, per method:
path length relative to the exact Euclidean shortest path (:mod:`tpp.plane.visibility`), plan time
(median and p95 of the per-scenario medians of ``repeats`` in-process runs after a warm-up), the
paper-style metrics with the paper's timing convention (``waypoints="paper"``), and a scaling run
of TPP on the same scenes rasterised at 1 cm, 2 mm and 1 mm.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from functools import partial
from typing import Any

import numpy as np

from optimization.app.bench.ours import median_time
from scara import Scara
from tpp.core.plan import Method, PlanStatus
from tpp.generate.plane import random_scenarios
from tpp.metrics import path_metrics
from tpp.paper import TABLE4
from tpp.plane.planner import DEFAULT_ALPHA, plan_path
from tpp.plane.visibility import shortest_path
from tpp.problem.scenario import MapSpec, Scenario

__all__ = ["main", "run"]


def run(
    scenarios: Sequence[Scenario],
    *,
    repeats: int = 5,
    alpha: float = DEFAULT_ALPHA,
    progress: bool = True,
) -> dict[str, Any]:
    """Benchmark the three methods on ``scenarios``; return the raw figures per method."""
    from tqdm import tqdm

    robot = Scara()
    methods = [Method.TPP, Method.TPP_STAR, Method.PRM]
    rows: dict[str, dict[str, list[float]]] = {
        m.value: {k: [] for k in ("ratio", "time", "fail", "dist", "pts", "jerk", "acc", "e")}
        for m in methods
    }
    for s in scenarios[:3]:  # warm-up: imports, caches, allocator
        for m in methods:
            plan_path(s, m, alpha=alpha, robot=robot)
    for s in tqdm(scenarios, desc="bench plan", unit="scn", disable=not progress):
        optimum, _ = shortest_path(s, robot)
        for m in methods:
            res = plan_path(s, m, alpha=alpha, robot=robot)
            row = rows[m.value]
            if res.status is not PlanStatus.OK:
                row["fail"].append(1.0)
                continue
            row["fail"].append(0.0)
            row["ratio"].append(res.length / optimum)
            row["time"].append(
                median_time(partial(plan_path, s, m, alpha=alpha, robot=robot), repeats)
            )
            paper = plan_path(s, m, alpha=alpha, robot=robot, waypoints="paper")
            met = path_metrics(paper.points, robot, compute_time_s=paper.compute_time_s)
            row["dist"].append(100 * _number(met["distance_m"]))
            row["pts"].append(_number(met["points"]))
            row["jerk"].append(_number(met["max_jerk_deg_s3"]))
            row["acc"].append(_number(met["accel_std_deg_s2"]))
            row["e"].append(_number(met["paper_energy_kwh"]))
    return rows


def _number(value: float | int | None) -> float:
    """A metric as a float (nan where it is undefined: no elbow branch reaches the path)."""
    return float("nan") if value is None else float(value)


def scaling(
    scenarios: Sequence[Scenario], *, repeats: int = 5, alpha: float = DEFAULT_ALPHA
) -> list[tuple[float, int, float, float]]:
    """TPP and TPP* plan time on the same scenes at 1 cm, 2 mm and 1 mm cells.

    Returns ``(resolution_m, cells, tpp median s, tpp-star median s)`` rows.
    """
    out = []
    robot = Scara()
    for res in (0.01, 0.002, 0.001):
        tpp_t, star_t = [], []
        cells = 0
        for s in scenarios:
            fine = dataclasses.replace(s, map=MapSpec(size=s.map.size, resolution_m=res))
            cells = fine.map.shape[0] * fine.map.shape[1]
            plan_path(fine, Method.TPP, alpha=alpha, robot=robot)  # warm-up
            tpp_t.append(median_time(partial(plan_path, fine, Method.TPP, alpha=alpha), repeats))
            star_t.append(median_time(partial(plan_path, fine, Method.TPP_STAR), repeats))
        out.append((res, cells, float(np.median(tpp_t)), float(np.median(star_t))))
    return out


def _fmt(values: list[float], digits: int = 2) -> str:
    if not values:
        return "-"
    return f"{np.mean(values):.{digits}f} ± {np.std(values):.{digits}f}"


def report(rows: dict[str, Any], scale: list[tuple[float, int, float, float]] | None) -> str:
    """Format the benchmark tables as text."""
    lines = ["Path length / exact optimum (shortcut waypoints), plan time per scenario:"]
    lines.append(
        f"{'method':9} {'solved':>7} {'median':>7} {'p95':>7} {'max':>7} "
        f"{'time med':>10} {'time p95':>10}"
    )
    for m, row in rows.items():
        r, t = np.array(row["ratio"]), np.array(row["time"]) * 1e3
        solved = f"{int(len(row['fail']) - sum(row['fail']))}/{len(row['fail'])}"
        if r.size == 0:
            lines.append(f"{m:9} {solved:>7}")
            continue
        lines.append(
            f"{m:9} {solved:>7} {np.median(r):7.3f} {np.percentile(r, 95):7.3f} {r.max():7.3f} "
            f"{np.median(t):8.2f}ms {np.percentile(t, 95):8.2f}ms"
        )
    lines.append("")
    lines.append(
        "Paper-style metrics (waypoints='paper', 1 s per point), ours vs the paper's table 4/5:"
    )
    lines.append(
        f"{'method':9} {'distance [cm]':>16} {'points':>14} {'max jerk':>14} "
        f"{'accel std':>14} {'paper-eq. energy [kWh]':>24}"
    )
    for m, row in rows.items():
        lines.append(
            f"{m:9} {_fmt(row['dist']):>16} {_fmt(row['pts']):>14} {_fmt(row['jerk']):>14} "
            f"{_fmt(row['acc']):>14} {_fmt(row['e'], 7):>24}"
        )
        p = TABLE4[m]
        lines.append(
            f"{'  paper':9} {p.distance_cm.mean:>16.2f} {p.points.mean:>14.2f} "
            f"{p.max_jerk_deg_s3.mean:>14.2f} {p.accel_std_deg_s2.mean:>14.2f} "
            f"{p.energy_kwh.mean:>24.3f}"
        )
    if scale:
        lines.append("")
        lines.append("Plan time against grid size (median over the scenes):")
        base = scale[0]
        for res, cells, t_tpp, t_star in scale:
            lines.append(
                f"  {res * 1000:5.1f} mm cells {cells:>8d} cells: tpp {t_tpp * 1e3:8.2f} ms "
                f"({t_tpp / base[2]:6.1f}x), tpp-star {t_star * 1e3:8.2f} ms "
                f"({t_star / base[3]:6.1f}x), cells {cells / base[1]:6.1f}x"
            )
    return "\n".join(lines)


def main(count: int = 100, seed: int = 2023, progress: bool = True, scale_count: int = 5) -> int:
    """Run the planner benchmark and print it."""
    scenarios = random_scenarios(count, seed)
    rows = run(scenarios, progress=progress)
    scale = scaling(scenarios[:scale_count]) if scale_count else None
    print(report(rows, scale))
    return 0
