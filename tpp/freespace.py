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

**Bridge cells.** A gap narrower than a cell can hold no free cell centre although the true
geometry leaves it open. Non-free cells that could hold a free point (``spare >= -h``) and that
would join two separate arcs of free cells around them (crossing number >= 2: they sit in a neck
between obstacles) are probed at 4 x 4 points inside the cell; if one is free, the cell joins the
grid with its node at the free probe of largest spare. What the grid still cannot honour: a neck
so narrow that no probe of any cell in it is free (well below a millimetre at 1 cm cells); the
planner then goes around it. Segments that leave the grid (shortcuts, start/goal links,
PRM edges) are checked exactly with :class:`FreeChecker`.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
import shapely
from numpy.typing import ArrayLike, NDArray
from scipy import ndimage

from scara import Scara
from scara.kinematics import reachable
from tpp.geometry import ObstacleField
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
    bounds: tuple[NDArray[np.float64], NDArray[np.float64]]  # map rectangle widened by HARD_TOL_M
    disk_centers: NDArray[np.float64]  # circles, then the base (inner reach limit), (C + 1, 2)
    disk_limit2: NDArray[np.float64]  # smallest allowed squared distance to each centre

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
        return cls(
            field=field,
            robot=robot,
            grid=grid,
            margin_m=margin,
            sector_check=not _annulus_decides(robot, grid),
            bounds=(lo, hi),
            disk_centers=np.vstack([field.centers, np.zeros((1, 2))]),
            disk_limit2=np.append((field.radii + margin) ** 2, inner**2),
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
        lo, hi = self.bounds
        ok = np.all((a >= lo) & (a <= hi) & (b >= lo) & (b <= hi), axis=1)
        r_hi = (self.robot.r_max_m + HARD_TOL_M) ** 2  # the reach disk is convex: ends decide
        ok &= (np.einsum("ij,ij->i", a, a) <= r_hi) & (np.einsum("ij,ij->i", b, b) <= r_hi)
        # Circles and the inner reach disk: squared distance from each centre to each segment
        # against the squared limit (no square roots).
        cx, cy = self.disk_centers[:, 0], self.disk_centers[:, 1]
        ax, ay = a[:, 0:1], a[:, 1:2]
        ex, ey = b[:, 0:1] - ax, b[:, 1:2] - ay
        length2 = ex * ex + ey * ey
        t = ((cx - ax) * ex + (cy - ay) * ey) / np.where(length2 > 0, length2, 1.0)
        t = np.minimum(np.maximum(t, 0.0), 1.0)
        dx, dy = cx - (ax + t * ex), cy - (ay + t * ey)
        ok &= np.all(dx * dx + dy * dy >= self.disk_limit2, axis=1)
        if self.field.polygons is not None and ok.any():
            idx = np.nonzero(ok)[0]
            lines = shapely.linestrings(np.stack([a[idx], b[idx]], axis=1))
            ok[idx] = shapely.distance(self.field.polygons, lines) >= self.margin_m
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
        Cells the planner may use: their node point (``node_xy``) is free, exact geometry.
    clearance_m : (rows, cols) ndarray of float
        Distance from each cell centre to the nearest non-free cell centre or the map border [m]
        (the Euclidean distance transform of ``free``; 0 on non-free cells). This is the raster
        distance that shapes the roadmap; exact distances come from ``checker``.
    grid : Grid
    checker : FreeChecker
        Exact point and segment tests.
    spare_m : (rows, cols) ndarray of float
        Room to spare at each free cell's node [m] (module docstring); capped, 0 elsewhere.
    node_xy : (rows, cols, 2) ndarray of float
        The point that stands for each cell [m]: its centre, or a free probe for bridge cells.
    bridges : (rows, cols) ndarray of bool
        The bridge cells (free, but not at the centre).
    sector_tight : (rows, cols) ndarray of bool
        Cells next to a joint-1 limit; graph edges touching them are checked exactly.
    """

    free: NDArray[np.bool_]
    grid: Grid
    checker: FreeChecker
    spare_m: NDArray[np.float64]
    sector_tight: NDArray[np.bool_]
    node_xy: NDArray[np.float64]
    bridges: NDArray[np.bool_]

    @functools.cached_property
    def clearance_m(self) -> NDArray[np.float64]:
        """The raster clearance (see the class docstring), computed on first use [m]."""
        padded = np.pad(self.free, 1, constant_values=False)
        edt = ndimage.distance_transform_edt(padded)[1:-1, 1:-1]
        return np.asarray(edt * self.grid.resolution_m, dtype=float)

    def nodes(self, cells: NDArray[np.intp]) -> NDArray[np.float64]:
        """Node points ``(n, 2)`` [m] of ``[row, col]`` cells ``(n, 2)``."""
        return self.node_xy[cells[:, 0], cells[:, 1]]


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
    spare = np.minimum(np.minimum(dist - margin, r - robot.r_min_m), robot.r_max_m - r)
    node_xy = centers.copy()
    bridges = np.zeros(free.shape, dtype=bool)
    if not checker.sector_check:
        bridges = _bridges(free, spare, centers, checker, node_xy)
        free |= bridges
        spare[bridges] = _spare_at(node_xy[bridges], checker, cap=cap)
    spare = np.where(free, np.minimum(spare, cap), 0.0)
    return FreeSpace(
        free=free,
        grid=grid,
        checker=checker,
        spare_m=np.asarray(spare, dtype=float),
        sector_tight=np.asarray(sector_tight & free),
        node_xy=node_xy,
        bridges=bridges,
    )


def _spare_at(
    points: NDArray[np.float64], checker: FreeChecker, *, cap: float = 1.0
) -> NDArray[np.float64]:
    """Room to spare at points ``(..., 2)`` [m] (obstacle margin and both reach circles).

    Exact below ``cap``; larger values may come back as any value ``>= cap``.
    """
    r = np.hypot(points[..., 0], points[..., 1])
    d = checker.field.distance(points, max_distance=checker.margin_m + cap)
    robot = checker.robot
    return np.asarray(
        np.minimum(np.minimum(d - checker.margin_m, r - robot.r_min_m), robot.r_max_m - r)
    )


#: Probes per cell side for bridge cells.
_PROBES = 4


def _ring(radius: int) -> list[tuple[int, int]]:
    """The square ring of cells at Chebyshev distance ``radius``, in cyclic order."""
    top = [(-radius, c) for c in range(-radius, radius)]
    right = [(r, radius) for r in range(-radius, radius)]
    bottom = [(radius, c) for c in range(radius, -radius, -1)]
    left = [(r, -radius) for r in range(radius, -radius, -1)]
    return top + right + bottom + left


def _crossings(
    mask: NDArray[np.bool_], cells: NDArray[np.intp], radius: int = 1
) -> NDArray[np.intp]:
    """Number of separate runs of ``mask`` on the square ring of ``radius`` around each cell."""
    offsets = np.array(_ring(radius))
    padded = np.pad(mask, radius, constant_values=False)
    ring = padded[
        cells[:, 0:1] + radius + offsets[None, :, 0], cells[:, 1:2] + radius + offsets[None, :, 1]
    ]
    return np.asarray(np.count_nonzero(~ring & np.roll(ring, -1, axis=1), axis=1))


def _bridges(
    free: NDArray[np.bool_],
    spare: NDArray[np.float64],
    centers: NDArray[np.float64],
    checker: FreeChecker,
    node_xy: NDArray[np.float64],
) -> NDArray[np.bool_]:
    """Find bridge cells (module docstring); write their node points into ``node_xy``."""
    res = checker.grid.resolution_m
    bridges = np.zeros(free.shape, dtype=bool)
    offsets = ((np.arange(_PROBES) + 0.5) / _PROBES - 0.5) * res
    # spare is 1-Lipschitz: a probe can be free only if the centre's spare is >= -its offset.
    reach = float(np.hypot(offsets[-1], offsets[-1]))
    cells = np.argwhere(~free & (spare >= -reach))
    # Only cells in a neck can join separate free parts: free cells in two or more runs on one of
    # the rings around them (rings up to 3 cells out catch necks up to about 5 cells long).
    necky = np.zeros(cells.shape[0], dtype=bool)
    for radius in (1, 2, 3):
        necky |= _crossings(free, cells, radius) >= 2
    cells = cells[necky]
    if cells.size == 0:
        return bridges
    ox, oy = np.meshgrid(offsets, offsets)
    probes = (
        centers[cells[:, 0], cells[:, 1]][:, None, :]
        + np.stack([ox.ravel(), oy.ravel()], axis=1)[None, :, :]
    )
    # Probes lie in map cells and no joint-1 limit crosses the map, so spare >= 0 means free.
    score = _spare_at(probes, checker, cap=res)
    best = np.argmax(score, axis=1)
    hit = np.nonzero(score[np.arange(cells.shape[0]), best] >= 0.0)[0]
    probed = np.zeros(free.shape, dtype=bool)
    probed[cells[hit, 0], cells[hit, 1]] = True
    # Keep the probed cells that join separate runs of usable cells: those in necks.
    keep = hit[_crossings(free | probed, cells[hit]) >= 2]
    bridges[cells[keep, 0], cells[keep, 1]] = True
    node_xy[cells[keep, 0], cells[keep, 1]] = probes[keep, best[keep]]
    return bridges
    offsets = (np.arange(_PROBES) + 0.5) / _PROBES - 0.5
    ox, oy = np.meshgrid(offsets * res, offsets * res)
    probes = (
        centers[cells[:, 0], cells[:, 1]][:, None, :]
        + np.stack([ox.ravel(), oy.ravel()], axis=1)[None, :, :]
    )
    score = _spare_at(probes, checker)
    score = np.where(checker.points_free(probes), score, -np.inf)
    best = np.argmax(score, axis=1)
    hit = np.nonzero(np.isfinite(score[np.arange(cells.shape[0]), best]))[0]
    probed = np.zeros(free.shape, dtype=bool)
    probed[cells[hit, 0], cells[hit, 1]] = True
    # Keep the probed cells that join separate runs of usable cells: those in necks.
    keep = hit[_crossings(free | probed, cells[hit]) >= 2]
    bridges[cells[keep, 0], cells[keep, 1]] = True
    node_xy[cells[keep, 0], cells[keep, 1]] = probes[keep, best[keep]]
    return bridges
