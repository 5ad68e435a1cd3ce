"""The whole arm (version 2) over generated scenarios: plan time, end to end, and checks.

``scara-tpp bench arm --count 200 --seed 2023`` draws version-2 scenarios
(:func:`tpp.generate.arm.random_scenarios3d`), plans each with TPP on configuration-space maps
(median of ``repeats`` runs after a warm-up) and turns the plan into a certified trajectory (end
to end: planning, timing, refinement, certificate, timed once). Two checks do not trust the
pipeline:

- **clearance, independently of the certificate**: the written trajectory (its motion sampled
  every 0.2 ms, ten times denser than the certificate's grid before its refinement) through
  :func:`scara.bodies.body_distances`, every body against every obstacle solid, and the joint
  limits; no bound, no planner code;
- **the route and the duration, against the other planners**: each certified motion's route
  (the polyline route stops at every vertex: the fallback), and its duration against the best
  certified duration of the three planners (TPP, TPP* and PRM, each planned and optimised the
  same way) on the same scenario;
- **no path, correctly**: where the planner reports none, a finer search that errs the other
  way: the arm's configurations on a 0.5 degree grid with the quill fully up (the freest it can
  be), a cell counted free when its centre is (optimistic: a thin wall between centres is
  missed), 4-connected (cells that touch only at a corner do not join: that would hop through
  a wall), start and goal joined to the free cells around them on any allowed branch; if even
  that finds them apart, no motion exists (up to what lies between cell centres).
"""

from __future__ import annotations

import contextlib
import math
import statistics
import time
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy import ndimage

from optimization.arm.pipeline import optimize_arm
from optimization.errors import CertificationError
from scara import Scara, UnreachableError, ik
from scara.bodies import body_distances
from tpp.core.plan import PlanStatus
from tpp.cspace.checker import ArmChecker, prisms_of
from tpp.cspace.planner import plan_arm_path
from tpp.generate.arm import random_scenarios3d
from tpp.problem.scenario3d import Scenario3D

__all__ = [
    "ArmRow",
    "against_best",
    "certified_duration",
    "ends_apart",
    "main",
    "no_path_confirmed",
    "run",
]

#: Step of the independent clearance check along the written trajectory [s].
CHECK_DT_S = 2e-4
#: Cell of the optimistic search that confirms a reported "no path" [rad].
CONFIRM_CELL_RAD = math.radians(0.5)
#: The target of the duration against the best of the three planners (issue 22).
RATIO_TARGET = 1.5


@dataclass(frozen=True)
class ArmRow:
    name: str
    status: str  # "certified", "no_path" or "failed"
    plan_s: float
    end_to_end_s: float
    duration_s: float
    route: str
    clearance_m: float  # the smallest, over the bodies, checked independently
    confirmed: bool  # no path: the optimistic search agrees; else True
    polyline_s: float = math.nan  # the polyline route's certified duration, for comparison
    #: The certified durations of TPP* and PRM on the same scenario (nan: none certified) [s].
    peers: tuple[tuple[str, float], ...] = ()

    def best_s(self) -> float:
        """The best certified duration of the three planners (nan when none is) [s]."""
        durations = [d for d in (self.duration_s, *dict(self.peers).values()) if d == d]
        return min(durations, default=math.nan)


#: The planners measured beside TPP, for the duration against the best of three.
PEERS = ("tpp-star", "prm")


def certified_duration(scenario: Scenario3D, method: str, robot: Scara) -> float:
    """The duration of the certified motion that ``method`` plans and the pipeline optimises,
    or nan when it gives none [s]."""
    planned = plan_arm_path(scenario, method, robot=robot)
    if planned.status is not PlanStatus.OK:
        return math.nan
    try:
        return optimize_arm(scenario, planned, robot=robot).duration_s
    except CertificationError:
        return math.nan


def independent_clearance(scenario: Scenario3D, motion: object, robot: Scara) -> float:
    """The smallest clearance of any body over the motion sampled every ``CHECK_DT_S`` (and
    -inf if a joint leaves its limits) [m]."""
    duration = motion.duration_s  # type: ignore[attr-defined]
    t = np.linspace(0.0, duration, max(2, math.ceil(duration / CHECK_DT_S) + 1))
    q = motion.evaluate(t)[0]  # type: ignore[attr-defined]
    lo = np.array([*robot.q_lower(), 0.0]) - 1e-9
    hi = np.array([*robot.q_upper(), robot.d3_max_m]) + 1e-9
    if np.any(q < lo) or np.any(q > hi):
        return -math.inf
    dist = body_distances(robot, q, list(prisms_of(scenario)))
    return min(float(d.min(initial=math.inf)) for d in dist.values()) - scenario.safety_margin_m


