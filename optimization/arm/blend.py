"""The planner's joint polyline with its corners blended, timed as one path: the seed of the
sampled refinement (:func:`optimization.arm.refine.refine_sampled`).

The path is a quintic B-spline in a path parameter whose control polygon is the polyline itself:
control points lie on its segments, spaced ``d`` near each interior vertex (``d`` chosen per
vertex) and evenly in between. A B-spline lies in the convex hull of each run of six consecutive
control points: on a segment where they are collinear, and near a vertex in the triangle they
span; that triangle's bounding box, with the quill as deep as its deepest corner, is proven free
(:func:`optimization.arm.boxes.rectangle_free`), halving ``d`` until it is. So the path is free,
and it leaves the start and reaches the goal along the first and last segments (a vertical rise
stays vertical over its first control points). toppra times it as one path (velocity,
acceleration, effort) and the profile is smoothed as for a segment; that motion does not stop
at the vertices, but its jerk and torque are not bounded yet (the refinement does that).

The knots are uniform first. A corner that only a tiny spacing blends (a rise of a few
millimetres beside a traverse of a radian) makes the path's speed ``q'(u)`` vary a
thousandfold and toppra's controllable sets break down there; then the same control points get
knots spaced as the control polygon (the parameter near arc length), timed on a grid with as
many points in every knot span. The path keeps every property above: they hold for any knots.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.interpolate import BSpline

from optimization.arm.boxes import rectangle_free
from optimization.core.limits import JointLimits, efforts
from optimization.core.motion import Motion, PathMotion
from optimization.core.paths import clamped_uniform_knots
from optimization.core.timing import smoothed_law, time_optimal
from scara import Scara
from tpp.cspace.checker import ArmChecker

__all__ = ["blended_seed"]

Array = NDArray[np.float64]
DEGREE = 5
#: Control points that one span depends on (degree + 1).
_RUN = DEGREE + 1
#: Halvings of a corner's spacing before the corner is given up.
_HALVINGS = 8
#: A corner whose spacing would be below this cannot be blended.
_MIN_SPACING = 1e-6


@dataclass(frozen=True)
class _SplineJointPath:
    """A joint-space B-spline ``q(u)`` with the toppra path interface."""

    spline: BSpline

    @property
    def dof(self) -> int:
        return int(np.shape(self.spline.c)[1])

    @property
    def path_interval(self) -> Array:
        return np.array([float(self.spline.t[0]), float(self.spline.t[-1])])

    def __call__(self, u: ArrayLike, order: int = 0) -> Array:
        lo, hi = self.path_interval
        uu = np.clip(np.asarray(u, dtype=float), lo, hi)
        return np.asarray(self.spline(uu, nu=order))


def _corner_spacing(
    checker: ArmChecker, a: Array, v: Array, b: Array, cap: float = math.inf
) -> float | None:
    """The largest control-point spacing at vertex ``v`` (between ``a`` and ``b``), at most
    ``cap``, whose triangle of control points around it is proven free, or None."""
    u_in, u_out = (v - a), (b - v)
    len_in, len_out = float(np.linalg.norm(u_in)), float(np.linalg.norm(u_out))
    d = min(min(len_in, len_out) / (2.0 * _RUN), cap)
    for _ in range(_HALVINGS):
        corners = np.vstack([v - _RUN * d * u_in / len_in, v, v + _RUN * d * u_out / len_out])
        at = checker.at(float(corners[:, 2].max()))
        if rectangle_free(at, corners[:, :2].min(axis=0), corners[:, :2].max(axis=0)):
            return d
        d *= 0.5
    return None


def _control_polygon(
    checker: ArmChecker, q: Array, keep_m: tuple[float, float] = (0.0, 0.0)
) -> list[Array] | None:
    """Control points on the polyline ``q`` (module docstring); None when a corner cannot be
    blended."""
    spacing = [0.0]
    last = q.shape[0] - 2
    for i, (a, v, b) in enumerate(zip(q[:-2], q[1:-1], q[2:], strict=True)):
        # The spline leaves a segment's line only within 4 spacings of its end vertex (the
        # first span that involves a control point past the vertex starts at a combination of
        # the five before it): the kept length of the first and last segments stays on them.
        cap = math.inf
        if i == 0:
            cap = (float(np.linalg.norm(v - a)) - keep_m[0]) / _RUN
        if i == last - 1:
            cap = min(cap, (float(np.linalg.norm(b - v)) - keep_m[1]) / _RUN)
        if cap <= _MIN_SPACING:
            return None
        d = _corner_spacing(checker, a, v, b, cap)
        if d is None:
            return None
        spacing.append(d)
    spacing.append(0.0)
    points: list[Array] = [q[0]]
    for i, (a, b) in enumerate(itertools.pairwise(q)):
        length = float(np.linalg.norm(b - a))
        u = (b - a) / length
        d0, d1 = spacing[i], spacing[i + 1]
        near0 = [k * d0 for k in range(1, _RUN)] if d0 > 0 else []
        near1 = [length - k * d1 for k in range(_RUN - 1, 0, -1)] if d1 > 0 else []
        lo = near0[-1] if near0 else 0.0
        hi = near1[0] if near1 else length
        middle = max(2, math.ceil((hi - lo) / max(length / 8.0, 1e-9)))
        along = [*near0, *np.linspace(lo, hi, middle + 1)[1:-1].tolist(), *near1]
        points += [a + s * u for s in along if 0.0 < s < length]
        points.append(b)
    return points


def blended_seed(
    checker: ArmChecker,
    robot: Scara,
    limits: JointLimits,
    q: Array,
    *,
    num_grid: int = 400,
    keep_m: tuple[float, float] = (0.0, 0.0),
) -> Motion | None:
    """The blended, timed motion along the joint polyline ``q`` ``(N, 3)`` (module docstring),
    or None when a corner cannot be blended or toppra finds no profile. ``keep_m``: the lengths
    at the start of the first segment and at the end of the last that the motion follows
    exactly, unblended (a pick-and-place leg's vertical depart and approach)."""
    polygon = _control_polygon(checker, np.asarray(q, dtype=float), keep_m)
    if polygon is None or len(polygon) < _RUN:
        return None
    cp = np.vstack(polygon)
    n = cp.shape[0]

    def idyn(qq: ArrayLike, qd: ArrayLike, qdd: ArrayLike) -> Array:
        return efforts(robot, limits, np.asarray(qq), np.asarray(qd), np.asarray(qdd))

    # toppra's interpolated discretisation sometimes finds a tight corner uncontrollable on one
    # grid and not on another; the seed only needs one of them. Uniform knots first (the path
    # of every seed so far); a corner blended within a tiny spacing beside long segments makes
    # the path's speed q'(u) vary a thousandfold there and toppra's controllable sets break
    # down numerically (a NaN bound, then "not controllable"), so the same control points with
    # knots spaced as the control polygon (the parameter near arc length) and a grid as dense
    # in every knot span come last.
    uniform = _SplineJointPath(
        BSpline(clamped_uniform_knots(n, _RUN, 0.0, float(n - DEGREE)), cp, DEGREE)
    )
    chord = _SplineJointPath(BSpline(_chord_knots(cp), cp, DEGREE))
    tries: list[tuple[_SplineJointPath, dict[str, Any]]] = [
        (uniform, {"num_grid": g}) for g in (num_grid, 150, 100)
    ]
    tries.append((chord, {"gridpoints": _span_grid(chord.spline.t, num_grid)}))
    for path, grid in tries:
        profile = time_optimal(path, robot, inverse_dynamics_fn=idyn, limits=limits, **grid)
        if profile.ok:
            break
    else:
        return None
    w = min(0.1, 0.25 * profile.duration_s)
    return PathMotion(path, smoothed_law(profile, windows_s=(w, 2.0 * w)))


def _chord_knots(cp: Array) -> Array:
    """Clamped knots for the control points ``cp`` ``(n, dof)`` that follow the control
    polygon's length: each interior knot the mean of ``DEGREE`` consecutive cumulative chord
    lengths (de Boor's averaging), so the parameter runs near arc length."""
    chords = np.linalg.norm(np.diff(cp, axis=0), axis=1)
    t = np.concatenate([[0.0], np.cumsum(np.maximum(chords, 1e-12))])
    n = cp.shape[0]
    inner = [float(t[j : j + DEGREE].mean()) for j in range(1, n - DEGREE)]
    return np.concatenate([np.zeros(_RUN), inner, np.full(_RUN, t[-1])])


def _span_grid(knots: Array, num_grid: int) -> Array:
    """About ``num_grid`` grid points, as many in every nonzero knot span."""
    edges = np.unique(knots)
    per = max(2, math.ceil(num_grid / (edges.size - 1)))
    inside = [np.linspace(a, b, per + 1)[:-1] for a, b in itertools.pairwise(edges)]
    return np.concatenate([*inside, edges[-1:]])
