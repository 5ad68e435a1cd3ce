"""Free space of a scenario: a grid that honours the true geometry.

"Free" is :mod:`tpp.free`: a point in the map rectangle and the arm's reachable workspace (hard
limits, tolerance 1e-6 m) at Euclidean distance >= ``safety_margin`` from every obstacle's true
shape (``docs/formats.md``).

A grid cell is free when its *centre* is free, tested exactly (no raster of the obstacles is
involved). Each free cell also stores its room to spare, ``spare = min(distance to the obstacles
- margin, |centre| - r_min)``, a 1-Lipschitz function of position; along a segment of length ``L``
between centres with spares ``sa`` and ``sb`` it stays ``>= (sa + sb - L) / 2``, so the segment is
free when ``sa + sb >= L`` (the outer reach disk and the map rectangle are convex, so its ends
decide those). The few graph edges that fail this bound, or touch a cell near a joint-1 limit, are
checked exactly and dropped when they fail. So every roadmap edge is free in the true geometry.

A gap narrower than a cell can hold no free cell centre although the true geometry leaves it
open; :mod:`tpp.bridges` finds the cells across such necks and moves their nodes onto the neck's
ridge (not on maps that a joint-1 limit crosses: the grid alone decides there). Segments that
leave the grid (shortcuts, start/goal links, PRM edges) are checked exactly with
:class:`~tpp.free.FreeChecker`.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy import ndimage

from scara import Scara
from tpp.bridges import bridge_cells, spare_at
from tpp.free import FreeChecker, PathChecker
from tpp.geometry import ObstacleField
from tpp.grid import Grid
from tpp.scenario import Scenario

__all__ = ["FreeChecker", "FreeSpace", "free_space"]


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
    checker : PathChecker
        Exact point and segment tests: the tool point's :class:`~tpp.free.FreeChecker`, or in
        configuration space the arm's :class:`~tpp.arm.ArmChecker`.
    spare_m : (rows, cols) ndarray of float
        Room to spare at each free cell's node [m] (module docstring); capped, 0 elsewhere.
    node_xy : (rows, cols, 2) ndarray of float
        The point that stands for each cell [m]: its centre, or for bridge cells and the free
        cells at their necks' mouths a point on the neck's ridge.
    bridges : (rows, cols) ndarray of bool
        The bridge cells (free, but not at the centre).
    moved : (rows, cols) ndarray of bool
        The cells whose node is not their centre.
    sector_tight : (rows, cols) ndarray of bool
        Cells next to a joint-1 limit; graph edges touching them are checked exactly.
    """

    free: NDArray[np.bool_]
    grid: Grid
    checker: PathChecker
    spare_m: NDArray[np.float64]
    sector_tight: NDArray[np.bool_]
    node_xy: NDArray[np.float64]
    bridges: NDArray[np.bool_]
    moved: NDArray[np.bool_]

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
    free = checker.in_reach(centers)  # centres lie in the map; obstacles follow on the grid
    sector_tight = np.zeros(free.shape, dtype=bool)
    if checker.sector_check:
        # Joint-1 limits cross the map: cells next to an unreachable one are checked exactly.
        eight = np.ones((3, 3), dtype=bool)
        sector_tight = ~ndimage.binary_erosion(free, structure=eight, border_value=1)
    margin = scenario.safety_margin_m
    cap = math.sqrt(2.0) * grid.resolution_m  # spares beyond a cell diagonal never matter
    dist, dist2 = checker.field.two_nearest_on_grid(
        centers[0, :, 0], centers[:, 0, 1], max_distance=margin + cap
    )
    free &= dist >= margin
    spare = np.minimum(np.minimum(dist - margin, r - robot.r_min_m), robot.r_max_m - r)
    node_xy = centers.copy()
    bridges = np.zeros(free.shape, dtype=bool)
    if not checker.sector_check:
        rooms = (dist - margin, dist2 - margin)
        bridges = bridge_cells(free, spare, rooms, centers, checker, node_xy)
        free |= bridges
    moved = np.any(node_xy != centers, axis=-1)
    if bridges.any():
        spare[moved] = spare_at(node_xy[moved], checker, cap=cap)
    spare = np.where(free, np.minimum(spare, cap), 0.0)
    return FreeSpace(
        free=free,
        grid=grid,
        checker=checker,
        spare_m=np.asarray(spare, dtype=float),
        sector_tight=np.asarray(sector_tight & free),
        node_xy=node_xy,
        bridges=bridges,
        moved=moved,
    )
