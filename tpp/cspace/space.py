"""The configuration-space map of one layer: the grid over ``(theta1, theta2)`` at one quill
position, a :class:`~tpp.core.space.FreeSpace` like the plane's.

The grid fills the joint box (cells of ``resolution_rad``, default 2 degrees, :func:`grid_angles`).
A cell is free when the arm at its centre is free (:mod:`tpp.cspace.checker`: every body, the
joint limits, the tool tip over the map), and its room to spare is how far in joint space the
arm can move from it and stay free (the bodies' speed bounds,
:meth:`tpp.cspace.checker.ArmChecker.room_rad`); necks narrower than a cell get bridge cells
(:mod:`tpp.cspace.bridges`). Distances on this grid are in radians.

Most cells of the joint box put the tool tip far outside the map. The room in joint space is
1-Lipschitz (a joint-space step of ``d`` changes every column of
:meth:`~tpp.cspace.checker.ArmChecker.rooms` by at most its speed bound times ``d``), so a cell
whose tip (or elbow) column alone puts its room below ``-(res / sqrt(2) + sqrt(2) res)`` is not
free, not a bridge candidate (those have a room of at least ``-res / sqrt(2)``) and not a
neighbour of one (a neighbour is at most ``sqrt(2) res`` away): nothing reads its bodies'
distances, and they are not computed. The map is the same as with every distance computed.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from scara import Scara
from tpp.core.grid import Grid
from tpp.core.space import FreeSpace
from tpp.cspace.bridges import arm_bridges
from tpp.cspace.checker import ArmChecker
from tpp.problem.scenario3d import Scenario3D

__all__ = ["DEFAULT_RESOLUTION_RAD", "arm_space", "grid_angles"]

#: Default cell of the configuration-space grid [rad] (2 degrees).
DEFAULT_RESOLUTION_RAD = math.radians(2.0)
#: Beyond the distance from free that makes a cell irrelevant to the bridges [rad].
_FAR_TOL_RAD = 1e-9


def grid_angles(
    robot: Scara, resolution_rad: float
) -> tuple[tuple[int, int], tuple[float, float], float]:
    """The configuration-space grid over the joint box: ``(rows, cols)`` (rows along theta2,
    columns along theta1), its origin and its square cell [rad]; the cells fill the box as far as
    whole cells go, centred in it."""
    lo, hi = robot.q_lower(), robot.q_upper()
    span = hi - lo
    cells = np.maximum(1, np.floor(span / resolution_rad + 1e-9)).astype(int)
    origin = lo + 0.5 * (span - cells * resolution_rad)
    return (
        (int(cells[1]), int(cells[0])),
        (float(origin[0]), float(origin[1])),
        float(resolution_rad),
    )


def arm_space(
    scenario: Scenario3D,
    robot: Scara,
    d3_m: float,
    *,
    resolution_rad: float = DEFAULT_RESOLUTION_RAD,
    checker: ArmChecker | None = None,
    links: dict[str, Any] | None = None,
    make_bridges: bool = True,
    rooms_at: dict[float, NDArray[np.float64]] | None = None,
) -> FreeSpace:
    """The configuration-space map of one layer (module docstring). ``links``: the links'
    rooms at the grid's cells from another layer (they do not depend on d3), and what else the
    layers of this grid share (``memo``, :class:`tpp.cspace.kernel.GridMemo`); filled in when
    empty. ``make_bridges``: whether to make bridge cells (:mod:`tpp.cspace.bridges`).
    ``rooms_at``: the cells' rooms per ``d3`` on this grid from an earlier map of the same
    scenario, taken from there and added to (a retry with other edges rebuilds the same map)."""
    checker = (checker or ArmChecker.from_scenario(scenario, robot, d3_m)).at(d3_m)
    shape, origin, res = grid_angles(robot, resolution_rad)
    grid = Grid(shape=shape, cell=res, origin=origin)
    centers = grid.centers()
    if rooms_at is not None and d3_m in rooms_at:
        rooms = rooms_at[d3_m]  # read only, here and below
    else:
        # A cell whose tip or elbow alone puts it this far from free is neither free nor next
        # to a cell the bridges look at (module docstring): it needs no body distances.
        far = res / math.sqrt(2.0) + math.sqrt(2.0) * res + _FAR_TOL_RAD
        known = {k: v for k, v in (links or {}).items() if k in ("link1", "link2")}
        memo = None
        if links is not None:
            # The cells' elbows, tips and the quill's plan-view distances serve every layer.
            if "memo" not in links:
                links["memo"] = checker.grid_memo(centers.reshape(-1, 2))
            memo = links["memo"]
        rooms = checker.rooms(centers.reshape(-1, 2), known=known, skip_below_rad=-far, memo=memo)
        if rooms_at is not None:
            rooms_at[d3_m] = rooms
    if links is not None and "link1" not in links:
        links.update(link1=rooms[:, 0], link2=rooms[:, 1])
    room = checker.room_rad(rooms).reshape(shape)
    free = room >= 0.0  # every column >= 0 (their speed bounds are > 0)
    bridges, node_xy = np.zeros(shape, dtype=bool), centers.copy()
    if make_bridges:
        found = arm_bridges(free, room, centers, checker, res)
        at = (found.cells[:, 0], found.cells[:, 1])
        bridges[at], node_xy[at], room[at] = True, found.nodes, found.room_rad
    free = free | bridges
    cap = math.sqrt(2.0) * res
    spare = np.where(free, np.minimum(room, cap), 0.0)
    return FreeSpace(
        free=free,
        grid=grid,
        checker=checker,
        spare=np.asarray(spare, dtype=float),
        sector_tight=np.zeros(shape, dtype=bool),
        node_xy=node_xy,
        bridges=bridges,
        moved=bridges.copy(),
    )
