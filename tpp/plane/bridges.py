"""Bridge cells: open the necks narrower than a cell that the true geometry leaves open.

A gap narrower than a cell can hold no free cell centre although the true geometry leaves it
open. Such a neck runs between two shapes (obstacles, the reach circles, the map's sides) that
both come within a cell of the non-free cells in it. On the neck's *ridge*, where the two are
equally far, the room across the neck is largest, and along the ridge it never drops below the
room at the neck's narrowest point; so each such cell's centre is moved onto the ridge (Newton
steps, exact distances) and the cell joins the grid when that point is free. Groups of these
cells are kept only when they join free cells that are apart around them (a neck, not the rim of
a free region); the free cells at the neck's mouths also move onto the ridge, so that the links
along the neck stay inside it. A non-convex obstacle whose grown shape does not cover its hull
(or the map image) can pinch the free space by itself: then cells with free cells in two or more
runs on rings around them are also probed on a 4 x 4 pattern refined twice (0.16 mm at 1 cm
cells), and their nodes climb to the most room in the cell. What the grid still cannot honour: a
neck whose ridge is not free anywhere in the cells across it (the true gap is closed) is closed,
as it must be; a neck of a non-convex shape below about 0.2 mm at 1 cm cells may be missed, and
the planner then goes around it. On maps that a joint-1 limit crosses no bridges are made (the
grid alone decides there): the searches below take "room to spare >= 0" for free.
"""

from __future__ import annotations

import functools

import numpy as np
import shapely
from numpy.typing import NDArray

from tpp.core.bridges import NEIGHBOURHOOD, PROBES, in_necks, probe_cells
from tpp.plane.free import FreeChecker

__all__ = ["bridge_cells", "spare_at"]