def ends_apart(scenario: Any, robot: Scara, is_free: Callable[[np.ndarray], np.ndarray]) -> bool:
    """The optimistic grid search's verdict: joints 1-2 on cells of ``CONFIRM_CELL_RAD``, a cell
    free when ``is_free`` says so of its centre (``(N, 2)`` angles -> ``(N,)`` bool),
    4-connected (cells that touch only at a corner do not join: that would hop through a wall),
    start and goal joined to the free cells around them on any allowed branch; True when they
    are apart (module docstring)."""
    lo, hi = robot.q_lower(), robot.q_upper()
    n = np.floor((hi - lo) / CONFIRM_CELL_RAD).astype(int)
    axes = [lo[k] + (np.arange(n[k]) + 0.5) * (hi[k] - lo[k]) / n[k] for k in range(2)]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1)
    free = np.asarray(is_free(grid.reshape(-1, 2))).reshape(grid.shape[:2])
    labels, _ = ndimage.label(free)  # 4-connected: no diagonal hop between blocked corners

    def cells(point: Any, elbow: int | None) -> set[int]:
        out = set()
        for branch in (1, -1) if elbow is None else (elbow,):
            try:
                q = ik(robot, point[:2], elbow=branch)
            except UnreachableError:
                continue
            idx = np.clip(((q - lo) / (hi - lo) * n).astype(int), 0, n - 1)
            # The cell that holds it and its neighbours (its own centre may not be free).
            block = labels[max(idx[0] - 1, 0) : idx[0] + 2, max(idx[1] - 1, 0) : idx[1] + 2]
            out |= {int(v) for v in block.ravel() if v > 0}
        return out

    return not (
        cells(scenario.start, scenario.start_elbow) & cells(scenario.goal, scenario.goal_elbow)
    )


def no_path_confirmed(scenario: Scenario3D, robot: Scara) -> bool:
    """Whether the optimistic fine search (module docstring) also finds start and goal apart:
    a configuration free when the arm with the quill fully up is (no planning buffer)."""
    checker = ArmChecker.from_scenario(scenario, robot, 0.0)
    return ends_apart(scenario, robot, lambda q: np.all(checker.rooms(q) >= -1e-5, axis=1))


def run(count: int, seed: int, *, repeats: int = 3) -> list[ArmRow]:
    """Measure every generated scenario (module docstring)."""
    robot = Scara()
    scenarios = random_scenarios3d(count, seed)
    for s in scenarios[:2]:  # warm-up: imports, Drake, caches
        warm = plan_arm_path(s, robot=robot)
        if warm.status is PlanStatus.OK:
            with contextlib.suppress(CertificationError):
                optimize_arm(s, warm, robot=robot)
    rows = []
    for s in scenarios:
        times = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            planned = plan_arm_path(s, robot=robot)
            times.append(time.perf_counter() - t0)
        plan_s = statistics.median(times)
        peers = tuple((m, certified_duration(s, m, robot)) for m in PEERS)
        if planned.status is not PlanStatus.OK:
            confirmed = no_path_confirmed(s, robot)
            rows.append(
                ArmRow(
                    s.name or "",
                    "no_path",
                    plan_s,
                    plan_s,
                    math.nan,
                    "",
                    math.nan,
                    confirmed,
                    peers=peers,
                )
            )
            continue
        t0 = time.perf_counter()
        try:
            again = plan_arm_path(s, robot=robot)
            result = optimize_arm(s, again, robot=robot)
        except CertificationError:
            rows.append(
                ArmRow(
                    s.name or "",
                    "failed",
                    plan_s,
                    time.perf_counter() - t0,
                    math.nan,
                    "",
                    math.nan,
                    True,
                    peers=peers,
                )
            )
            continue
        end = time.perf_counter() - t0
        clear = independent_clearance(s, result.motion, robot)
        try:
            polyline = optimize_arm(s, again, robot=robot, refine=False).duration_s
        except CertificationError:  # the polyline alone not certified: nothing to compare
            polyline = math.nan
        rows.append(
            ArmRow(
                s.name or "",
                "certified",
                plan_s,
                end,
                result.duration_s,
                result.route_name,
                clear,
                True,
                polyline,
                peers,
            )
        )
    return rows


