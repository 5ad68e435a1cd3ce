"""Refinement of a timed guess inside the corridor with Drake's KinematicTrajectoryOptimization.

The decision variables are the control points of a clamped joint-space B-spline over the plant's
three positions (theta1, theta2 and the quill d3, pinned to 0 by its position bounds) and the
duration. Choices (measured on a throw-away prototype of this pipeline before it was written):

- **order 5** (quartic): position, velocity and acceleration are continuous, the jerk is
  continuous and piecewise linear, and the velocity, acceleration and jerk bounds act on the
  control points of the derivative splines, so they hold on the whole trajectory;
- **control points** ``round(12 + 30 * L)`` for a path of ``L`` metres, capped at 30 (enough to
  follow a corridor of 1-2 cm disks around a few corners; more slows SNOPT down);
- rest to rest: position, velocity and acceleration fixed at both ends;
- the seed is the guess fitted to the basis by least squares, its duration scaled to the
  boundary of KTO's control-point rate bounds and of the torque bounds (a feasible start);
- torque bounds at 40 evenly spaced normalised times (they hold only there; the pipeline checks
  densely and rescales afterwards), by default with the vectorised analytic constraint of
  :mod:`optimization.core.effort` (same model as the plant, 60x cheaper than Drake's per-sample
  ``AddEffortBoundsAtNormalizedTimes``, which remains available as ``effort=Effort.DRAKE``);
- the tool point in disk ``k`` at the normalised time at which the guess lies deepest in it,
  and in the overlap of disks ``k`` and ``k+1`` when the guess lies deepest there
  (:func:`corridor_samples`): every two consecutive samples share a convex disk, and the guess
  satisfies them all, so SNOPT starts feasible (seeding it with constraints the guess violated
  made it end slower than the guess); ``PointToPointDistanceConstraint`` in C++ (squared
  distance, so smooth at the centre);
- cost: duration, plus a small path-energy term (the sum of squared control-point differences,
  a smooth stand-in for the path length: Drake's ``AddPathLengthCost`` is a sum of norms that is
  not differentiable where rest-to-rest makes control points coincide);
- SNOPT with a major-iteration cap, no time limit (so that the result is deterministic), major
  optimality tolerance 1e-6.
"""

from __future__ import annotations

import enum
import math
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.interpolate import BSpline

from optimization.core.effort import TorqueSamples
from optimization.core.motion import Motion, SplineMotion, clamped_uniform_knots
from optimization.plane.corridor import Corridor
from scara import Scara, fk, inverse_dynamics
from scara.drake_model import DrakeModel

__all__ = [
    "CorridorSamples",
    "Effort",
    "RefineResult",
    "RefineStatus",
    "corridor_samples",
    "default_num_control_points",
    "refine",
]

Array = NDArray[np.float64]

#: B-spline order of the refined trajectory (degree 4).
ORDER = 5
#: Largest error allowed on the end positions before they are snapped exactly [rad].
_END_SNAP_TOL_RAD = 1e-5


class Effort(enum.StrEnum):
    """How :func:`refine` bounds the joint torques at its sample times."""

    ANALYTIC = "analytic"  # one vectorised constraint, this toolkit's rigid-body model
    DRAKE = "drake"  # Drake's AddEffortBoundsAtNormalizedTimes (the plant's inverse dynamics)


class RefineStatus(enum.StrEnum):
    """Outcome of :func:`refine`."""

    SOLVED = "solved"  # the solver reports success
    NOT_CONVERGED = "not_converged"  # stopped early (e.g. iteration cap); trajectory available
    FAILED = "failed"  # no usable trajectory


@dataclass(frozen=True)
class RefineResult:
    """What :func:`refine` returns.

    Attributes
    ----------
    status : RefineStatus
    motion : SplineMotion or None
        The refined trajectory (planar joints only), ``None`` when FAILED.
    solver : str
        Solver name (``"SNOPT"``).
    solver_status : str
        The solver's own result (``SolutionResult`` and SNOPT info code).
    solve_time_s : float
        Wall time of the solve [s] (not part of any output that must be deterministic).
    num_control_points : int
    order : int
    message : str
    """

    status: RefineStatus
    motion: SplineMotion | None
    solver: str
    solver_status: str
    solve_time_s: float
    num_control_points: int
    order: int = ORDER
    message: str = ""