def spare_at(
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


def _shape_spares(points: NDArray[np.float64], checker: FreeChecker) -> NDArray[np.float64]:
    """Room to spare at points ``(N, 2)`` against each shape that bounds the free space, ``(S, N)``.

    The shapes: each obstacle (less the margin), the map image as one, the inner and the outer
    reach circle, and the four sides of the map. The spare is the minimum over them.
    """
    field = checker.field
    parts = [field.shape_distances(points) - checker.margin_m, _boundary_rows(points, checker)]
    if field.image_polygons is not None:
        image = shapely.distance(field.image_polygons, shapely.points(points))
        parts.append(np.asarray(image)[None, :] - checker.margin_m)
    return np.vstack(parts)


def _boundary_rows(points: NDArray[np.float64], checker: FreeChecker) -> NDArray[np.float64]:
    """Room at points ``(N, 2)`` against both reach circles and the four map sides, ``(6, N)``."""
    robot = checker.robot
    x, y = points[:, 0], points[:, 1]
    r = np.hypot(x, y)
    lo = np.asarray(checker.grid.origin)
    hi = lo + np.asarray(checker.grid.size)
    return np.stack(
        [r - robot.r_min_m, robot.r_max_m - r, x - lo[0], y - lo[1], hi[0] - x, hi[1] - y]
    )


#: Refinements of the probe search (:func:`tpp.core.bridges.probe_cells`; 1 cm cells: 2.5 mm
#: probe spacing, then 0.6 and 0.16 mm).
_LEVELS = 2
#: Rings searched around a cell for separate free runs (catches necks up to about 2 n - 1 cells)
_NECK_RINGS = 6
#: A cell lies in a neck when a second shape comes within this many cells of its centre.
_NECK_SECOND = 1.0
#: ... and the room against the two together is at least minus this many cells: across a neck
#: the two shapes' rooms trade off (their gradients are opposite), so their sum stays near the
#: neck's gap (less about d^2 / R for a centre d from the ridge and shapes of radius R).
_SUM_TAU = 0.15


def _ring(radius: int) -> list[tuple[int, int]]:
    """The square ring of cells at Chebyshev distance ``radius``, in cyclic order."""
    top = [(-radius, c) for c in range(-radius, radius)]
    right = [(r, radius) for r in range(-radius, radius)]
    bottom = [(radius, c) for c in range(radius, -radius, -1)]
    left = [(r, -radius) for r in range(radius, -radius, -1)]
    return top + right + bottom + left


def _crossings(
    mask: NDArray[np.bool_], cells: NDArray[np.intp], radii: tuple[int, ...] = (1,)
) -> NDArray[np.intp]:
    """Number of separate runs of ``mask`` on square rings around each cell, ``(n, len(radii))``."""
    offsets, nxt, starts = _rings(radii)
    pad = max(radii)
    padded = np.pad(mask, pad, constant_values=False)
    ring = padded[
        cells[:, 0:1] + pad + offsets[None, :, 0], cells[:, 1:2] + pad + offsets[None, :, 1]
    ]
    runs = (~ring & ring[:, nxt]).astype(np.intp)
    return np.asarray(np.add.reduceat(runs, starts, axis=1))


@functools.cache
def _rings(
    radii: tuple[int, ...],
) -> tuple[NDArray[np.intp], NDArray[np.intp], NDArray[np.intp]]:
    """The rings' cell offsets end to end, each entry's cyclic successor, and each ring's start."""
    rings = [np.array(_ring(r)) for r in radii]
    sizes = np.array([len(r) for r in rings])
    starts = np.cumsum(sizes) - sizes
    nxt = np.concatenate([s + (np.arange(n) + 1) % n for s, n in zip(starts, sizes, strict=True)])
    return np.vstack(rings), nxt, starts


def bridge_cells(
    free: NDArray[np.bool_],
    spare: NDArray[np.float64],
    obstacles: tuple[NDArray[np.float64], NDArray[np.float64]],
    centers: NDArray[np.float64],
    checker: FreeChecker,
    node_xy: NDArray[np.float64],
) -> NDArray[np.bool_]:
    """Find the bridge cells (module docstring); write their node points into ``node_xy``.

    Parameters
    ----------
    free : (rows, cols) ndarray of bool
        The cells whose centre is free.
    spare : (rows, cols) ndarray of float
        Room to spare at each centre [m] (obstacles and both reach circles).
    obstacles : pair of (rows, cols) ndarray of float
        Room to spare at each centre against the nearest and the second nearest obstacle [m].
    centers : (rows, cols, 2) ndarray of float
        Cell centres [m].
    checker : FreeChecker
        Of a map that no joint-1 limit crosses (``checker.sector_check`` False).
    node_xy : (rows, cols, 2) ndarray of float
        Node points, modified in place: bridge cells and the free cells at their necks' mouths
        get a point on the neck's ridge.

    Returns
    -------
    (rows, cols) ndarray of bool
        The bridge cells.
    """
    res = checker.grid.cell
    bridges = np.zeros(free.shape, dtype=bool)
    # spare is 1-Lipschitz: a cell holds a free point only if its centre's spare is at least
    # minus its half-diagonal.
    cells = np.argwhere(~free & (spare >= -res / np.sqrt(2.0)))
    if cells.size == 0:
        return bridges
    c = centers[cells[:, 0], cells[:, 1]]
    # A neck between two convex shapes: the second nearest of them comes within a cell too.
    # Its ridge, where both are equally far, has the most room across the neck, and along it
    # the room never drops below the neck's own: the ridge point across from the centre decides.
    near = [o[cells[:, 0], cells[:, 1]] for o in obstacles]
    second = np.partition(np.vstack([*near, _boundary_rows(c, checker)]), 1, axis=0)
    two = np.nonzero(
        (second[1] <= _NECK_SECOND * res) & (second[0] + second[1] >= -_SUM_TAU * res)
    )[0]
    if two.size:
        # Only groups of candidates that join free cells apart around them can hold a neck
        # (the test below, on the cells found free, then keeps the open ones).
        candidate = np.zeros(free.shape, dtype=bool)
        candidate[cells[two, 0], cells[two, 1]] = True
        necky = in_necks(candidate, free)
        two = two[necky[cells[two, 0], cells[two, 1]]]
    nodes = np.zeros_like(c)
    found = np.zeros(cells.shape[0], dtype=bool)
    nodes[two], room = _to_ridge(c[two], c[two], res, checker)
    found[two] = room >= 0.0
    # A non-convex shape can make a neck on its own, where no second shape marks a ridge.
    self_necks = checker.field.self_necks(checker.margin_m)
    centre = _climb if self_necks else _to_ridge
    if self_necks:
        # Probe the cells with free cells in two or more runs on one of the rings around them
        # (necks up to about 11 cells long), and climb to the most room in the cell.
        rest = np.nonzero(~found)[0]
        necky = np.any(_crossings(free, cells[rest], tuple(range(1, _NECK_RINGS + 1))) >= 2, 1)
        rest = rest[necky]
        # Probes lie in map cells and no joint-1 limit crosses the map: spare >= 0 is free.
        probed, best = probe_cells(
            c[rest], res, lambda p: spare_at(p, checker, cap=res), levels=_LEVELS
        )
        hit = best >= 0.0
        rest = rest[hit]
        nodes[rest], _ = _climb(probed[hit], c[rest], res, checker)
        found[rest] = True
    if not found.any():
        return bridges
    bridges[cells[found, 0], cells[found, 1]] = True
    if not (found[two].all() and np.count_nonzero(found) == two.size):
        bridges = in_necks(bridges, free)  # else these are the groups kept above
    keep = bridges[cells[:, 0], cells[:, 1]]
    node_xy[cells[keep, 0], cells[keep, 1]] = nodes[keep]
    # The free cells at the neck's mouths move onto its ridge too, where that gives them more
    # room: their links to the bridge nodes then run along the neck, not across it.
    around = (np.argwhere(bridges)[:, None, :] + NEIGHBOURHOOD[None, :, :]).reshape(-1, 2)
    around = around[np.all((around >= 0) & (around < free.shape), axis=1)]
    mouth = np.unique(np.ravel_multi_index(tuple(around.T), free.shape))
    mouth = np.column_stack(np.unravel_index(mouth, free.shape))
    mouth = mouth[free[mouth[:, 0], mouth[:, 1]]]
    if mouth.size:
        c = centers[mouth[:, 0], mouth[:, 1]]
        node_xy[mouth[:, 0], mouth[:, 1]], _ = centre(c, c, res, checker)
    return bridges


#: Newton steps that move a point onto the ridge of its neck.
_RIDGE_STEPS = 2


def _to_ridge(
    points: NDArray[np.float64],
    centres: NDArray[np.float64],
    res: float,
    checker: FreeChecker,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Move points ``(n, 2)`` onto the ridge of their neck, staying in their cells (``centres``).

    The ridge is where the two shapes with the least room are equally far; a bridge node there
    sees along the neck (both shapes curve away from it), where a node at the neck's edge sees
    little. Newton steps on ``spare_a - spare_b`` (gradients by finite differences). Returns
    the points and their room to spare; a point stays where it was if that has more room.
    """
    if points.shape[0] == 0:
        return points, np.zeros(0)
    rows = np.arange(points.shape[0])
    eps = 1e-7
    probe = np.array([[0.0, 0.0], [eps, 0.0], [0.0, eps]])
    lo, hi = centres - res / 2, centres + res / 2
    p = points.copy()
    first = None
    for _ in range(_RIDGE_STEPS):
        s = _shape_spares((p[:, None, :] + probe).reshape(-1, 2), checker)
        s = s.reshape(s.shape[0], points.shape[0], 3)  # (shapes, n, probe)
        here = s[:, :, 0]
        if first is None:
            first = here.min(axis=0)
        grad = (s[:, :, 1:] - s[:, :, :1]) / eps  # (shapes, n, 2)
        a, b = np.argsort(here, axis=0)[:2]
        gap = here[a, rows] - here[b, rows]
        dg = grad[a, rows] - grad[b, rows]
        norm2 = np.maximum(np.einsum("ij,ij->i", dg, dg), 1e-12)
        p = np.clip(p - (gap / norm2)[:, None] * dg, lo, hi)
    assert first is not None  # _RIDGE_STEPS >= 1
    room = _shape_spares(p, checker).min(axis=0)
    better = room > first
    return np.where(better[:, None], p, points), np.asarray(np.where(better, room, first))


#: Steps of the compass search that centres a node in a neck of a non-convex shape.
_CLIMB_STEPS = 10


def _climb(
    points: NDArray[np.float64],
    centres: NDArray[np.float64],
    res: float,
    checker: FreeChecker,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Move points ``(n, 2)`` uphill in room to spare, staying in their cells (``centres``).

    Compass search: try the eight neighbours at the current step, move to the best if it has
    more room, else halve the step. Returns the points and their room.
    """
    if points.shape[0] == 0:
        return points, np.zeros(0)
    moves = np.array([[dx, dy] for dx in (-1, 0, 1) for dy in (-1, 0, 1) if dx or dy], float)
    lo, hi = centres - res / 2, centres + res / 2
    rows = np.arange(points.shape[0])
    p = points.copy()
    room = spare_at(p, checker, cap=res)
    step = np.full(p.shape[0], res / PROBES / 2)
    for _ in range(_CLIMB_STEPS):
        trial = np.clip(p[:, None, :] + step[:, None, None] * moves, lo[:, None], hi[:, None])
        trial_room = spare_at(trial, checker, cap=res)
        best = np.argmax(trial_room, axis=1)
        up = trial_room[rows, best] > room
        p = np.where(up[:, None], trial[rows, best], p)
        room = np.where(up, trial_room[rows, best], room)
        step = np.where(up, step, step / 2)
    return p, room
