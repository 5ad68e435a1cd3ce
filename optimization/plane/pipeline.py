"""From a planned path to a certified, jerk-bounded, torque-feasible trajectory.

``optimize(scenario, path_points)`` runs, in order:

1. :func:`~optimization.plane.corridor.build_corridor` - free disks around the path;
2. :func:`~optimization.plane.joint_paths.corridor_route` - a smooth joint path through the disks;
3. :func:`~optimization.core.timing.time_optimal` (toppra) - the reference time-optimal duration,
   then the profile smoothed by two moving averages and rescaled to the binding limit: a
   jerk-bounded guess;
4. :func:`~optimization.plane.refine.refine` (Drake KTO + SNOPT) seeded with that guess, then a
   uniform time rescale to the binding limit;
5. :func:`~optimization.plane.checks.plane_certificate` at 1 ms against the true geometry and the
   corridor.

A trajectory that fails its certificate is never returned. Repairs, in order: the rescale again
with more slack (when only a rate limit failed), a second KTO solve with 10 more control points
and three times as many corridor samples (also when the first result, though certified, is
slower than its seed; the faster certified one is kept), then the fallbacks (the first two
labelled ``FALLBACK_TOPPRA``; the detour carries the status of its own route):

- the smoothed toppra guess itself (the route through the corridor), also returned when it is
  faster than every certified KTO result;
- the planner's polyline followed exactly, from rest to rest on each straight segment, each
  segment timed by smoothed toppra and rescaled to its binding limit (slow but collision-free by
  construction: it needs no corridor, so it also serves when the corridor is too thin);
- when the corridor is too thin (the path squeezes through a neck narrower than a corridor
  disk), also the corridor route of a *detour*: the path re-planned by TPP with the margin
  widened by ``DETOUR_EXTRA_MARGIN_M``, certified against the scenario's own margin. The faster
  of the two certified motions is returned; ``Outcome.detour`` (and ``detour`` in the summary)
  then holds the re-planned path, which sets the trajectory's homotopy class.

If every one of them fails, :class:`~optimization.errors.CertificationError` is raised (or, with
``raise_on_failure=False``, a result with status ``FAILED`` and no trajectory is returned).
The whole pipeline is deterministic: no decision depends on wall time.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from optimization.core.certificate import Certificate
from optimization.core.corridor import CorridorStatus
from optimization.core.limits import JointLimits
from optimization.core.motion import ChainMotion, Motion, PathMotion, TimeLaw
from optimization.core.outcome import Clock, Detour, Outcome, Route, Status
from optimization.core.timing import rescale, smoothed_law, time_optimal
from optimization.errors import CertificationError
from optimization.plane.corridor import DiskCorridor, build_corridor
from optimization.plane.joint_paths import corridor_route, polyline_segments
from optimization.plane.refine import default_num_control_points, refine
from optimization.plane.run_state import Run
from scara import Scara, UnreachableError
from scara.drake_model import cached_drake_model
from tpp.core.plan import Method
from tpp.plane.geometry import ObstacleField
from tpp.plane.planner import plan_path
from tpp.problem.scenario import Scenario
from tpp.tolerances import SAME_POINT_TOL_M

__all__ = ["DETOUR_EXTRA_MARGIN_M", "follow_polyline", "optimize", "seed_duration"]

Array = NDArray[np.float64]


def _through_corridor(run: Run, max_iterations: int) -> Outcome | None:
    """Routes 1 and 2: KTO in the corridor, else the smoothed toppra guess; None if both fail."""
    corridor, robot = run.corridor, run.robot
    idyn = run.model.inverse_dynamics
    if not corridor.ok:
        run.notes.append(f"corridor too thin: {corridor.detail}")
        return None
    with run.clock.stage("corridor"):
        route = corridor_route(
            corridor, run.scenario.start, run.scenario.goal, robot, elbow=run.elbow
        )
    if route.path is None:
        run.notes.append(f"no smooth route through the corridor: {route.message}")
        return None
    with run.clock.stage("parameterize"):
        topt = time_optimal(route.path, robot, inverse_dynamics_fn=idyn)
    if not topt.ok:
        run.notes.append(f"toppra on the corridor route: {topt.message}")
        return None
    if not topt.duration_s <= run.max_duration_s:
        run.notes.append(
            f"toppra's optimum on the corridor route, {topt.duration_s:.4g} s, exceeds "
            "max_duration_s"
        )
        return None
    run.reference_s = topt.duration_s
    with run.clock.stage("parameterize"):
        law = smoothed_law(topt)
        guess, _ = rescale(PathMotion(route.path, law), robot, JointLimits.plane(robot))
    times = _disk_times(law, route.disk_arc_m)
    n0 = default_num_control_points(route.path.length_m)
    best: tuple[Motion, Certificate] | None = None
    for n, subdivisions in ((n0, 1), (min(n0 + 10, 40), 3)):
        with run.clock.stage("optimize"):
            res = refine(
                corridor,
                guess,
                times,
                run.model,
                num_control_points=n,
                subdivisions=subdivisions,
                max_iterations=max_iterations,
            )
        run.solver_runs.append(res)
        if res.motion is None:
            run.notes.append(f"KTO with {n} control points failed: {res.message}")
            continue
        with run.clock.stage("parameterize"):
            motion, _ = rescale(res.motion, robot, JointLimits.plane(robot))
        label = f"KTO with {n} control points ({res.status.value})"
        got = run.certified(motion, with_corridor=True, label=label)
        if got is not None and (best is None or got[0].duration_s < best[0].duration_s):
            best = got
        if best is not None and best[0].duration_s <= guess.duration_s:
            return run.result(Status.OPTIMIZED, best, Route.KTO)
        if got is not None:
            run.notes.append(
                f"{label}: {got[0].duration_s:.4g} s, slower than its seed "
                f"({guess.duration_s:.4g} s)"
            )
    seed = run.certified(guess, with_corridor=True, label="smoothed toppra in the corridor")
    if seed is not None and (best is None or seed[0].duration_s < best[0].duration_s):
        return run.result(Status.FALLBACK_TOPPRA, seed, Route.CORRIDOR_TOPPRA)
    if best is not None:
        return run.result(Status.OPTIMIZED, best, Route.KTO)
    return None


def _along_polyline(run: Run, path: Array) -> Outcome | None:
    """Route 3: the polyline, rest to rest on every segment; None if it fails."""
    robot, idyn = run.robot, run.model.inverse_dynamics
    try:
        segments = polyline_segments(path, robot, elbow=run.elbow)
    except UnreachableError as exc:
        run.notes.append(f"polyline not reachable on one elbow branch: {exc}")
        return None
    parts: list[Motion] = []
    optimum = 0.0
    for i, seg in enumerate(segments):
        with run.clock.stage("parameterize"):
            topt = time_optimal(seg, robot, inverse_dynamics_fn=idyn)
        if not topt.ok:
            run.notes.append(f"toppra on polyline segment {i}: {topt.message}")
            return None
        optimum += topt.duration_s
        if not optimum <= run.max_duration_s:
            run.notes.append(
                f"toppra's optimum on the polyline exceeds max_duration_s ({optimum:.4g} s)"
            )
            return None
        with run.clock.stage("parameterize"):
            part, _ = rescale(PathMotion(seg, smoothed_law(topt)), robot, JointLimits.plane(robot))
        parts.append(part)
    if not math.isfinite(run.reference_s):
        run.reference_s = optimum
    got = run.certified(
        ChainMotion(tuple(parts)), with_corridor=False, label="smoothed toppra on the polyline"
    )
    if got is not None:
        return run.result(Status.FALLBACK_TOPPRA, got, Route.POLYLINE_TOPPRA)
    return None


#: Room added to the safety margin when re-planning around a neck too thin for a corridor [m]:
#: twice what a corridor disk needs (its epsilon and smallest radius, 0.5 mm each).
DETOUR_EXTRA_MARGIN_M = 2e-3


def _around_neck(run: Run, max_iterations: int) -> Outcome | None:
    """Route 4: the corridor route of a path re-planned with more room; None if it fails.

    A path through a neck thinner than a corridor disk leaves only the polyline, stopping at
    every vertex. TPP with the margin widened by ``DETOUR_EXTRA_MARGIN_M`` avoids such necks;
    the trajectory is still certified against the scenario's own margin.
    """
    scenario = run.scenario
    wide = dataclasses.replace(
        scenario, safety_margin_m=scenario.safety_margin_m + DETOUR_EXTRA_MARGIN_M
    )
    planned = plan_path(wide, Method.TPP, robot=run.robot)  # may differ in class: it is reported
    if not planned.ok:
        run.notes.append(f"no detour with {DETOUR_EXTRA_MARGIN_M:g} m more margin")
        return None
    with run.clock.stage("corridor"):
        corridor = build_corridor(planned.points, scenario, field=run.field, robot=run.robot)
    detour = dataclasses.replace(
        run, corridor=corridor, notes=[], solver_runs=[], reference_s=math.nan
    )
    done = _through_corridor(detour, max_iterations)
    run.notes.extend(f"detour: {note}" for note in detour.notes)
    if done is None:
        return None
    run.notes.append(
        f"the path passes a neck too thin for a corridor; the trajectory follows a path "
        f"re-planned with {DETOUR_EXTRA_MARGIN_M:g} m more margin"
    )
    return dataclasses.replace(
        done,
        notes=tuple(run.notes),
        detour=Detour(DETOUR_EXTRA_MARGIN_M, np.asarray(planned.points, dtype=float)),
    )


def _disk_times(law: TimeLaw, disk_arc_m: Array) -> Array:
    """Normalised time at which the time law reaches each disk's arc length."""
    t = np.linspace(0.0, law.duration_s, 8001)
    s = law.evaluate(t)[0]
    s = np.maximum.accumulate(s)
    return np.asarray(np.clip(np.interp(disk_arc_m, s, t) / law.duration_s, 0.0, 1.0))


