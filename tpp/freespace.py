"""Free space of a scenario: a grid that honours the true geometry, and exact checks.

A point is **free** when it lies in the map rectangle, in the arm's reachable workspace and at
Euclidean distance >= ``safety_margin`` from every obstacle's true shape (interface contract).

A grid cell is free when its *centre* is free, tested exactly (no raster of the obstacles is
involved). Each free cell also stores its room to spare, ``spare = min(distance to the obstacles
- margin, |centre| - r_min)``, a 1-Lipschitz function of position; along a segment of length ``L``
between centres with spares ``sa`` and ``sb`` it stays ``>= (sa + sb - L) / 2``, so the segment is
free when ``sa + sb >= L`` (the outer reach disk and the map rectangle are convex, so its ends
decide those). The few graph edges that fail this bound, or touch a cell near a joint-1 limit, are
checked exactly and dropped when they fail. So every roadmap edge is free in the true geometry.

What the grid cannot honour: a gap whose free part holds no cell centre (narrower than about one
cell) is closed on the grid although the true geometry leaves it open; the planner then goes
around. Segments that leave the grid (shortcuts, start/goal links,
PRM edges) are checked exactly with :class:`FreeChecker`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import ndimage

from scara import Scara
from scara.kinematics import reachable
from tpp.geometry import ObstacleField, point_segment_distance
from tpp.grid import Grid
from tpp.scenario import Scenario

__all__ = ["FreeChecker", "FreeSpace", "free_space"]

#: Tolerance of the hard limits (map rectangle, reach) [m], as in the interface contract.
HARD_TOL_M = 1e-6
#: Spacing of the joint-limit samples along a segment when the map crosses a joint-1 limit [m].
SECTOR_SAMPLE_M = 1e-3


@dataclass(frozen=True)
class FreeChecker:
    """Exact free-space tests for points and straight segments of one scenario."""

    field: ObstacleField
    robot: Scara
    grid: Grid
    margin_m: float
    sector_check: bool  # False when the reach annulus alone decides reachability on this map

    @classmethod
    def from_scenario(
        cls, scenario: Scenario, robot: Scara, field: ObstacleField | None = None
    ) -> FreeChecker:
        grid = Grid.from_map(scenario.map)
        return cls(
            field=field or ObstacleField.from_scenario(scenario),
            robot=robot,
            grid=grid,
            margin_m=scenario.safety_margin_m,
            sector_check=not _annulus_decides(robot, grid),
        )

    def points_free(self, points: ArrayLike) -> NDArray[np.bool_]:
        """Whether each point ``(..., 2)`` is free (exact geometry)."""
        p = np.asarray(points, dtype=float)
        ok = self.grid.contains(p, tol=HARD_TOL_M)
        r = np.hypot(p[..., 0], p[..., 1])
        ok &= (r >= self.robot.r_min_m - HARD_TOL_M) & (r <= self.robot.r_max_m + HARD_TOL_M)
        if self.sector_check:
            ok &= reachable(self.robot, p)
        ok &= self.field.distance(p, max_distance=self.margin_m + 1.0) >= self.margin_m
        return np.asarray(ok)

    def segments_free(self, a: ArrayLike, b: ArrayLike) -> NDArray[np.bool_]:
        """Whether each segment ``[a_k, b_k]`` (``(N, 2)`` each) is free along its length."""
        a = np.atleast_2d(np.asarray(a, dtype=float))
        b = np.atleast_2d(np.asarray(b, dtype=float))
        if a.shape[0] == 0:
            return np.zeros(0, dtype=bool)
        ok = self.grid.contains(a, tol=HARD_TOL_M) & self.grid.contains(b, tol=HARD_TOL_M)
        ra, rb = np.hypot(a[:, 0], a[:, 1]), np.hypot(b[:, 0], b[:, 1])
        ok &= np.maximum(ra, rb) <= self.robot.r_max_m + HARD_TOL_M  # the disk is convex
        inner = point_segment_distance(np.zeros(2), a, b)
        ok &= inner >= self.robot.r_min_m - HARD_TOL_M
        if ok.any():
            idx = np.nonzero(ok)[0]
            clear = self.field.segment_distance(a[idx], b[idx]) >= self.margin_m
            ok[idx] = clear
        if self.sector_check and ok.any():
            idx = np.nonzero(ok)[0]
            lengths = np.linalg.norm(b[idx] - a[idx], axis=1)
            counts = np.maximum(2, np.ceil(lengths / SECTOR_SAMPLE_M).astype(int) + 1)
            seg = np.repeat(np.arange(idx.size), counts)
            first = np.repeat(np.cumsum(counts) - counts, counts)
            frac = (np.arange(seg.size) - first) / np.repeat(counts - 1, counts)
            samples = a[idx][seg] + frac[:, None] * (b[idx] - a[idx])[seg]
            bad = ~reachable(self.robot, samples)
            ok[idx[np.unique(seg[bad])]] = False
        return np.asarray(ok)

    def polyline_free(self, points: ArrayLike) -> bool:
        """Whether a polyline ``(N, 2)`` is free along its whole length."""
        p = np.asarray(points, dtype=float)
        if p.shape[0] == 1:
            return bool(self.points_free(p).all())
        return bool(self.segments_free(p[:-1], p[1:]).all())


def _annulus_decides(robot: Scara, grid: Grid) -> bool:
    """True when, on this map, being in the reach annulus implies reachability (one branch).

    With theta2 limited to ``[0, q_max2]`` the elbow-up branch puts theta1 at ``phi - beta`` with
    ``beta`` in ``[0, beta_max]``; if every polar angle ``phi`` of the map rectangle lies in
    ``[q_min1 + beta_max, q_max1]``, that branch reaches every annulus point (and symmetrically
    for the other branch).
    """
    x0, y0 = grid.origin
    x1, y1 = x0 + grid.size[0], y0 + grid.size[1]
    if x0 < 0.0 < x1 and y0 < 0.0 < y1:
        return False  # the base is inside the map: every polar angle occurs
    if x1 <= 0.0 and y0 < 0.0 < y1:
        return False  # straddles the negative x axis: angles wrap
    corners = np.array([[x0, y0], [x1, y0], [x0, y1], [x1, y1]])
    corners = corners[np.any(corners != 0.0, axis=1)]  # a corner at the base has no angle
    phi = np.arctan2(corners[:, 1], corners[:, 0])
    lo, hi = float(phi.min()), float(phi.max())
    l1, l2 = robot.l1_m, robot.l2_m

    def beta(t2: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.asarray(np.arctan2(l2 * np.sin(t2), l1 + l2 * np.cos(t2)))

    q_min1, q_max1 = robot.q_min[0], robot.q_max[0]
    if robot.q_min[1] <= 0.0 <= robot.q_max[1]:
        b_up = float(beta(np.linspace(0.0, robot.q_max[1], 256)).max())
        b_down = float(beta(np.linspace(robot.q_min[1], 0.0, 256)).min())
        up = q_min1 + b_up <= lo and hi <= q_max1
        down = q_min1 <= lo and hi <= q_max1 + b_down
        return bool(up or down)
    return False


@dataclass(frozen=True)
class FreeSpace:
    """Cells the tool point may occupy, conservative against the true obstacle shapes.

    Attributes
    ----------
    free : (rows, cols) ndarray of bool
        Cells whose centre is free (exact geometry).
    clearance_m : (rows, cols) ndarray of float
        Distance from each cell centre to the nearest non-free cell centre or the map border [m]
        (the Euclidean distance transform of ``free``; 0 on non-free cells). This is the raster
        distance that shapes the roadmap; exact distances come from ``checker``.
    grid : Grid
    checker : FreeChecker
        Exact point and segment tests.
    spare_m : (rows, cols) ndarray of float
        Room to spare at each free centre [m] (module docstring); capped, 0 on non-free cells.
    sector_tight : (rows, cols) ndarray of bool
        Cells next to a joint-1 limit; graph edges touching them are checked exactly.
    """

    free: NDArray[np.bool_]
    clearance_m: NDArray[np.float64]
    grid: Grid
    checker: FreeChecker
    spare_m: NDArray[np.float64]
    sector_tight: NDArray[np.bool_]


def free_space(
    scenario: Scenario, robot: Scara | None = None, *, field: ObstacleField | None = None
) -> FreeSpace:
    """Rasterise the scenario's free space conservatively (see the module docstring).

    Parameters
    ----------
    scenario : Scenario
    robot : Scara, optional
        Defaults to ``Scara()``.
    field : ObstacleField, optional
        The scenario's obstacle field, if already built.
    """
    robot = robot or Scara()
    checker = FreeChecker.from_scenario(scenario, robot, field)
    grid = checker.grid
    centers = grid.centers()
    r = np.hypot(centers[..., 0], centers[..., 1])
    tol = HARD_TOL_M
    free = (r >= robot.r_min_m - tol) & (r <= robot.r_max_m + tol)
    sector_tight = np.zeros(free.shape, dtype=bool)
    if checker.sector_check:
        # Joint-1 limits cross the map: cells next to an unreachable one are checked exactly.
        ok = reachable(robot, centers)
        free &= ok
        sector_tight = ~ndimage.binary_erosion(ok, structure=np.ones((3, 3), bool), border_value=1)
    margin = scenario.safety_margin_m
    cap = 2.0 * grid.resolution_m  # spares beyond a cell diagonal never matter for an edge
    dist = checker.field.distance_on_grid(
        centers[0, :, 0], centers[:, 0, 1], max_distance=margin + cap
    )
    free &= dist >= margin
    spare = np.where(free, np.minimum(np.minimum(dist - margin, r - robot.r_min_m), cap), 0.0)
    padded = np.pad(free, 1, constant_values=False)
    clearance = ndimage.distance_transform_edt(padded)[1:-1, 1:-1] * grid.resolution_m
    return FreeSpace(
        free=free,
        clearance_m=np.asarray(clearance, dtype=float),
        grid=grid,
        checker=checker,
        spare_m=np.asarray(spare, dtype=float),
        sector_tight=np.asarray(sector_tight & free),
    )