def _vec(x: ArrayLike) -> Any:
    """A float vector for pydrake calls (their stubs type arrays loosely)."""
    return np.asarray(x, dtype=float)


def default_num_control_points(path_length_m: float) -> int:
    """Return ``round(12 + 30 * L)`` capped to ``[12, 30]``."""
    return int(min(30, max(12, round(12 + 30.0 * path_length_m))))


def _fit_control_points(guess: Motion, num_control_points: int, order: int) -> tuple[Array, float]:
    """Least-squares fit of the guess in the clamped uniform basis, rest at both ends.

    The first and last ``3`` control points equal the end positions, which makes velocity and
    acceleration zero there.
    """
    duration = guess.duration_s
    n = num_control_points
    knots = clamped_uniform_knots(n, order, 0.0, 1.0)
    s = np.linspace(0.0, 1.0, 8 * n + 1)
    q, *_ = guess.evaluate(s * duration)
    basis = BSpline.design_matrix(s, knots, order - 1).toarray()
    fixed = 3
    cp = np.empty((n, 2))
    cp[:fixed] = q[0]
    cp[-fixed:] = q[-1]
    rhs = (
        q
        - basis[:, :fixed].sum(axis=1)[:, None] * q[0]
        - basis[:, -fixed:].sum(axis=1)[:, None] * q[-1]
    )
    cp[fixed:-fixed] = np.linalg.lstsq(basis[:, fixed:-fixed], rhs, rcond=None)[0]
    return cp, duration


@dataclass(frozen=True)
class CorridorSamples:
    """Normalised times and, for each, a disk the tool must be inside then.

    Attributes
    ----------
    times : (M,) ndarray
        In ``(0, 1)``, increasing.
    centers : (M, 2) ndarray
        [m]
    radii : (M,) ndarray
        [m]
    """

    times: Array
    centers: Array
    radii: Array


def lens_disk(c1: Array, r1: float, c2: Array, r2: float) -> tuple[Array, float]:
    """Return the largest disk inside the intersection of two disks (radius <= 0 if empty)."""
    d = float(np.linalg.norm(c2 - c1))
    if d <= abs(r1 - r2):  # one disk inside the other
        return (c1, r1) if r1 <= r2 else (c2, r2)
    along = 0.5 * ((d - r2) + r1)
    return c1 + (c2 - c1) * (along / d), 0.5 * (r1 + r2 - d)


