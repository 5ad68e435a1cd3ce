"""Measurements of this toolkit's own methods, one function per task kind; each returns rows.

Timing convention: a plan time is the median of ``config.repeats`` runs of ``plan_path`` in this
process after one untimed run of the same call (free space included); an optimisation time is one
run after the process's warm-up (:func:`optimization.app.bench.execute.warm_up`). Every value other
than the ``*_time_s`` columns is deterministic.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from optimization.app.bench.config import Task
from optimization.app.bench.results import Row, row
from optimization.core.outcome import Outcome
from optimization.core.samples import trajectory_metrics
from optimization.errors import CertificationError
from optimization.plane.pipeline import follow_polyline, optimize
from scara import J_PER_KWH, Scara, mechanical_energy_j, paper_torques
from tpp.core.plan import Method, PlanResult, PlanStatus
from tpp.core.waypoints import path_length
from tpp.metrics import path_metrics
from tpp.plane.planner import plan_path
from tpp.plane.space import free_space
from tpp.plane.visibility import shortest_path
from tpp.problem.scenario import MapSpec, Scenario

__all__ = [
    "METHODS",
    "alpha_rows",
    "main_rows",
    "median_time",
    "naive_rows",
    "prm_rows",
    "scaling_rows",
]

#: The paper's three methods, in the order of its tables.
METHODS = (Method.PRM, Method.TPP_STAR, Method.TPP)


def median_time(fn: Callable[[], Any], repeats: int) -> float:
    """The median wall time of ``repeats`` calls of ``fn`` [s]."""
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return float(np.median(times))


def _timed_plan(
    scenario: Scenario, method: Method, repeats: int, robot: Scara, **options: Any
) -> tuple[PlanResult, float]:
    """The plan (one untimed run) and the median time of ``repeats`` more [s]."""
    result = plan_path(scenario, method, robot=robot, **options)
    seconds = median_time(lambda: plan_path(scenario, method, robot=robot, **options), repeats)
    return result, seconds


def _options(task: Task, method: Method) -> dict[str, Any]:
    """The method's own parameter columns and ``plan_path`` options (PRM seed 0, TPP alpha)."""
    if method is Method.TPP:
        return {"alpha": task.config.alpha}
    if method is Method.PRM:
        return {"seed": 0}
    return {}


def main_rows(task: Task) -> list[Row]:
    """The exact optimum; per method the plan, the paper's metrics and the certified trajectory."""
    scenario, repeats, robot = task.scenario, task.config.repeats, Scara()
    t0 = time.perf_counter()
    optimum_m, vertices = shortest_path(scenario, robot)
    rows = [
        row(
            task.key,
            scenario.name,
            "optimum",
            "visibility",
            status="ok",
            length_m=optimum_m,
            points=int(vertices.shape[0]),
            plan_time_s=time.perf_counter() - t0,
        )
    ]
    for method in METHODS:
        options = _options(task, method)
        res, seconds = _timed_plan(scenario, method, repeats, robot, **options)
        base: dict[str, Any] = {**options, "status": res.status.value}
        ok = res.status is PlanStatus.OK
        rows.append(
            row(
                task.key,
                scenario.name,
                "plan",
                method.value,
                **base,
                length_m=res.length if ok else None,
                points=int(res.points.shape[0]) if ok else None,
                plan_time_s=seconds,
            )
        )
        paper, paper_s = _timed_plan(scenario, method, repeats, robot, waypoints="paper", **options)
        metrics: dict[str, Any] = {}
        if paper.status is PlanStatus.OK:
            m = path_metrics(paper.points, robot, compute_time_s=paper_s)
            metrics = {k: m[k] for k in _PATH_METRICS}
            metrics["length_m"] = m["distance_m"]
        rows.append(
            row(
                task.key,
                scenario.name,
                "paper",
                method.value,
                **{**base, "status": paper.status.value},
                **metrics,
                plan_time_s=paper_s,
                compute_time_s=paper_s,
            )
        )
        traj: dict[str, Any] = {"status": "no_path"}
        if ok:
            traj = _trajectory(scenario, res.points, robot, optimize)
        traj.update(plan_time_s=seconds)
        if traj.get("optimize_time_s") is not None:
            traj["compute_time_s"] = seconds + traj["optimize_time_s"]
        rows.append(row(task.key, scenario.name, "trajectory", method.value, **{**base, **traj}))
    return rows


_PATH_METRICS = (
    "distance_m",
    "points",
    "max_jerk_deg_s3",
    "accel_std_deg_s2",
    "energy_j",
    "energy_kwh",
    "paper_energy_kwh",
)


