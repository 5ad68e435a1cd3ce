"""Benchmark of the optimisation stage: planned path -> certified trajectory.

``run(scenarios, paths)`` optimises every pair and returns one :class:`Row` per case;
:func:`summarise` and :func:`report` reduce them to: certified and KTO rates, end-to-end time
(median, p95; wall and CPU), duration over toppra's time-optimal duration (no jerk limit) of the
corridor route the guess was timed on (``Outcome.reference_duration_s``) and of the returned
trajectory's own geometric path (median, max; toppra on 1000 grid points there), the
paper-style joint metrics (max jerk [deg/s^3], acceleration std [deg/s^2]) and energy (J and
kWh, paper table 5). ``main``
(``scara-tpp bench optimize``) plans the generator's scenarios with TPP and runs it. Targets:
median end-to-end <= 0.5 s, ratio median <= 1.2 and max <= 1.6, 100 % certified.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from optimization.core.outcome import Status
from optimization.core.samples import trajectory_metrics
from optimization.errors import CertificationError
from optimization.plane.pipeline import optimize
from scara import J_PER_KWH, Scara
from tpp.paper import TABLE4
from tpp.problem.scenario import Scenario

__all__ = ["Row", "main", "report", "run", "summarise"]

Array = NDArray[np.float64]

#: toppra grid size for the reference on the trajectory's own path (see _same_path_optimum).
_SAME_PATH_GRID = 1000


@dataclass(frozen=True)
class Row:
    """One benchmark case (times in s, metrics in the paper's units)."""

    name: str
    status: str
    route: str
    certified: bool
    wall_s: float
    cpu_s: float
    duration_s: float
    reference_s: float
    ratio: float
    same_path_ratio: float
    max_jerk_deg_s3: float
    accel_std_deg_s2: float
    energy_j: float
    path_m: float
    detail: str
    detour: bool = False  # the trajectory follows a path re-planned around a thin neck


def run(
    scenarios: Sequence[Scenario],
    paths: Sequence[ArrayLike],
    *,
    robot: Scara | None = None,
    progress: bool = False,
) -> list[Row]:
    """Optimise every (scenario, path) pair; a :class:`CertificationError` is a failed row."""
    robot = robot or Scara()
    pairs = list(zip(scenarios, paths, strict=True))
    if progress:
        from tqdm import tqdm

        pairs = list(tqdm(pairs, desc="optimize", unit="case"))
    rows: list[Row] = []
    for scenario, path in pairs:
        p = np.asarray(path, dtype=float)
        length = float(np.sum(np.linalg.norm(np.diff(p, axis=0), axis=1)))
        t0, c0 = time.perf_counter(), time.process_time()
        try:
            res = optimize(scenario, p, robot=robot)
        except CertificationError as exc:
            wall, cpu = time.perf_counter() - t0, time.process_time() - c0
            nan = math.nan
            rows.append(
                Row(
                    *(str(scenario.name), "failed", "", False, wall, cpu),
                    *(nan, nan, nan, nan, nan, nan, nan),
                    path_m=length,
                    detail=str(exc),
                )
            )
            continue
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        if res.trajectory is None or res.certificate is None:  # optimize raises instead
            raise RuntimeError("optimize returned no trajectory without raising")
        m = trajectory_metrics(res.trajectory)
        same = _same_path_optimum(res.motion, robot)
        rows.append(
            Row(
                name=str(scenario.name),
                status=res.status.value,
                route=res.route.value if res.route is not None else "",
                certified=res.certificate.ok,
                wall_s=wall,
                cpu_s=cpu,
                duration_s=res.duration_s,
                reference_s=res.reference_duration_s,
                ratio=res.duration_ratio,
                same_path_ratio=res.duration_s / same,
                max_jerk_deg_s3=m["max_jerk_deg_s3"],
                accel_std_deg_s2=m["accel_std_deg_s2"],
                energy_j=m["energy_j"],
                path_m=length,
                detail=res.detail,
                detour=res.detour is not None,
            )
        )
    return rows


def _same_path_optimum(motion: Any, robot: Scara) -> float:
    """toppra's time-optimal duration of the returned trajectory's own geometric path [s].

    On a grid of 1000 points: the motion's path may curl tightly in its last millimetres (where
    it crawls into the goal), and with toppra's 300-point default that curl fell inside the last
    grid interval, where the interpolation scheme pinned the path velocity at the last interior
    grid point to ~4e-4 and the "optimum" came out at 51.5 s for a 5.45 s trajectory (case
    table3-seed2023-005; 4.80 s at 1000 points, 4.76 s at 4000).
    """
    from optimization.core.timing import path_of_motion, time_optimal
    from scara.drake_model import cached_drake_model

    res = time_optimal(
        path_of_motion(motion),
        robot,
        inverse_dynamics_fn=cached_drake_model(robot).inverse_dynamics,
        num_grid=_SAME_PATH_GRID,
    )
    return res.duration_s if res.ok else math.nan


def summarise(rows: Sequence[Row]) -> dict[str, float]:
    """Reduce the rows to the benchmark's figures (NaN where there is nothing to reduce)."""
    wall = np.array([r.wall_s for r in rows])
    cpu = np.array([r.cpu_s for r in rows])
    ok = [r for r in rows if r.certified]

    def stat(values: Sequence[float], fn: str, *args: float) -> float:
        x = np.asarray(values, dtype=float)
        return float(getattr(np, fn)(x, *args)) if x.size else math.nan

    n = len(rows)
    energy = stat([r.energy_j for r in ok], "mean")
    return {
        "cases": float(n),
        "detours": float(sum(r.detour for r in rows)),
        "certified_rate": len(ok) / n if n else math.nan,
        "optimized_rate": sum(r.status == Status.OPTIMIZED.value for r in rows) / n
        if n
        else math.nan,
        "wall_median_s": stat(list(wall), "median"),
        "wall_p95_s": stat(list(wall), "percentile", 95),
        "cpu_median_s": stat(list(cpu), "median"),
        "cpu_p95_s": stat(list(cpu), "percentile", 95),
        "ratio_median": stat([r.ratio for r in ok], "median"),
        "ratio_max": stat([r.ratio for r in ok], "max"),
        "same_path_ratio_median": stat([r.same_path_ratio for r in ok], "nanmedian"),
        "same_path_ratio_max": stat([r.same_path_ratio for r in ok], "nanmax"),
        "max_jerk_deg_s3_mean": stat([r.max_jerk_deg_s3 for r in ok], "mean"),
        "accel_std_deg_s2_mean": stat([r.accel_std_deg_s2 for r in ok], "mean"),
        "energy_j_mean": energy,
        "energy_kwh_mean": energy / J_PER_KWH,
    }


def report(rows: Sequence[Row]) -> str:
    """Return the per-case lines and the summary, with units."""
    lines = [
        f"{r.name:>20} {r.status:>16} {r.route:>16}  wall {r.wall_s:6.3f} s  "
        f"T {r.duration_s:6.3f} s  ref {r.reference_s:6.3f} s  ratio {r.ratio:5.3f} "
        f"(own path {r.same_path_ratio:5.3f})" + ("  detour" if r.detour else "")
        for r in rows
    ]
    s = summarise(rows)
    paper = TABLE4["tpp"]
    lines += [
        f"cases {int(s['cases'])}: certified {100 * s['certified_rate']:.0f} %, "
        f"optimised by KTO {100 * s['optimized_rate']:.0f} %; detours around a neck too thin "
        f"for a corridor: {int(s['detours'])}",
        f"end-to-end wall: median {s['wall_median_s']:.3f} [s], p95 {s['wall_p95_s']:.3f} [s]; "
        f"cpu: median {s['cpu_median_s']:.3f} [s], p95 {s['cpu_p95_s']:.3f} [s]",
        f"duration / toppra-optimal of the route: median {s['ratio_median']:.3f}, "
        f"max {s['ratio_max']:.3f}; of the trajectory's own path: median "
        f"{s['same_path_ratio_median']:.3f}, max {s['same_path_ratio_max']:.3f}",
        f"max jerk (mean over cases) {s['max_jerk_deg_s3_mean']:.1f} [deg/s^3], "
        f"accel std (mean) {s['accel_std_deg_s2_mean']:.1f} [deg/s^2]",
        f"energy (mean) {s['energy_j_mean']:.3f} [J] = {s['energy_kwh_mean']:.3g} [kWh]",
        f"  the paper's TPP (table 4/5, its own untimed path points): max jerk "
        f"{paper.max_jerk_deg_s3.mean} [deg/s^3], accel std {paper.accel_std_deg_s2.mean} "
        f"[deg/s^2], energy {paper.energy_kwh.mean} [kWh] (Eq. 6-7 with "
        "gravity terms; this toolkit's trajectories are timed at the spec's motion limits)",
    ]
    return "\n".join(lines)


def main(count: int = 100, seed: int = 2023, progress: bool = True, method: str = "tpp") -> int:
    """Plan the generator's scenarios with ``method``, optimise every path and print the report."""
    from tpp import NoPathError, plan, random_scenarios

    scenarios, paths = [], []
    for scenario in random_scenarios(count, seed):
        try:
            paths.append(plan(scenario, method).points)
        except NoPathError:
            continue
        scenarios.append(scenario)
    if scenarios:  # one-off costs (Drake model, toppra import) before timing
        optimize(scenarios[0], paths[0])
    print(report(run(scenarios, paths, progress=progress)))
    return 0
