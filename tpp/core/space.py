"""The grid that the planning machinery runs on, in any planning space, and its exact tests.

A planning space is two coordinates, each cell a square of the grid (:class:`~tpp.core.grid.Grid`):
the tool point ``(x, y)`` in the plane (:mod:`tpp.plane.space`, metres) or the arm's
``(theta1, theta2)`` at one quill position (:mod:`tpp.cspace.space`, radians). Distances on the
grid (``spare``, ``clearance``, the cell size) are in the space's own unit. The roadmaps, the graph,
the waypoints, the bridge cells, the homotopy classes and the alternatives
(:mod:`tpp.core`) see a space only through :class:`FreeSpace` and its :class:`PathChecker`.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import ndimage

from tpp.core.grid import Grid

__all__ = ["FreeSpace", "PathChecker", "free_box"]


def free_box(free: NDArray[np.bool_], grow: int = 0) -> tuple[slice, slice] | None:
    """The smallest box of rows and columns that holds every True cell of ``free``, grown by
    ``grow`` cells on each side within the grid; None when there is none."""
    rows, cols = np.nonzero(np.any(free, axis=1))[0], np.nonzero(np.any(free, axis=0))[0]
    if rows.size == 0:
        return None
    return (
        slice(max(0, rows[0] - grow), min(free.shape[0], rows[-1] + 1 + grow)),
        slice(max(0, cols[0] - grow), min(free.shape[1], cols[-1] + 1 + grow)),
    )


class PathChecker(Protocol):
    """Exact point and segment tests that the planning machinery runs on: the tool point's
    (:class:`FreeChecker`) or the whole arm's in configuration space
    (:class:`tpp.cspace.checker.ArmChecker`)."""

    def points_free(self, points: ArrayLike) -> NDArray[np.bool_]:
        """Whether each point ``(..., 2)`` is free."""
        ...

    def segments_free(self, a: ArrayLike, b: ArrayLike) -> NDArray[np.bool_]:
        """Whether each straight segment ``[a_k, b_k]`` (``(N, 2)`` each) is free."""
        ...

    def polyline_free(self, points: ArrayLike) -> bool:
        """Whether a polyline ``(N, 2)`` is free along its whole length."""
        ...


@dataclass(frozen=True)
class FreeSpace:
    """Cells the tool point may occupy, conservative against the true obstacle shapes.

    Attributes
    ----------
    free : (rows, cols) ndarray of bool
        Cells the planner may use: their node point (``node_xy``) is free, exact geometry.
    clearance : (rows, cols) ndarray of float
        Distance from each cell centre to the nearest non-free cell centre or the map border [m]
        (the Euclidean distance transform of ``free``; 0 on non-free cells). This is the raster
        distance that shapes the roadmap; exact distances come from ``checker``.
    grid : Grid
    checker : PathChecker
        Exact point and segment tests: the tool point's :class:`~tpp.plane.free.FreeChecker`, or in
        configuration space the arm's :class:`~tpp.cspace.checker.ArmChecker`.
    spare : (rows, cols) ndarray of float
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
    spare: NDArray[np.float64]
    sector_tight: NDArray[np.bool_]
    node_xy: NDArray[np.float64]
    bridges: NDArray[np.bool_]
    moved: NDArray[np.bool_]

    @functools.cached_property
    def clearance(self) -> NDArray[np.float64]:
        """The raster clearance (see the class docstring), computed on first use [m]."""
        # Only the free cells' box matters (with a ring of non-free cells around it, which are
        # nearer than anything beyond): configuration-space maps are mostly not free.
        out = np.zeros(self.free.shape)
        box = free_box(self.free)
        if box is not None:
            padded = np.pad(self.free[box], 1, constant_values=False)
            out[box] = ndimage.distance_transform_edt(padded)[1:-1, 1:-1]
        return np.asarray(out * self.grid.cell, dtype=float)

    def nodes(self, cells: NDArray[np.intp]) -> NDArray[np.float64]:
        """Node points ``(n, 2)`` [m] of ``[row, col]`` cells ``(n, 2)``."""
        return self.node_xy[cells[:, 0], cells[:, 1]]