def _trajectory(
    scenario: Scenario,
    points: NDArray[np.float64],
    robot: Scara,
    stage: Callable[..., Outcome],
) -> dict[str, Any]:
    """The columns of a certified trajectory made by ``stage`` (``optimize`` or
    ``follow_polyline``) from ``points``; a :class:`CertificationError` is a ``failed`` row."""
    t0 = time.perf_counter()
    try:
        res = stage(scenario, points, robot=robot)
    except CertificationError:
        return {"status": "failed", "certified": False, "optimize_time_s": time.perf_counter() - t0}
    seconds = time.perf_counter() - t0
    traj, cert = res.trajectory, res.certificate
    if traj is None or cert is None:  # the stages raise instead
        raise RuntimeError("the optimisation stage returned no trajectory without raising")
    m = trajectory_metrics(traj)
    paper_j = mechanical_energy_j(traj.t, paper_torques(traj.q, traj.qd, traj.qdd), traj.qd)
    return {
        "status": res.status.value,
        "route": res.route.value if res.route is not None else "",
        "certified": bool(cert.ok),
        "detour": res.detour is not None,
        "points": int(np.shape(points)[0]),
        "distance_m": m["distance_m"],
        "max_jerk_deg_s3": m["max_jerk_deg_s3"],
        "accel_std_deg_s2": m["accel_std_deg_s2"],
        "energy_j": m["energy_j"],
        "energy_kwh": m["energy_kwh"],
        "paper_energy_kwh": paper_j / J_PER_KWH,
        "duration_s": res.duration_s,
        "reference_duration_s": res.reference_duration_s,
        "duration_ratio": res.duration_ratio,
        "q1_start_rad": float(traj.q[0, 0]),
        "q2_start_rad": float(traj.q[0, 1]),
        "q1_goal_rad": float(traj.q[-1, 0]),
        "q2_goal_rad": float(traj.q[-1, 1]),
        "optimize_time_s": seconds,
    }


def naive_rows(task: Task) -> list[Row]:
    """The TPP path's polyline followed exactly, stopping at every vertex (``follow_polyline``)."""
    robot = Scara()
    res, seconds = _timed_plan(
        task.scenario, Method.TPP, task.config.repeats, robot, alpha=task.config.alpha
    )
    values: dict[str, Any] = {"status": "no_path"}
    if res.status is PlanStatus.OK:
        values = _trajectory(task.scenario, res.points, robot, follow_polyline)
    values["plan_time_s"] = seconds
    if values.get("optimize_time_s") is not None:
        values["compute_time_s"] = seconds + values["optimize_time_s"]
    return [
        row(
            task.key,
            task.scenario.name,
            "naive",
            Method.TPP.value,
            alpha=task.config.alpha,
            **values,
        )
    ]


def prm_rows(task: Task) -> list[Row]:
    """PRM over seeds (TPP and TPP* rerun as often: their spread is zero) and over samples."""
    scenario, config, robot = task.scenario, task.config, Scara()
    rows = []
    for method in METHODS:
        options: dict[str, Any] = {"alpha": config.alpha} if method is Method.TPP else {}
        for seed in range(config.prm_seeds):
            res = plan_path(scenario, method, seed=seed, robot=robot, **options)
            ok = res.status is PlanStatus.OK
            rows.append(
                row(
                    task.key,
                    scenario.name,
                    "seeds",
                    method.value,
                    **options,
                    seed=seed,
                    status=res.status.value,
                    length_m=res.length if ok else None,
                    points=int(res.points.shape[0]) if ok else None,
                )
            )
    space = free_space(scenario, robot)
    for samples in config.prm_samples:
        for seed in range(config.prm_seeds):
            t0 = time.perf_counter()
            got = plan_path(
                scenario,
                Method.PRM,
                seed=seed,
                robot=robot,
                space=space,
                prm_samples=samples,
                prm_radius_m=config.prm_radius_m,
            )
            seconds = time.perf_counter() - t0
            points = got.points if got.ok else None
            rows.append(
                row(
                    task.key,
                    scenario.name,
                    "prm_samples",
                    Method.PRM.value,
                    seed=seed,
                    samples=samples,
                    status="ok" if points is not None else "prm_failed",
                    length_m=path_length(points) if points is not None else None,
                    points=int(points.shape[0]) if points is not None else None,
                    plan_time_s=seconds,
                )
            )
    return rows


def alpha_rows(task: Task) -> list[Row]:
    """TPP's length and plan time against alpha."""
    rows, robot = [], Scara()
    for alpha in task.config.alphas:
        res, seconds = _timed_plan(
            task.scenario, Method.TPP, task.config.repeats, robot, alpha=alpha
        )
        ok = res.status is PlanStatus.OK
        rows.append(
            row(
                task.key,
                task.scenario.name,
                "alpha",
                Method.TPP.value,
                alpha=alpha,
                status=res.status.value,
                length_m=res.length if ok else None,
                points=int(res.points.shape[0]) if ok else None,
                plan_time_s=seconds,
            )
        )
    return rows


def scaling_rows(task: Task) -> list[Row]:
    """TPP and TPP* on the scene rasterised at ``task.resolution_m``."""
    if task.resolution_m is None:
        raise ValueError("a scaling task needs resolution_m")
    s = task.scenario
    grid = MapSpec(size=s.map.size, resolution_m=task.resolution_m, origin=s.map.origin)
    fine = dataclasses.replace(s, map=grid)
    rows, robot = [], Scara()
    cells = math.prod(fine.map.shape)
    for method in (Method.TPP_STAR, Method.TPP):
        options: dict[str, Any] = {"alpha": task.config.alpha} if method is Method.TPP else {}
        res, seconds = _timed_plan(fine, method, task.config.repeats, robot, **options)
        ok = res.status is PlanStatus.OK
        rows.append(
            row(
                task.key,
                s.name,
                "scaling",
                method.value,
                **options,
                resolution_m=task.resolution_m,
                cells=cells,
                status=res.status.value,
                length_m=res.length if ok else None,
                points=int(res.points.shape[0]) if ok else None,
                plan_time_s=seconds,
            )
        )
    return rows