def corridor_samples(
    corridor: Corridor,
    tool_at: Callable[[Array], Array],
    disk_times: ArrayLike,
    *,
    subdivisions: int = 1,
    grid: int = 4001,
) -> CorridorSamples:
    """Return where the tool must be, and when, to stay in the corridor, consistent with a guess.

    ``tool_at`` gives the guess's tool point at normalised times. For each disk ``k`` the sample
    time ``t_k`` is when the guess lies deepest in disk ``k`` (searched between the neighbouring
    ``disk_times``, in order); between ``t_k`` and ``t_{k+1}`` the time ``tau_k`` at which the
    guess lies deepest in the overlap of the two disks gets two constraints, one per disk (the
    overlap is convex). Consecutive samples then share one convex disk (``t_k`` and ``tau_k`` share
    disk ``k``, ``tau_k`` and ``t_{k+1}`` disk ``k+1``), so the chord between them stays in the
    corridor and the curve can only leave it by bending; and the guess satisfies every sample,
    so the solver starts feasible. ``subdivisions - 1`` more samples go evenly between two
    consecutive ones, in their shared disk (only where the guess is inside it). Where the guess
    misses an overlap, the largest disk inside it (:func:`lens_disk`) at the middle time is used
    instead; a disk the guess misses gets no sample of its own. Times at 0 or 1 are dropped.

    Parameters
    ----------
    corridor : Corridor
    tool_at : callable
        ``(M,)`` normalised times -> ``(M, 2)`` tool points [m].
    disk_times : (K,) array_like
        Normalised times at which the guess passes the disks, non-decreasing.
    subdivisions : int, keyword-only
        >= 1.
    grid : int, keyword-only
        Number of normalised times on which the guess is searched.
    """
    base = np.asarray(disk_times, dtype=float)
    k_count = corridor.num_disks
    if base.shape != (k_count,):
        raise ValueError(f"disk_times must have shape ({k_count},), got {base.shape}")
    s = np.linspace(0.0, 1.0, int(grid))
    p = tool_at(s)
    depth = corridor.radii[None, :] - np.hypot(
        p[:, None, 0] - corridor.centers[None, :, 0], p[:, None, 1] - corridor.centers[None, :, 1]
    )
    idx = np.clip(np.searchsorted(s, base), 0, s.size - 1)
    # Deepest passage through each disk, in order.
    t_idx = np.empty(k_count, dtype=np.intp)
    lo = 0
    for k in range(k_count):
        hi = int(idx[k + 1]) if k + 1 < k_count else s.size - 1
        hi = max(hi, lo)
        t_idx[k] = lo + int(np.argmax(depth[lo : hi + 1, k]))
        lo = int(t_idx[k])
    entries: list[tuple[float, Array, float]] = []

    def add(i: int, c: Array, r: float) -> None:
        entries.append((float(s[i]), c, r))

    def fill(i0: int, i1: int, k: int) -> None:
        for j in range(1, int(subdivisions)):
            i = i0 + (i1 - i0) * j // int(subdivisions)
            if i0 < i < i1 and depth[i, k] >= 0.0:
                add(i, corridor.centers[k], float(corridor.radii[k]))

    for k in range(k_count):
        ck, rk = corridor.centers[k], float(corridor.radii[k])
        if depth[t_idx[k], k] >= 0.0:
            add(int(t_idx[k]), ck, rk)
        if k + 1 == k_count:
            break
        i0, i1 = int(t_idx[k]), int(t_idx[k + 1])
        both = np.minimum(depth[i0 : i1 + 1, k], depth[i0 : i1 + 1, k + 1])
        cn, rn = corridor.centers[k + 1], float(corridor.radii[k + 1])
        if both.size and both.max() >= 0.0:
            tau = i0 + int(np.argmax(both))
            fill(i0, tau, k)
            add(tau, ck, rk)
            add(tau, cn, rn)
            fill(tau, i1, k + 1)
        else:
            lens_c, lens_r = lens_disk(ck, rk, cn, rn)
            if lens_r > 0:
                add((i0 + i1) // 2, lens_c, lens_r)
    times = np.asarray([e[0] for e in entries])
    keep = (times > 0.0) & (times < 1.0)
    return CorridorSamples(
        times=times[keep],
        centers=np.asarray([e[1] for e in entries]).reshape(-1, 2)[keep],
        radii=np.asarray([e[2] for e in entries])[keep],
    )


def _feasible_time_factor(
    cp: Array, order: int, duration: float, robot: Scara, s_effort: Array
) -> float:
    """Return the time factor that puts the fitted guess on the boundary of KTO's rate bounds.

    KTO bounds velocity, acceleration and jerk through the control points of the derivative
    splines, which is stricter than the sampled limits the guess was rescaled to, and the torque
    at ``s_effort``. Starting the solver on the boundary of the feasible set (rather than outside
    it) avoids landing on a slower point than the guess.
    """
    spline = BSpline(clamped_uniform_knots(cp.shape[0], order, 0.0, duration), cp, order - 1)
    factor = 0.0
    for m, lim in ((1, robot.velocity), (2, robot.acceleration), (3, robot.jerk)):
        ratio = float(np.max(np.abs(spline.derivative(m).c) / np.asarray(lim)))
        factor = max(factor, ratio ** (1.0 / m))
    t = s_effort * duration
    tau = inverse_dynamics(robot, spline(t), spline(t, nu=1), spline(t, nu=2))
    factor = max(factor, float(np.max(np.abs(tau) / np.asarray(robot.torque))) ** 0.5)
    return factor if math.isfinite(factor) and factor > 0 else 1.0


def refine(
    corridor: Corridor,
    guess: Motion,
    disk_times: ArrayLike,
    model: DrakeModel,
    *,
    num_control_points: int,
    subdivisions: int = 1,
    max_iterations: int = 60,
    num_effort_samples: int = 40,
    effort: Effort = Effort.ANALYTIC,
    energy_weight: float = 1e-3,
    solver_options: Mapping[str, int | float | str] | None = None,
) -> RefineResult:
    """Optimise a rest-to-rest trajectory in the corridor under every motion limit.

    Parameters
    ----------
    corridor : Corridor
        The disks the tool must visit.
    guess : Motion
        A timed trajectory from start to goal at rest (the smoothed toppra motion).
    disk_times : (K,) array_like
        Normalised times at which the guess passes each disk; the corridor samples are chosen
        around them on the guess as fitted to the spline basis (:func:`corridor_samples`).
    model : DrakeModel
        The plant (tool frame) and robot limits.
    num_control_points : int, keyword-only
    subdivisions : int, keyword-only
        Extra corridor samples between consecutive ones (see :func:`corridor_samples`).
    max_iterations : int, keyword-only
        SNOPT major-iteration cap.
    num_effort_samples : int, keyword-only
        Normalised times at which torque is bounded.
    effort : Effort, keyword-only
        How torque is bounded: one vectorised constraint over all samples with the analytic
        rigid-body model (:mod:`optimization.core.effort`, fast), or Drake's
        ``AddEffortBoundsAtNormalizedTimes`` on the plant (one AutoDiff constraint per sample,
        ~60x slower per evaluation, same model).
    energy_weight : float, keyword-only
        Weight of the path-energy regulariser relative to the duration [1/rad^2 s].
    solver_options : mapping, keyword-only
        Extra SNOPT options (name -> value), applied last.

    Returns
    -------
    RefineResult
    """
    from pydrake.math import BsplineBasis, KnotVectorType
    from pydrake.multibody.inverse_kinematics import PointToPointDistanceConstraint
    from pydrake.planning import KinematicTrajectoryOptimization
    from pydrake.solvers import SnoptSolver, SolverOptions
    from pydrake.trajectories import BsplineTrajectory

    robot = model.robot
    n = int(num_control_points)
    order = ORDER
    start = time.perf_counter()
    solver = SnoptSolver()

    def failed(message: str, solver_status: str = "") -> RefineResult:
        return RefineResult(
            RefineStatus.FAILED,
            None,
            "SNOPT",
            solver_status,
            time.perf_counter() - start,
            n,
            order,
            message,
        )

    if not solver.available() or not solver.enabled():
        return failed("SNOPT is not available in this Drake build")

    s_effort = np.linspace(0.0, 1.0, num_effort_samples)
    cp2, duration = _fit_control_points(guess, n, order)
    duration *= _feasible_time_factor(cp2, order, duration, robot, s_effort)
    q_start, q_goal = cp2[0].copy(), cp2[-1].copy()
    fitted = BSpline(clamped_uniform_knots(n, order, 0.0, 1.0), cp2, order - 1)
    samples = corridor_samples(
        corridor, lambda s: fk(robot, fitted(s)), disk_times, subdivisions=subdivisions
    )
    cp3 = np.hstack([cp2, np.zeros((n, 1))])
    basis = BsplineBasis(order, n, KnotVectorType.kClampedUniform, 0.0, duration)
    initial = BsplineTrajectory(basis, [cp3[i].reshape(3, 1) for i in range(n)])

    kto = KinematicTrajectoryOptimization(3, n, order, duration)
    prog = kto.get_mutable_prog()
    kto.SetInitialGuess(initial)
    big = 1e3
    kto.AddPositionBounds(np.r_[robot.q_lower(), 0.0], np.r_[robot.q_upper(), 0.0])
    for add, lim in (
        (kto.AddVelocityBounds, robot.velocity),
        (kto.AddAccelerationBounds, robot.acceleration),
        (kto.AddJerkBounds, robot.jerk),
    ):
        ub = np.r_[np.asarray(lim), 1.0]
        add(-ub, ub)
    kto.AddDurationConstraint(0.05 * duration, 4.0 * duration)
    kto.AddDurationCost(1.0)
    if energy_weight > 0:
        kto.AddPathEnergyCost(energy_weight)
    zero3 = _vec(np.zeros(3))
    for s, q_end in ((0.0, q_start), (1.0, q_goal)):
        q3 = _vec(np.r_[q_end, 0.0])
        kto.AddPathPositionConstraint(q3, q3, s)
        kto.AddPathVelocityConstraint(zero3, zero3, s)
        kto.AddPathAccelerationConstraint(zero3, zero3, s)
    if effort is Effort.DRAKE:
        tau = np.r_[np.asarray(robot.torque), big]
        kto.AddEffortBoundsAtNormalizedTimes(
            model.plant, _vec(s_effort), _vec(-tau), _vec(tau), model.context
        )
    elif effort is Effort.ANALYTIC:
        torque_samples = TorqueSamples.build(robot, n, order, s_effort)
        cps = kto.control_points()
        variables = np.concatenate([cps[0, :], cps[1, :], [kto.duration()]])
        tau = np.repeat(np.asarray(robot.torque), s_effort.size)
        prog.AddConstraint(
            torque_samples.constraint_function(), _vec(-tau), _vec(tau), variables, "joint torque"
        )
    else:
        raise ValueError(
            f"effort must be an Effort ({', '.join(e.value for e in Effort)}), got {effort!r}"
        )

    z = model.tool_height_m
    world = model.plant.world_frame()

    def keep_in_disk(center: Array, radius: float, s: float) -> None:
        constraint = PointToPointDistanceConstraint(
            model.plant,
            model.tool_frame,
            _vec(np.zeros(3)),
            world,
            _vec([center[0], center[1], z]),
            0.0,
            float(radius),
            model.context,
        )
        kto.AddPathPositionConstraint(constraint, float(s))

    for s_k, c_k, r_k in zip(samples.times, samples.centers, samples.radii, strict=True):
        keep_in_disk(c_k, float(r_k), float(s_k))

    options = SolverOptions()
    sid = solver.solver_id()
    options.SetOption(sid, "Major iterations limit", int(max_iterations))
    options.SetOption(sid, "Iterations limit", 20000)
    # 1e-5 let SNOPT stop at the seed in a fifth of the benchmark cases (ratio ~1.35 instead of
    # ~1.1 with 1e-6 or 1e-7); 1e-7 only costs time.
    options.SetOption(sid, "Major optimality tolerance", 1e-6)
    options.SetOption(sid, "Major feasibility tolerance", 1e-7)
    for name, value in (solver_options or {}).items():
        options.SetOption(sid, name, value)
    result = solver.Solve(prog, None, options)
    info = getattr(result.get_solver_details(), "info", None)
    solver_status = f"{result.get_solution_result().name} (SNOPT info {info})"
    traj = kto.ReconstructTrajectory(result)
    cps = np.hstack(traj.control_points()).T
    knots = np.asarray(traj.basis().knots(), dtype=float)
    if cps.shape != (n, 3) or not np.all(np.isfinite(cps)) or not np.all(np.isfinite(knots)):
        return failed("the solver returned non-finite control points", solver_status)
    cp = cps[:, :2].copy()
    err = max(float(np.abs(cp[:3] - q_start).max()), float(np.abs(cp[-3:] - q_goal).max()))
    if err > _END_SNAP_TOL_RAD:
        return failed(f"end positions missed by {err:.3g} rad", solver_status)
    cp[:3], cp[-3:] = q_start, q_goal  # exact rest at the exact start and goal
    final_duration = float(knots[-1] - knots[0])
    if not (math.isfinite(final_duration) and final_duration > 0):
        return failed(f"non-positive duration {final_duration!r}", solver_status)
    motion = SplineMotion(spline=BSpline(knots - knots[0], cp, order - 1))
    status = RefineStatus.SOLVED if result.is_success() else RefineStatus.NOT_CONVERGED
    return RefineResult(
        status,
        motion,
        "SNOPT",
        solver_status,
        time.perf_counter() - start,
        n,
        order,
        "" if result.is_success() else "the solver stopped before convergence",
    )
