"""The plane's refinement: the shared KTO program (:mod:`optimization.core.kto`) with the tool
point kept in its corridor.

The plant's third position (the quill) is held at 0 by its position bounds. Choices (measured on a
throw-away prototype of this pipeline before it was written):

- **control points** ``round(12 + 30 * L)`` for a path of ``L`` metres, capped at 30 (enough to
  follow a corridor of 1-2 cm disks around a few corners; more slows SNOPT down);
- the seed is the guess fitted with 8 samples per control point, its duration stretched to the
  boundary of the rate bounds and of the torque bounds at the sampled times (a feasible start);
- torque bounds at 40 evenly spaced normalised times (they hold only there; the pipeline checks
  densely and rescales afterwards), by default with the vectorised analytic constraint of
  :mod:`optimization.core.effort` (same model as the plant, 60x cheaper than Drake's per-sample
  ``AddEffortBoundsAtNormalizedTimes``, which remains available as ``effort=Effort.DRAKE``);
- the tool point in disk ``k`` at the normalised time at which the guess lies deepest in it,
  and in the overlap of disks ``k`` and ``k+1`` when the guess lies deepest there
  (:func:`corridor_samples`): every two consecutive samples share a convex disk, and the guess
  satisfies them all, so SNOPT starts feasible (seeding it with constraints the guess violated
  made it end slower than the guess); ``PointToPointDistanceConstraint`` in C++ (squared
  distance, so smooth at the centre).
"""

from __future__ import annotations

import enum
import math
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.interpolate import BSpline

from optimization.core.kto import (
    ORDER,
    KtoProgram,
    fit_control_points,
    snopt_available,
    stretch_factor,
    vec,
)
from optimization.core.motion import Motion, SplineMotion
from optimization.core.paths import clamped_uniform_knots
from optimization.plane.corridor import DiskCorridor
from scara import Scara, fk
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

#: Samples of the guess per control point in its least-squares fit to the basis.
FIT_SAMPLES_PER_POINT = 8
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


def default_num_control_points(path_length_m: float) -> int:
    """Return ``round(12 + 30 * L)`` capped to ``[12, 30]``."""
    return int(min(30, max(12, round(12 + 30.0 * path_length_m))))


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
    corridor: DiskCorridor,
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
    corridor : DiskCorridor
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


def refine(
    corridor: DiskCorridor,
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
    corridor : DiskCorridor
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
    robot = model.robot
    n = int(num_control_points)
    order = ORDER
    start = time.perf_counter()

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

    if not snopt_available():
        return failed("SNOPT is not available in this Drake build")

    s_effort = np.linspace(0.0, 1.0, num_effort_samples)
    cp2, duration = fit_control_points(guess, n, samples_per_point=FIT_SAMPLES_PER_POINT)
    rates = (robot.velocity, robot.acceleration, robot.jerk)
    duration *= stretch_factor(cp2, duration, rates, torque=(robot, s_effort, robot.torque))
    q_start, q_goal = cp2[0].copy(), cp2[-1].copy()
    fitted = BSpline(clamped_uniform_knots(n, order, 0.0, 1.0), cp2, order - 1)
    samples = corridor_samples(
        corridor, lambda s: fk(robot, fitted(s)), disk_times, subdivisions=subdivisions
    )
    program = _plane_program(cp2, duration, robot, energy_weight)
    _bound_torques(program, model, effort, s_effort)
    _keep_in_disks(program, model, samples)
    solution = program.solve(max_iterations, solver_options)
    solver_status = solution.status
    if solution.control_points is None or solution.knots is None:
        return failed("the solver returned non-finite control points", solver_status)
    knots = solution.knots
    cp = solution.control_points[:, :2].copy()
    err = max(float(np.abs(cp[:3] - q_start).max()), float(np.abs(cp[-3:] - q_goal).max()))
    if err > _END_SNAP_TOL_RAD:
        return failed(f"end positions missed by {err:.3g} rad", solver_status)
    cp[:3], cp[-3:] = q_start, q_goal  # exact rest at the exact start and goal
    final_duration = float(knots[-1] - knots[0])
    if not (math.isfinite(final_duration) and final_duration > 0):
        return failed(f"non-positive duration {final_duration!r}", solver_status)
    motion = SplineMotion(spline=BSpline(knots - knots[0], cp, order - 1))
    status = RefineStatus.SOLVED if solution.success else RefineStatus.NOT_CONVERGED
    return RefineResult(
        status,
        motion,
        "SNOPT",
        solver_status,
        time.perf_counter() - start,
        n,
        order,
        "" if solution.success else "the solver stopped before convergence",
    )


def _plane_program(cp2: Array, duration: float, robot: Scara, energy_weight: float) -> KtoProgram:
    """The shared KTO program for joints 1-2, with joint 3 held at 0 (its rate bounds only keep
    the program bounded)."""
    n = cp2.shape[0]
    return KtoProgram(
        np.hstack([cp2, np.zeros((n, 1))]),
        duration,
        lower=np.r_[robot.q_lower(), 0.0],
        upper=np.r_[robot.q_upper(), 0.0],
        velocity=np.r_[np.asarray(robot.velocity), 1.0],
        acceleration=(
            -np.r_[np.asarray(robot.acceleration), 1.0],
            np.r_[np.asarray(robot.acceleration), 1.0],
        ),
        jerk=np.r_[np.asarray(robot.jerk), 1.0],
        energy_weight=energy_weight,
    )


def _bound_torques(program: KtoProgram, model: DrakeModel, effort: Effort, s_effort: Array) -> None:
    """The torque bounds at the normalised times ``s_effort`` (module docstring)."""
    robot = model.robot
    if effort is Effort.DRAKE:
        tau = np.r_[np.asarray(robot.torque), 1e3]
        program.kto.AddEffortBoundsAtNormalizedTimes(
            model.plant, vec(s_effort), vec(-tau), vec(tau), model.context
        )
    elif effort is Effort.ANALYTIC:
        program.add_torque_bounds(robot, robot.torque, s_effort)
    else:
        raise ValueError(
            f"effort must be an Effort ({', '.join(e.value for e in Effort)}), got {effort!r}"
        )


def _keep_in_disks(program: KtoProgram, model: DrakeModel, samples: CorridorSamples) -> None:
    """The tool point inside each sample's disk at its normalised time (C++ constraints on the
    squared distance, smooth at the centre)."""
    from pydrake.multibody.inverse_kinematics import PointToPointDistanceConstraint

    z = model.tool_height_m
    world = model.plant.world_frame()
    for s_k, c_k, r_k in zip(samples.times, samples.centers, samples.radii, strict=True):
        constraint = PointToPointDistanceConstraint(
            model.plant,
            model.tool_frame,
            vec(np.zeros(3)),
            world,
            vec([c_k[0], c_k[1], z]),
            0.0,
            float(r_k),
            model.context,
        )
        program.kto.AddPathPositionConstraint(constraint, float(s_k))
