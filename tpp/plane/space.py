"""Free space of a scenario: a grid that honours the true geometry.

"Free" is :mod:`tpp.plane.free`: a point in the map rectangle and the arm's reachable workspace
(hard limits, tolerance 1e-6 m) at Euclidean distance >= ``safety_margin`` from every obstacle's
true shape (``docs/formats.md``).

A grid cell is free when its *centre* is free, tested exactly (no raster of the obstacles is
involved). Each free cell also stores its room to spare, ``spare = min(distance to the obstacles
- margin, |centre| - r_min)``, a 1-Lipschitz function of position; along a segment of length ``L``
between centres with spares ``sa`` and ``sb`` it stays ``>= (sa + sb - L) / 2``, so the segment is
free when ``sa + sb >= L`` (the outer reach disk and the map rectangle are convex, so its ends
decide those). The few graph edges that fail this bound, or touch a cell near a joint-1 limit, are
checked exactly and dropped when they fail. So every roadmap edge is free in the true geometry.

A gap narrower than a cell can hold no free cell centre although the true geometry leaves it
open; :mod:`tpp.plane.bridges` finds the cells across such necks and moves their nodes onto the
neck's ridge (not on maps that a joint-1 limit crosses: the grid alone decides there). Segments that
leave the grid (shortcuts, start/goal links, PRM edges) are checked exactly with
:class:`~tpp.plane.free.FreeChecker`.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import ndimage

from scara import Scara
from tpp.core.space import FreeSpace
from tpp.plane.bridges import bridge_cells, spare_at
from tpp.plane.free import FreeChecker
from tpp.plane.geometry import ObstacleField
from tpp.problem.scenario import Scenario

__all__ = ["free_space"]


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
    free = checker.in_reach(centers, radii=r)  # centres lie in the map; obstacles on the grid
    sector_tight = np.zeros(free.shape, dtype=bool)
    if checker.sector_check:
        # Joint-1 limits cross the map: cells next to an unreachable one are checked exactly.
        eight = np.ones((3, 3), dtype=bool)
        sector_tight = ~ndimage.binary_erosion(free, structure=eight, border_value=1)
    margin = scenario.safety_margin_m
    cap = math.sqrt(2.0) * grid.cell  # spares beyond a cell diagonal never matter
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
    moved = (node_xy[..., 0] != centers[..., 0]) | (node_xy[..., 1] != centers[..., 1])
    if bridges.any():
        spare[moved] = spare_at(node_xy[moved], checker, cap=cap)
    spare = np.where(free, np.minimum(spare, cap), 0.0)
    return FreeSpace(
        free=free,
        grid=grid,
        checker=checker,
        spare=np.asarray(spare, dtype=float),
        sector_tight=np.asarray(sector_tight & free),
        node_xy=node_xy,
        bridges=bridges,
        moved=moved,
    )
