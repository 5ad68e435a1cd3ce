"""Drake's KinematicTrajectoryOptimization over the three joints, inside the box corridor.

The decision variables are the control points of a clamped uniform B-spline of order 5 over
``(theta1, theta2, d3)`` and the duration. Constraints:

- **every control point in a box** of the chain (:mod:`optimization.arm.boxes`): each knot span
  is given a box (the box that holds the seed during that span, in order), and a control point
  must lie in the boxes of all the spans it shapes (their intersection, a box). A span lies in
  the convex hull of its control points, hence in its box: the whole arm is free at every
  instant, not only at samples;
- velocity, acceleration and jerk bounds per joint (on the derivative splines' control points,
  so they hold everywhere); joint 3's force ``(m3 + payload)(d3_dd - g)`` is linear in its
  acceleration, so its bound narrows joint 3's acceleration bounds (exact, everywhere);
- torques of joints 1-2 at 40 normalised times (the analytic model with the payload,
  :class:`optimization.core.effort.TorqueSamples`; between samples the certificate bounds them);
- rest to rest at the planned start and goal; joint limits.

Cost: the duration plus a small path-energy term. Seed: the corridor's guide polyline (free,
each segment in one box) timed rest to rest per segment, fitted to the basis by least squares,
its duration stretched to the boundary of the rate bounds. SNOPT with a
major-iteration cap (deterministic).
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.interpolate import BSpline

from optimization.arm.boxes import Box, box_chain
from optimization.core.kto import (
    FIXED_AT_ENDS,
    ORDER,
    KtoProgram,
    fit_control_points,
    snopt_available,
    stretch_factor,
    vec,
)
from optimization.core.limits import JointLimits
from optimization.core.motion import Motion, SplineMotion
from optimization.core.outcome import SolverInfo
from optimization.core.timing import polyline_motion
from scara import Scara
from scara.dynamics import STANDARD_GRAVITY_M_S2
from tpp.cspace.checker import ArmChecker
from tpp.cspace.planner import ArmPlan
from tpp.problem.scenario3d import Scenario3D

__all__ = ["ArmRefined", "refine_in_boxes", "refine_sampled"]

Array = NDArray[np.float64]
#: Samples of the guess per control point in its least-squares fit to the basis.
FIT_SAMPLES_PER_POINT = 10
#: Normalised times at which :func:`refine_sampled` keeps the arm in a proven-free box.
SAMPLES = 60


@dataclass(frozen=True)
class ArmRefined:
    """A refined motion (None when the refinement gave none, ``message`` says why), the solver's
    run, and the boxes of the corridor used."""

    motion: Motion | None
    message: str
    solver: SolverInfo | None
    boxes: int


def _span_boxes(guess: Motion, boxes: list[Box], spans: int) -> list[int] | None:
    """The box of each knot span, in order (never going back): the first of the boxes that hold
    most of the guess over the span (the guess may straddle two where it passes from one to the
    next); the spans that the pinned end points shape get the first and the last box (they hold
    start and goal). None when a span leaves them all. Whatever the choice, a control point
    then has to lie in the boxes of all its spans (:func:`_point_boxes`)."""
    out: list[int] = []
    current = 0
    t = guess.duration_s
    for j in range(spans):
        if j < FIXED_AT_ENDS:
            out.append(0)
            continue
        if j >= spans - FIXED_AT_ENDS:
            out.append(len(boxes) - 1)
            continue
        q = guess.evaluate(np.linspace(j / spans, (j + 1) / spans, 9) * t)[0]
        ahead = range(current, len(boxes))
        held = [int(boxes[b].contains(q, tol=1e-9).sum()) for b in ahead]
        if max(held) == 0:
            return None
        current = ahead[int(np.argmax(held))]  # the first of the boxes that hold the most
        out.append(current)
    return out


def _point_boxes(boxes: list[Box], span_box: list[int], n: int) -> list[Box] | None:
    """Per control point, the intersection of the boxes of the spans it shapes."""
    out = []
    for i in range(n):
        spans = range(max(0, i - ORDER + 1), min(i, n - ORDER) + 1)
        box = boxes[span_box[spans[0]]]
        for j in spans:
            box = box.intersect(boxes[span_box[j]])
        if box.empty:
            return None
        out.append(box)
    return out


def refine_in_boxes(
    scenario: Scenario3D,
    plan: ArmPlan,
    *,
    robot: Scara,
    limits: JointLimits,
    max_iterations: int = 60,
    num_effort_samples: int = 40,
    energy_weight: float = 1e-3,
) -> ArmRefined:
    """Optimise a rest-to-rest trajectory inside the box corridor (module docstring)."""
    checker = ArmChecker.from_scenario(scenario, robot, 0.0)
    corridor = box_chain(checker, plan.q)
    if corridor is None:
        return ArmRefined(None, "no box corridor around the path", None, 0)
    boxes = corridor.boxes
    guess = polyline_motion(robot, limits, corridor.guide)
    chosen = None
    for n in (max(12, 4 * len(boxes) + 8), 8 * len(boxes) + 8, 16 * len(boxes) + 8):
        span_box = _span_boxes(guess, boxes, n - ORDER + 1)
        if span_box is None:
            continue
        point_box = _point_boxes(boxes, span_box, n)
        if point_box is not None:
            chosen = (n, point_box)
            break
    if chosen is None:
        return ArmRefined(None, "the seed does not fit the box corridor", None, len(boxes))
    n, point_box = chosen

    def in_boxes(prog: Any, kto: Any) -> None:
        cps = kto.control_points()
        for i, box in enumerate(point_box):
            prog.AddBoundingBoxConstraint(vec(box.lo), vec(box.hi), cps[:, i])

    return _solve(
        guess,
        n,
        in_boxes,
        robot,
        limits,
        max_iterations,
        num_effort_samples,
        energy_weight,
        {"boxes": len(boxes)},
    )


def refine_sampled(
    scenario: Scenario3D,
    seed: Motion,
    *,
    robot: Scara,
    limits: JointLimits,
    samples: int = SAMPLES,
    max_iterations: int = 60,
    num_effort_samples: int = 40,
    energy_weight: float = 1e-3,
    keep_m: tuple[float, float] = (0.0, 0.0),
) -> ArmRefined:
    """Optimise a rest-to-rest trajectory near ``seed`` (the blended polyline,
    :func:`optimization.arm.blend.blended_seed`): at ``samples`` normalised times the arm must
    be in a box proven free around where the seed is then (grown as the corridor's are, the
    quill no deeper than the seed's). Unlike :func:`refine_in_boxes` this holds at those times
    only: between them the certificate decides (it bounds every body's clearance there).

    ``keep_m``: a vertical rise at the start and descent at the goal of these lengths [m]
    that the motion must keep exactly (a pick-and-place leg's depart and approach,
    :func:`_vertical_ends`); the seed must follow them too."""
    from optimization.arm.boxes import box_around

    checker = ArmChecker.from_scenario(scenario, robot, 0.0)
    times = np.linspace(0.0, 1.0, samples + 2)[1:-1]
    q = seed.evaluate(times * seed.duration_s)[0]
    # Where the seed has no room for a box (it touches the margin there), no sample: the
    # certificate decides there as between the others.
    placed = []
    for s_k, p in zip(times, q, strict=True):
        box = box_around(checker, p)
        if box is not None:
            placed.append((float(s_k), box))
    if len(placed) < samples // 2:
        return ArmRefined(None, "the seed passes where few boxes are proven free", None, 0)
    n = int(min(60, max(16, round(12 + 8 * seed.duration_s))))

    def at_samples(prog: Any, kto: Any) -> None:
        for s_k, box in placed:
            kto.AddPathPositionConstraint(vec(box.lo), vec(box.hi), s_k)

    return _solve(
        seed,
        n,
        at_samples,
        robot,
        limits,
        max_iterations,
        num_effort_samples,
        energy_weight,
        {"samples": len(placed)},
        keep_m,
    )


def _solve(
    guess: Motion,
    n: int,
    constrain: Callable[[Any, Any], None],
    robot: Scara,
    limits: JointLimits,
    max_iterations: int,
    num_effort_samples: int,
    energy_weight: float,
    extra: dict[str, int],
    keep_m: tuple[float, float] = (0.0, 0.0),
) -> ArmRefined:
    """One solve of the shared KTO program (:mod:`optimization.core.kto`) seeded with ``guess``
    fitted to ``n`` control points, with the corridor's constraints added by
    ``constrain(prog, kto)`` (module docstring) and the vertical ends ``keep_m``
    (:func:`_vertical_ends`)."""
    boxes_count = int(extra.get("boxes", 0))
    if not snopt_available():
        return ArmRefined(None, "SNOPT is not available in this Drake build", None, boxes_count)
    start_time = time.perf_counter()
    cp, duration = fit_control_points(guess, n, samples_per_point=FIT_SAMPLES_PER_POINT)
    ends = _vertical_ends(guess, cp, keep_m)
    if ends is None:
        return ArmRefined(None, "no room for the vertical depart and approach", None, boxes_count)
    for end in ends:
        cp[end.points, :2] = end.theta
    rates = (limits.velocity, limits.acceleration, limits.jerk)
    duration *= stretch_factor(cp, duration, rates)
    # Joint 3's force (m3 + payload)(d3_dd - g) is linear in its acceleration: its bound narrows
    # joint 3's acceleration bounds.
    mass = robot.m3_kg + limits.payload_kg
    g = STANDARD_GRAVITY_M_S2
    a_lo, a_hi = -limits.acceleration.copy(), limits.acceleration.copy()
    a_lo[2] = max(a_lo[2], g - limits.effort[2] / mass)
    a_hi[2] = min(a_hi[2], g + limits.effort[2] / mass)
    program = KtoProgram(
        cp,
        duration,
        lower=np.array([*robot.q_lower(), 0.0]),
        upper=np.array([*robot.q_upper(), robot.d3_max_m]),
        velocity=limits.velocity,
        acceleration=(a_lo, a_hi),
        jerk=limits.jerk,
        energy_weight=energy_weight,
    )
    kto, prog = program.kto, program.prog
    constrain(prog, kto)
    cps = kto.control_points()
    inf = np.full(3, np.inf)
    for end in ends:
        for i in end.points:
            prog.AddBoundingBoxConstraint(vec(end.theta), vec(end.theta), cps[:2, i])
        hi_v = inf.copy()
        hi_v[2] = end.d3
        kto.AddPathPositionConstraint(vec(-inf), vec(hi_v), end.s)
    s_effort = np.linspace(0.0, 1.0, num_effort_samples)
    loaded = dataclasses.replace(robot, m2_kg=robot.m2_kg + limits.payload_kg)
    program.add_torque_bounds(loaded, limits.effort[:2], s_effort)
    solution = program.solve(max_iterations)
    details = SolverInfo(
        name="SNOPT",
        status=solution.status,
        solve_time_s=time.perf_counter() - start_time,
        attempts=1,
        num_control_points=n,
        order=ORDER,
        extra=extra,
    )
    if solution.control_points is None or solution.knots is None:
        return ArmRefined(
            None, "the solver returned non-finite control points", details, boxes_count
        )
    out, knots = solution.control_points, solution.knots
    out[:FIXED_AT_ENDS], out[-FIXED_AT_ENDS:] = cp[0], cp[-1]  # exact rest at start and goal
    for end in ends:
        out[end.points, :2] = end.theta  # exactly vertical (the bounds hold to rounding)
    length = float(knots[-1] - knots[0])
    if not (math.isfinite(length) and length > 0):
        return ArmRefined(None, f"non-positive duration {length!r}", details, boxes_count)
    spline = BSpline(knots - knots[0], out, ORDER - 1)
    for end in ends:
        d3 = float(spline(end.s * length)[2])
        if d3 - end.d3 > 1e-9:
            return ArmRefined(
                None, "the solution leaves a vertical end too early", details, boxes_count
            )
    return ArmRefined(SplineMotion(spline=spline), "", details, boxes_count)


@dataclass(frozen=True)
class _VerticalEnd:
    """Control points whose ``(theta1, theta2)`` are pinned to ``theta`` (so every knot span
    that they alone shape is vertical), and the normalised time ``s`` at the inner end of
    those spans, where the quill must be at least as high as ``d3`` (``d3`` there at most)."""

    points: list[int]
    theta: Array
    s: float
    d3: float


def _vertical_ends(
    guess: Motion, cp: Array, keep_m: tuple[float, float]
) -> list[_VerticalEnd] | None:
    """The pinned control points that keep the start's rise and the goal's descent vertical
    over ``keep_m`` (lengths of d3 [m]), placed one knot span past where ``guess`` gets there;
    an empty list when there is nothing to keep, None when the spans do not fit.

    Span ``j`` of the clamped uniform basis covers normalised times ``[j, j + 1] / (n - 4)``
    and depends on control points ``j .. j + 4`` only: pinning points ``0 .. m + 3`` keeps spans
    ``0 .. m - 1`` vertical, up to ``s = m / (n - 4)``."""
    n = cp.shape[0]
    spans = n - ORDER + 1
    duration = guess.duration_s
    t = np.linspace(0.0, duration, 2001)
    d3 = guess.evaluate(t)[0][:, 2]
    out: list[_VerticalEnd] = []
    front_last = -1
    if keep_m[0] > 0:
        target = float(cp[0, 2]) - keep_m[0]
        reached = np.nonzero(d3 <= target + 1e-12)[0]
        if reached.size == 0:
            return None
        m = min(math.ceil(t[reached[0]] / duration * spans) + 1, spans)
        front_last = m + ORDER - 2
        out.append(_VerticalEnd(list(range(front_last + 1)), cp[0, :2].copy(), m / spans, target))
    if keep_m[1] > 0:
        target = float(cp[-1, 2]) - keep_m[1]
        reached = np.nonzero(d3 <= target + 1e-12)[0]
        if reached.size == 0:
            return None
        m = min(math.ceil((duration - t[reached[-1]]) / duration * spans) + 1, spans)
        first = n - 1 - (m + ORDER - 2)
        if first <= front_last:
            return None
        out.append(_VerticalEnd(list(range(first, n)), cp[-1, :2].copy(), 1.0 - m / spans, target))
    return out