def _checked_path(path_points: ArrayLike, scenario: Scenario) -> Array:
    path = np.asarray(path_points, dtype=float)
    if path.ndim != 2 or path.shape[1] != 2 or path.shape[0] < 2:
        raise ValueError(f"path_points must have shape (N, 2) with N >= 2, got {path.shape}")
    if not np.all(np.isfinite(path)):
        raise ValueError("path_points must be finite")
    for name, idx, want in (("start", 0, scenario.start), ("goal", -1, scenario.goal)):
        miss = float(np.linalg.norm(path[idx] - np.asarray(want)))
        if miss > SAME_POINT_TOL_M:
            raise ValueError(
                f"path_points[{idx}] = ({path[idx, 0]:.6g}, {path[idx, 1]:.6g}) is {miss:.3g} m "
                f"from the scenario's {name} ({want[0]:.6g}, {want[1]:.6g})"
            )
    path = path.copy()
    path[0], path[-1] = scenario.start, scenario.goal
    return path


def optimize(
    scenario: Scenario,
    path_points: ArrayLike,
    *,
    robot: Scara | None = None,
    field: ObstacleField | None = None,
    dt_s: float = 0.01,
    certify_dt_s: float = 1e-3,
    max_iterations: int = 60,
    max_duration_s: float = 60.0,
    raise_on_failure: bool = True,
    elbow: int | None = None,
) -> Outcome:
    """Turn a planned path into a certified rest-to-rest trajectory.

    Parameters
    ----------
    scenario : Scenario
        Map, obstacles, safety margin, start and goal.
    path_points : (N, 2) array_like
        The planner's waypoints [m]: first = start, last = goal (to 1e-6 m); the polyline must
        be collision-free with the safety margin and inside the reachable workspace.
    robot : Scara, keyword-only
        Geometry, inertia and limits; default ``Scara()``.
    field : ObstacleField, keyword-only
        Exact distances; built from ``scenario`` when omitted.
    dt_s : float, keyword-only
        Sampling step of the returned :class:`~optimization.core.samples.SampledTrajectory` [s].
    certify_dt_s : float, keyword-only
        Sampling step of the certificate [s].
    max_iterations : int, keyword-only
        SNOPT major-iteration cap per solve.
    max_duration_s : float, keyword-only
        Longest acceptable trajectory [s]; a route whose time-optimal or final duration exceeds
        it fails (an absurdly low torque limit would otherwise give hours-long motions).
    elbow : {1, -1} or None, keyword-only
        The elbow branch of the whole motion (the sign of theta2); None: the scenario's
        ``start_elbow`` / ``goal_elbow`` when it fixes one, else the branch with the smaller joint
        travel along the path.
    raise_on_failure : bool, keyword-only
        Raise :class:`CertificationError` when nothing can be certified (default); otherwise
        return a result with status ``FAILED``.

    Returns
    -------
    Outcome

    Raises
    ------
    ValueError
        If ``path_points`` is malformed or does not join the scenario's start and goal.
    CertificationError
        If no trajectory passes certification (and ``raise_on_failure``).
    """
    clock = Clock()
    robot = robot if robot is not None else Scara()
    field = field if field is not None else ObstacleField.from_scenario(scenario)
    path = _checked_path(path_points, scenario)
    with clock.stage("corridor"):
        corridor = build_corridor(path, scenario, field=field, robot=robot)
    run = Run(
        scenario=scenario,
        robot=robot,
        field=field,
        corridor=corridor,
        model=cached_drake_model(robot),
        dt_s=dt_s,
        certify_dt_s=certify_dt_s,
        max_duration_s=max_duration_s,
        clock=clock,
        elbow=_branch(scenario, elbow),
    )
    done = _through_corridor(run, max_iterations)
    if done is not None:
        return done
    slow = _along_polyline(run, path)
    around = _around_neck(run, max_iterations) if not corridor.ok else None
    if around is not None and (slow is None or around.duration_s < slow.duration_s):
        return around
    if slow is not None:
        return slow
    if raise_on_failure:
        raise CertificationError("no trajectory could be certified: " + "; ".join(run.notes))
    return run.result(Status.FAILED, None, None)


