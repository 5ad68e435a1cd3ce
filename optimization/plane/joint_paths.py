"""Geometric joint paths for toppra: a smooth route through the corridor, and the exact polyline.

- :func:`corridor_route`: the polyline start -> disk centres -> goal (inside the corridor by
  construction, see :mod:`optimization.plane.corridor`) mapped to joint space by branch-consistent
  IK and fitted by a least-squares quintic B-spline (an interpolating spline through raw IK samples
  had a huge third derivative). The coarsest knot spacing (16 cm, halved as needed) whose fit
  stays in the corridor is kept: a smoother route has a smaller third derivative, which sets the
  jerk of the timed guess (one scenario's guess went from 8.2 s to 6.6 s between 2 cm and 8 cm
  knots). "In the corridor" allows 0.9 of its epsilon outside (a start or goal closer than
  epsilon to the margin lies just outside every disk) and requires the route to pass through the
  overlap of every two consecutive disks, where the refinement's corridor samples go.
- :func:`polyline_segments`: the planner's polyline itself, one :class:`LinePath` per straight
  segment (collinear segments merged); followed from rest to rest on each segment it is exactly
  the planned, collision-free path.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from optimization.core.paths import LinePath, SplinePath
from optimization.plane.corridor import DiskCorridor
from scara import Scara, UnreachableError, fk, ik_path
from tpp.tolerances import HARD_TOL_M

__all__ = ["CorridorRoute", "corridor_route", "polyline_segments"]

Array = NDArray[np.float64]

#: Spacing of the IK samples the spline is fitted to [m].
_SAMPLE_SPACING_M = 1e-3


@dataclass(frozen=True)
class CorridorRoute:
    """A joint path through the corridor, or why there is none.

    Attributes
    ----------
    path : SplinePath or None
        ``q(u)``, ``u`` the arc length of the centre polyline [m].
    disk_arc_m : (K,) ndarray
        Arc length on the centre polyline at which it passes each disk centre [m].
    elbow : int
        The elbow branch (sign of theta2) of the whole route.
    min_depth_m : float
        Smallest depth of the fitted tool path inside the corridor (sampled every 0.5 mm) [m].
    message : str
        Why ``path`` is None; empty otherwise.
    """

    path: SplinePath | None
    disk_arc_m: Array
    elbow: int
    min_depth_m: float
    message: str = ""


def corridor_route(
    corridor: DiskCorridor,
    start: ArrayLike,
    goal: ArrayLike,
    robot: Scara,
    *,
    knot_spacing_m: float = 0.16,
    refinements: int = 5,
    elbow: int | None = None,
) -> CorridorRoute:
    """Fit a smooth joint path to the corridor's centre polyline.

    Parameters
    ----------
    corridor : DiskCorridor
    start, goal : (2,) array_like
        Tool positions [m].
    robot : Scara
    knot_spacing_m : float, keyword-only
        Initial (coarsest) arc length between knots [m]; halved up to ``refinements`` times
        (down to 5 mm by default) until the
        fitted tool path stays inside the corridor.
    elbow : {1, -1} or None, keyword-only
        The branch (sign of theta2); None: the one of :func:`scara.ik_path`'s choice (the
        smaller joint travel).
    """
    pts = np.vstack([np.asarray(start, float), corridor.centers, np.asarray(goal, float)])
    steps = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    arc = np.concatenate([[0.0], np.cumsum(steps)])
    disk_arc = arc[1:-1].copy()
    keep = np.concatenate([[True], steps > 1e-12])
    vertices, varc = pts[keep], arc[keep]
    length = float(varc[-1])
    if not length > 0:
        return CorridorRoute(None, disk_arc, 1, -math.inf, "start and goal coincide")
    u = np.linspace(0.0, length, max(math.ceil(length / _SAMPLE_SPACING_M), 8) + 1)
    samples = np.stack([np.interp(u, varc, vertices[:, i]) for i in range(2)], axis=1)
    try:
        q = ik_path(robot, samples, elbow=elbow, reach_tol_m=HARD_TOL_M)
    except UnreachableError as exc:
        return CorridorRoute(None, disk_arc, 1, -math.inf, f"route not reachable: {exc}")
    elbow = 1 if float(np.median(q[:, 1])) >= 0 else -1
    check_u = np.linspace(0.0, length, max(math.ceil(length / 5e-4), 8) + 1)
    spacing = knot_spacing_m
    best: tuple[SplinePath, float] | None = None
    for _ in range(refinements + 1):
        n = max(math.ceil(length / spacing), 1) + 5
        path = SplinePath.fit(u, q, num_control_points=n)
        qs = path(check_u)
        tool = fk(robot, qs)
        depth = float(corridor.depth(tool).min())
        inside = bool(
            np.all(qs >= robot.q_lower())
            and np.all(qs <= robot.q_upper())
            and depth >= -0.9 * corridor.epsilon_m
            and _passes_every_overlap(corridor, tool)
        )
        if inside:
            return CorridorRoute(path, disk_arc, elbow, depth)
        if best is None or depth > best[1]:
            best = (path, depth)
        spacing *= 0.5
    depth = best[1] if best is not None else -math.inf
    return CorridorRoute(
        None, disk_arc, elbow, depth, f"the fitted route leaves the corridor by {-depth:.3g} m"
    )


def _passes_every_overlap(corridor: DiskCorridor, tool: Array) -> bool:
    """Whether the sampled tool path enters the overlap of every two consecutive disks."""
    depth = corridor.radii[None, :] - np.hypot(
        tool[:, None, 0] - corridor.centers[None, :, 0],
        tool[:, None, 1] - corridor.centers[None, :, 1],
    )
    both = np.minimum(depth[:, :-1], depth[:, 1:])
    return bool(np.all(both.max(axis=0) >= 0.0)) if both.size else True


def polyline_segments(
    path_points: ArrayLike,
    robot: Scara,
    *,
    collinear_tol_m: float = 1e-9,
    elbow: int | None = None,
) -> tuple[LinePath, ...]:
    """Return the planner's polyline as straight tool segments on one elbow branch.

    Consecutive segments whose middle vertex is within ``collinear_tol_m`` of the straight line
    through its neighbours are merged (nothing to stop for there).

    Raises
    ------
    UnreachableError
        If no single elbow branch reaches the whole (densely sampled) polyline.
    """
    p = np.asarray(path_points, dtype=float)
    keep = np.concatenate([[True], np.linalg.norm(np.diff(p, axis=0), axis=1) > 1e-12])
    p = p[keep]
    vertices = [p[0]]
    for i in range(1, p.shape[0] - 1):
        a, b, c = vertices[-1], p[i], p[i + 1]
        ac = c - a
        along = float(np.dot(b - a, ac)) / float(np.dot(ac, ac))
        off = abs(float(ac[0] * (b - a)[1] - ac[1] * (b - a)[0])) / float(np.linalg.norm(ac))
        if not (off <= collinear_tol_m and 0.0 < along < 1.0):
            vertices.append(b)
    vertices.append(p[-1])
    verts = np.asarray(vertices)
    # One branch for the whole polyline, checked on dense samples of every segment.
    dense = [verts[0][None, :]]
    for a, b in itertools.pairwise(verts):
        n = max(math.ceil(float(np.linalg.norm(b - a)) / 2e-3), 1)
        lam = np.arange(1, n + 1) / n
        dense.append(a + lam[:, None] * (b - a))
    q = ik_path(robot, np.vstack(dense), elbow=elbow, reach_tol_m=HARD_TOL_M)
    branch = 1 if float(np.median(q[:, 1])) >= 0 else -1
    return tuple(
        LinePath(
            robot=robot, a=(float(a[0]), float(a[1])), b=(float(b[0]), float(b[1])), elbow=branch
        )
        for a, b in itertools.pairwise(verts)
    )
