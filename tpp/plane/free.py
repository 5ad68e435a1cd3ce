"""What "free" means for the tool point: one predicate for points and straight segments.

A point is **free** when it lies in the map rectangle, in the arm's reachable workspace and at
Euclidean distance >= ``safety_margin`` from every obstacle's true shape (``docs/formats.md``).
The map rectangle and the workspace are hard limits with one tolerance, :data:`HARD_TOL_M`
(1e-6 m, no margin): a point within that distance of them counts as inside.

The workspace ``W`` is the image of the joint box ``[q_min1, q_max1] x [q_min2, q_max2]`` under the
forward kinematics (either elbow branch). It lies in the reach annulus ``r_min <= |p| <= r_max``,
and its boundary is made of circular arcs, the images of the box's edges and of ``theta2 = 0``;
so a point outside ``W`` is within ``HARD_TOL_M`` of it exactly when it is that close to one of
those arcs. Where no joint-1 limit crosses the map (:func:`annulus_decides`) every annulus point
of the map is in ``W`` and the annulus alone is tested.

:class:`FreeChecker` holds the tests for one scenario; :meth:`FreeChecker.why_not_free` explains a
point's verdict from the same tests, and :func:`why_not_free` is its convenience form.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
import shapely
from numpy.typing import ArrayLike, NDArray

from scara import Scara
from scara.kinematics import reachable
from tpp.core.grid import Grid
from tpp.plane.geometry import ObstacleField
from tpp.problem.scenario import Circle, Scenario
from tpp.tolerances import HARD_TOL_M

__all__ = [
    "SECTOR_SAMPLE_M",
    "FreeChecker",
    "annulus_decides",
    "why_not_free",
]

#: Spacing of the joint-limit samples along a segment when the map crosses a joint-1 limit [m].
SECTOR_SAMPLE_M = 1e-3
#: How messages name the map image as an obstacle.
_IMAGE_NAME = "a dark pixel of map_image"


@dataclass(frozen=True)
class FreeChecker:
    """Exact free-space tests for points and straight segments of one scenario."""

    field: ObstacleField
    robot: Scara
    grid: Grid
    margin_m: float
    sector_check: bool  # False when the reach annulus alone decides reachability on this map
    bounds: tuple[NDArray[np.float64], NDArray[np.float64]]  # map rectangle widened by HARD_TOL_M
    # Shapes a segment must keep away from: the polygons, the circles' centres and the base (the
    # inner reach limit), each with its clearance, (S,), and its box grown by it as four columns
    # x0, y0, x1, y1, (4, S, 1).
    keep_out: NDArray[np.object_]
    keep_out_clearance: NDArray[np.float64]
    keep_out_box: NDArray[np.float64]
    # The obstacles in the order of the rows of ``field.shape_distances``, as messages name them.
    obstacle_names: tuple[str, ...]

    @classmethod
    def from_scenario(
        cls, scenario: Scenario, robot: Scara, field: ObstacleField | None = None
    ) -> FreeChecker:
        grid = Grid.from_map(scenario.map)
        field = field or ObstacleField.from_scenario(scenario)
        margin = scenario.safety_margin_m
        lo = np.asarray(grid.origin) - HARD_TOL_M
        hi = np.asarray(grid.origin) + np.asarray(grid.size) + HARD_TOL_M
        inner = max(robot.r_min_m - HARD_TOL_M, 0.0)
        centres = shapely.points(np.vstack([field.centers, np.zeros((1, 2))]))
        keep_out = np.concatenate([field.parts, np.asarray(centres, dtype=object).reshape(-1)])
        clearance = np.concatenate(
            [np.full(field.parts.size, margin), field.radii + margin, [inner]]
        )
        box = np.asarray(shapely.bounds(keep_out)).reshape(-1, 4)
        box = box + np.outer(clearance, [-1.0, -1.0, 1.0, 1.0])
        box = np.ascontiguousarray(box.T[:, :, None])
        # ObstacleField lists the circles first, then the rectangles and polygons.
        order = sorted(
            range(len(scenario.obstacles)),
            key=lambda i: not isinstance(scenario.obstacles[i], Circle),
        )
        return cls(
            field=field,
            robot=robot,
            grid=grid,
            margin_m=margin,
            sector_check=not annulus_decides(robot, grid),
            bounds=(lo, hi),
            keep_out=keep_out,
            keep_out_clearance=clearance,
            keep_out_box=box,
            obstacle_names=tuple(_named(scenario, i) for i in order),
        )

    # The three tests that make up "free" ------------------------------------------------------
    def in_map(self, points: ArrayLike) -> NDArray[np.bool_]:
        """Whether each point ``(..., 2)`` lies in the map rectangle (to ``HARD_TOL_M``)."""
        p = np.asarray(points, dtype=float)
        lo, hi = self.bounds
        return np.all((p >= lo) & (p <= hi), axis=-1)

    def in_reach(self, points: ArrayLike, *, radii: ArrayLike | None = None) -> NDArray[np.bool_]:
        """Whether each point ``(..., 2)`` lies in the reachable workspace (to ``HARD_TOL_M``);
        ``radii``: the points' distances from the base, when the caller has them."""
        p = np.asarray(points, dtype=float)
        r = np.hypot(p[..., 0], p[..., 1]) if radii is None else np.asarray(radii)
        ok = (r >= self.robot.r_min_m - HARD_TOL_M) & (r <= self.robot.r_max_m + HARD_TOL_M)
        if self.sector_check:
            ok &= _near_workspace(self.robot, p)
        return np.asarray(ok)

    def clear(self, points: ArrayLike) -> NDArray[np.bool_]:
        """Whether each point ``(..., 2)`` is at least the safety margin from every obstacle."""
        d = self.field.distance(np.asarray(points, dtype=float), max_distance=self.margin_m + 1.0)
        return np.asarray(d >= self.margin_m)

    # Points, segments, polylines ---------------------------------------------------------------
    def points_free(self, points: ArrayLike) -> NDArray[np.bool_]:
        """Whether each point ``(..., 2)`` is free (exact geometry)."""
        p = np.asarray(points, dtype=float)
        return np.asarray(self.in_map(p) & self.in_reach(p) & self.clear(p))

    def why_not_free(self, point: ArrayLike) -> str | None:
        """Return why ``point`` ``(x, y)`` [m] is not free, or None when :meth:`points_free` holds.

        The tests of :meth:`points_free` in turn: the map rectangle, the workspace, the obstacles;
        the message names the first that fails and, for the obstacles, the nearest one.

        Returns
        -------
        str or None
            E.g. ``"(0.05, 0.05) is unreachable by the arm (radius 0.0707107 m < 0.201192 m)"``.
        """
        p = np.asarray(point, dtype=float).reshape(2)
        x, y = float(p[0]), float(p[1])
        here = f"({x:.6g}, {y:.6g})"
        if not self.in_map(p):
            (x0, y0), (w, h) = self.grid.origin, self.grid.size
            return f"{here} is outside the map [{x0:.6g}, {x0 + w:.6g}] x [{y0:.6g}, {y0 + h:.6g}]"
        if not self.in_reach(p):
            r, arm = float(np.hypot(x, y)), self.robot
            if r < arm.r_min_m - HARD_TOL_M:
                why = f"radius {r:.6g} m < {arm.r_min_m:.6g} m"
            elif r > arm.r_max_m + HARD_TOL_M:
                why = f"radius {r:.6g} m > {arm.r_max_m:.6g} m"
            else:
                why = "it needs joint angles beyond the limits on both elbow branches"
            return f"{here} is unreachable by the arm ({why})"
        if self.clear(p):
            return None
        # Name the nearest culprit: each obstacle alone, then the image as one.
        flat = p.reshape(1, 2)
        parts = [
            (float(d), name)
            for d, name in zip(
                self.field.shape_distances(flat)[:, 0], self.obstacle_names, strict=True
            )
        ]
        if self.field.image_polygons is not None:
            image = shapely.distance(self.field.image_polygons, shapely.points(flat))
            parts.append((float(np.asarray(image)[0]), _IMAGE_NAME))
        dist, name = min(parts)
        margin = self.margin_m
        if dist == 0.0:
            return f"{here} is inside {name}"
        d_text = f"{dist:.6g}"
        if d_text == f"{margin:.6g}":
            d_text = repr(dist)
        return (
            f"{here} is inside the safety margin of {name} (distance {d_text} m < {margin:.6g} m)"
        )

    def segments_free(self, a: ArrayLike, b: ArrayLike) -> NDArray[np.bool_]:
        """Whether each segment ``[a_k, b_k]`` (``(N, 2)`` each) is free along its length.

        The map rectangle and the outer reach disk are convex: the ends decide them. Obstacles
        and the inner reach disk are exact distances. Where a joint-1 limit crosses the map, points
        every :data:`SECTOR_SAMPLE_M` along the segment (both ends included) must be in reach.
        """
        a = np.atleast_2d(np.asarray(a, dtype=float))
        b = np.atleast_2d(np.asarray(b, dtype=float))
        if a.shape[0] == 0:
            return np.zeros(0, dtype=bool)
        lo, hi = self.bounds
        ax, ay, bx, by = a[:, 0], a[:, 1], b[:, 0], b[:, 1]
        x0, x1 = np.minimum(ax, bx), np.maximum(ax, bx)
        y0, y1 = np.minimum(ay, by), np.maximum(ay, by)
        r_hi = (self.robot.r_max_m + HARD_TOL_M) ** 2
        ok = (x0 >= lo[0]) & (x1 <= hi[0]) & (y0 >= lo[1]) & (y1 <= hi[1])
        ok &= (ax * ax + ay * ay <= r_hi) & (bx * bx + by * by <= r_hi)
        # Obstacles and the inner reach disk: exact distances (GEOS), measured only for the
        # (shape, segment) pairs whose boxes meet.
        box = self.keep_out_box
        near = (x0 <= box[2]) & (x1 >= box[0]) & (y0 <= box[3]) & (y1 >= box[1]) & ok
        j, seg = np.nonzero(near)
        if seg.size:
            lines = shapely.linestrings(np.stack([a[seg], b[seg]], axis=1))
            bad = shapely.distance(self.keep_out[j], lines) < self.keep_out_clearance[j]
            ok[seg[bad]] = False
        if self.sector_check and ok.any():
            idx = np.nonzero(ok)[0]
            lengths = np.linalg.norm(b[idx] - a[idx], axis=1)
            counts = np.maximum(2, np.ceil(lengths / SECTOR_SAMPLE_M).astype(int) + 1)
            seg = np.repeat(np.arange(idx.size), counts)
            first = np.repeat(np.cumsum(counts) - counts, counts)
            frac = (np.arange(seg.size) - first) / np.repeat(counts - 1, counts)
            samples = a[idx][seg] + frac[:, None] * (b[idx] - a[idx])[seg]
            bad = ~self.in_reach(samples)
            ok[idx[np.unique(seg[bad])]] = False
        return np.asarray(ok)

    def polyline_free(self, points: ArrayLike) -> bool:
        """Whether a polyline ``(N, 2)`` is free along its whole length."""
        p = np.asarray(points, dtype=float)
        if p.shape[0] == 1:
            return bool(self.points_free(p).all())
        return bool(self.segments_free(p[:-1], p[1:]).all())