def _spread(values: list[float]) -> str:
    if not values:
        return "none"
    return (
        f"median {statistics.median(values):.3f}, p95 {np.percentile(values, 95):.3f}, "
        f"max {max(values):.3f}"
    )


def against_best(rows: list[ArmRow]) -> list[str]:
    """Each planner's certified duration over the best of the three on the same scenario,
    and the "no path" answers of TPP where another planner certified a motion."""
    lines = []
    for method in ("tpp", *PEERS):
        ratios = []
        for r in rows:
            best = r.best_s()
            d = r.duration_s if method == "tpp" else dict(r.peers).get(method, math.nan)
            if d == d and best == best:
                ratios.append(d / best)
        over = sum(x > RATIO_TARGET for x in ratios)
        lines.append(
            f"duration / best of the three planners, {method} ({len(ratios)} certified): "
            f"{_spread(ratios)}; over {RATIO_TARGET}: {over}"
        )
    missed = [r.name for r in rows if r.status != "certified" and r.best_s() == r.best_s()]
    lines.append(
        f"tpp without a certified motion where another planner has one: {len(missed)}"
        + (f" ({', '.join(missed)})" if missed else "")
    )
    return lines


def report(rows: list[ArmRow]) -> str:
    """Per-scenario lines and the summary, with units."""
    lines = [
        f"{r.name:>20} {r.status:>9}  plan {r.plan_s * 1e3:7.1f} ms  end to end "
        f"{r.end_to_end_s:6.3f} s"
        + (
            f"  duration {r.duration_s:6.3f} s  {r.route:>15}  clearance "
            f"{r.clearance_m * 1e3:7.2f} mm  / best of three {r.duration_s / r.best_s():5.3f}"
            if r.status == "certified"
            else ""
        )
        + ("" if r.confirmed else "  NOT CONFIRMED")
        for r in rows
    ]
    status = Counter(r.status for r in rows)
    done = [r for r in rows if r.status == "certified"]
    confirmed = sum(r.confirmed for r in rows if r.status == "no_path")
    lines.append(
        f"scenarios {len(rows)}: certified {status['certified']}, no path {status['no_path']} "
        f"(confirmed by the optimistic search: {confirmed}), failed {status['failed']}"
    )
    lines.append(
        f"plan time: median {statistics.median(r.plan_s for r in rows) * 1e3:.1f} [ms], p95 "
        f"{np.percentile([r.plan_s for r in rows], 95) * 1e3:.1f} [ms]"
    )
    apart = [r.plan_s for r in rows if r.status == "no_path"]
    if apart:
        lines.append(
            f"plan time of the 'no path' verdicts: median {statistics.median(apart) * 1e3:.1f} "
            f"[ms], p95 {np.percentile(apart, 95) * 1e3:.1f} [ms]"
        )
    if done:
        lines.append(
            f"end to end (certified): median {statistics.median(r.end_to_end_s for r in done):.3f}"
            f" [s], p95 {np.percentile([r.end_to_end_s for r in done], 95):.3f} [s]"
        )
        saved = [1.0 - r.duration_s / r.polyline_s for r in done if r.polyline_s == r.polyline_s]
        lines.append(
            f"duration against the polyline route: median {100 * statistics.median(saved):.1f} "
            f"% shorter, max {100 * max(saved):.1f} %, never longer: "
            f"{all(x >= -1e-12 for x in saved)}"
        )
        routes = Counter(r.route for r in done)
        lines.append(
            "routes: "
            + ", ".join(f"{k} {v} ({100 * v / len(done):.1f} %)" for k, v in sorted(routes.items()))
            + "; smallest clearance checked independently: "
            + f"{min(r.clearance_m for r in done) * 1e3:.3f} [mm]"
        )
    lines += against_best(rows)
    return "\n".join(lines)


def main(count: int = 200, seed: int = 2023) -> int:
    """Run the benchmark and print it; exit status 1 when a check fails."""
    rows = run(count, seed)
    print(report(rows))
    bad = [r for r in rows if r.status == "failed" or not r.confirmed]
    bad += [r for r in rows if r.status == "certified" and r.clearance_m < 0.0]
    bad += [r for r in rows if r.status != "certified" and r.best_s() == r.best_s()]
    return 1 if bad else 0