def _branch(scenario: Scenario, elbow: int | None) -> int | None:
    """The elbow branch a motion must keep: the caller's, else the scenario's (or None)."""
    fixed = scenario.elbow
    if elbow is not None and elbow not in (1, -1):
        raise ValueError(f"elbow must be 1 or -1, got {elbow!r}")
    if elbow is not None and fixed is not None and elbow != fixed:
        raise ValueError(f"elbow {elbow:+d} contradicts the scenario's elbow {fixed:+d}")
    return elbow if elbow is not None else fixed


def follow_polyline(
    scenario: Scenario,
    path_points: ArrayLike,
    *,
    robot: Scara | None = None,
    field: ObstacleField | None = None,
    dt_s: float = 0.01,
    certify_dt_s: float = 1e-3,
    max_duration_s: float = 60.0,
    elbow: int | None = None,
) -> Outcome:
    """Follow the polyline exactly, rest to rest at every vertex: what a user scripts by hand.

    Each straight segment is timed by smoothed toppra and rescaled to its binding limit (jerk
    bounded), then the whole motion is certified like every other. This is the pipeline's own
    last fallback (route ``polyline_toppra``), offered as a baseline for benchmarks.

    Raises
    ------
    ValueError
        If ``path_points`` is malformed or does not join the scenario's start and goal.
    CertificationError
        If the motion cannot be certified (e.g. the polyline is not on one elbow branch).
    """
    clock = Clock()
    robot = robot if robot is not None else Scara()
    field = field if field is not None else ObstacleField.from_scenario(scenario)
    path = _checked_path(path_points, scenario)
    run = Run(
        scenario=scenario,
        robot=robot,
        field=field,
        corridor=DiskCorridor(
            np.zeros((0, 2)),
            np.zeros(0),
            status=CorridorStatus.TOO_THIN,
            detail="not built: the polyline is followed exactly",
        ),
        model=cached_drake_model(robot),
        dt_s=dt_s,
        certify_dt_s=certify_dt_s,
        max_duration_s=max_duration_s,
        clock=clock,
        elbow=_branch(scenario, elbow),
    )
    done = _along_polyline(run, path)
    if done is None:
        raise CertificationError("the polyline could not be certified: " + "; ".join(run.notes))
    return done