def why_not_free(
    scenario: Scenario, point: tuple[float, float], *, robot: Scara | None = None
) -> str | None:
    """Return why ``point`` is not free in ``scenario``, or None when it is free.

    Convenience form of :meth:`FreeChecker.why_not_free` (see the module docstring for "free").

    Parameters
    ----------
    scenario : Scenario
    point : (x, y) [m]
    robot : Scara, keyword-only
        Default ``Scara()``.

    Returns
    -------
    str or None
        E.g. ``"(0.3, 0.37) is inside obstacles[2]"``.
    """
    arm = robot if robot is not None else Scara()
    return FreeChecker.from_scenario(scenario, arm).why_not_free(point)


def _named(scenario: Scenario, index: int) -> str:
    """``obstacles[i]``, with the obstacle's ``id`` after it when it has one."""
    ident = scenario.obstacles[index].id
    return f"obstacles[{index}]" + (f" ({ident})" if ident is not None else "")


# The workspace --------------------------------------------------------------------------------
def _near_workspace(robot: Scara, points: NDArray[np.float64]) -> NDArray[np.bool_]:
    """Whether each point ``(..., 2)`` is within ``HARD_TOL_M`` of the workspace ``W``."""
    flat = points.reshape(-1, 2)
    ok = np.array(reachable(robot, flat), dtype=bool)
    out = np.nonzero(~ok)[0]
    if out.size:
        ok[out] = _arc_distance(_workspace_arcs(robot), flat[out]) <= HARD_TOL_M
    return ok.reshape(points.shape[:-1])


@functools.lru_cache(maxsize=16)
def _workspace_arcs(robot: Scara) -> NDArray[np.float64]:
    """The arcs that hold the boundary of ``W``, ``(A, 5)``: centre x, y, radius, start, span.

    Each is the image of a line of the joint box: ``theta2`` fixed at a limit or at 0 (a circle
    about the base, swept by theta1), or ``theta1`` fixed at a limit (a circle of radius ``l2``
    about the elbow, swept by theta2). Angles [rad], counter-clockwise from ``start``.
    """
    l1, l2 = robot.l1_m, robot.l2_m
    (q_min1, q_min2), (q_max1, q_max2) = robot.q_min, robot.q_max
    rows = []
    for t2 in sorted({q_min2, q_max2, *([0.0] if q_min2 <= 0.0 <= q_max2 else [])}):
        vx, vy = l1 + l2 * math.cos(t2), l2 * math.sin(t2)
        rows.append((0.0, 0.0, math.hypot(vx, vy), q_min1 + math.atan2(vy, vx), q_max1 - q_min1))
    for t1 in (q_min1, q_max1):
        rows.append((l1 * math.cos(t1), l1 * math.sin(t1), l2, t1 + q_min2, q_max2 - q_min2))
    return np.array(rows, dtype=float)


def _arc_distance(arcs: NDArray[np.float64], points: NDArray[np.float64]) -> NDArray[np.float64]:
    """Distance from points ``(N, 2)`` to the nearest of ``arcs`` ``(A, 5)``, ``(N,)`` [m]."""
    cx, cy, radius, start, span = (arcs[:, k : k + 1] for k in range(5))  # (A, 1) each
    x, y = points[:, 0], points[:, 1]
    dx, dy = x - cx, y - cy
    along = np.mod(np.arctan2(dy, dx) - start, 2.0 * np.pi) <= span
    ends = [
        np.hypot(x - (cx + radius * np.cos(t)), y - (cy + radius * np.sin(t)))
        for t in (start, start + span)
    ]
    d = np.where(along, np.abs(np.hypot(dx, dy) - radius), np.minimum(*ends))
    return np.asarray(d.min(axis=0))