def seed_duration(
    scenario: Scenario,
    path_points: ArrayLike,
    *,
    robot: Scara | None = None,
    field: ObstacleField | None = None,
    elbow: int | None = None,
) -> float:
    """The duration of the motion :func:`optimize` would start from, cheaply (no solve, no
    certificate): the corridor route timed by toppra, smoothed and rescaled to its binding limit
    [s]. The pipeline certifies this motion as its fallback and returns it or a faster one, so it
    estimates (from above, when it certifies) what :func:`optimize` gives. ``inf`` when there is
    no corridor or no route on that elbow branch.
    """
    robot = robot if robot is not None else Scara()
    field = field if field is not None else ObstacleField.from_scenario(scenario)
    path = _checked_path(path_points, scenario)
    corridor = build_corridor(path, scenario, field=field, robot=robot)
    if not corridor.ok:
        return math.inf
    route = corridor_route(
        corridor, scenario.start, scenario.goal, robot, elbow=_branch(scenario, elbow)
    )
    if route.path is None:
        return math.inf
    idyn = cached_drake_model(robot).inverse_dynamics
    topt = time_optimal(route.path, robot, inverse_dynamics_fn=idyn)
    if not topt.ok:
        return math.inf
    guess, _ = rescale(PathMotion(route.path, smoothed_law(topt)), robot, JointLimits.plane(robot))
    return float(guess.duration_s)