def _beta_range(robot: Scara, lo: float, hi: float) -> tuple[float, float]:
    """Smallest and largest ``beta = atan2(l2 sin t2, l1 + l2 cos t2)`` over ``t2`` in [lo, hi].

    ``beta`` is theta1's offset from the tool's polar angle; its derivative has the sign of
    ``l2 + l1 cos t2``, so its extremes lie at the ends or at ``cos t2 = -l2 / l1``.
    """
    l1, l2 = robot.l1_m, robot.l2_m
    t2 = [lo, hi]
    if l2 < l1:
        turn = math.acos(-l2 / l1)
        t2 += [t for t in (turn, -turn) if lo <= t <= hi]
    beta = [math.atan2(l2 * math.sin(t), l1 + l2 * math.cos(t)) for t in t2]
    return min(beta), max(beta)


@functools.lru_cache(maxsize=64)
def annulus_decides(robot: Scara, grid: Grid) -> bool:
    """True when, on this map, being in the reach annulus implies being in the workspace.

    With theta2 in ``[0, q_max2]`` the elbow-up branch puts theta1 at ``phi - beta`` with ``beta``
    in ``[0, beta_max]``; if that branch spans the whole annulus (``q_max2 >= -q_min2``) and every
    polar angle ``phi`` of the map rectangle widened by ``HARD_TOL_M`` lies in
    ``[q_min1 + beta_max, q_max1]``, it reaches every annulus point of the map (and symmetrically
    for the other branch). Then the workspace test is the annulus test, to the same tolerance.
    """
    x0, y0 = grid.origin
    x1, y1 = x0 + grid.size[0], y0 + grid.size[1]
    if x0 < 0.0 < x1 and y0 < 0.0 < y1:
        return False  # the base is inside the map: every polar angle occurs
    if x1 <= 0.0 and y0 < 0.0 < y1:
        return False  # straddles the negative x axis: angles wrap
    (q_min1, q_min2), (q_max1, q_max2) = robot.q_min, robot.q_max
    if not q_min2 <= 0.0 <= q_max2:
        return False
    corners = np.array([[x0, y0], [x1, y0], [x0, y1], [x1, y1]])
    corners = corners[np.any(corners != 0.0, axis=1)]  # a corner at the base has no angle
    phi = np.arctan2(corners[:, 1], corners[:, 0])
    # A point of the widened map within HARD_TOL_M of the annulus is at most sqrt(2) HARD_TOL_M
    # from the map, at radius >= r_min - HARD_TOL_M: its polar angle differs by at most ``pad``.
    inner = robot.r_min_m - HARD_TOL_M
    ratio = math.sqrt(2.0) * HARD_TOL_M / inner if inner > 0.0 else math.inf
    pad = math.asin(ratio) if ratio < 1.0 else math.pi
    lo, hi = float(phi.min()) - pad, float(phi.max()) + pad
    b_up = _beta_range(robot, 0.0, q_max2)[1]
    b_down = _beta_range(robot, q_min2, 0.0)[0]
    up = q_max2 >= -q_min2 and q_min1 + b_up <= lo and hi <= q_max1
    down = -q_min2 >= q_max2 and q_min1 <= lo and hi <= q_max1 + b_down
    return bool(up or down)
