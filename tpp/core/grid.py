"""The one place where a planning space's coordinates and grid cells meet.

Arrays are indexed ``[row, col]``; row 0 is the bottom row (smallest y), column 0 the left
column (smallest x). Points are ``(x, y)`` in the space's unit: metres in the plane, radians
``(theta1, theta2)`` in configuration space (the same class serves both; the cell's side is in
that unit). (A map *image* has row 0 at the top; the
scenario loader and :mod:`tpp.plane.geometry` deal with that, nothing else sees image rows.)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from tpp.problem.scenario import MapSpec
from tpp.tolerances import HARD_TOL_M

__all__ = ["Grid"]


@dataclass(frozen=True)
class Grid:
    """A regular grid of square cells over ``[origin, origin + size]``."""

    shape: tuple[int, int]  # (rows, cols)
    cell: float  # the cells' side, in the space's unit (m in the plane, rad in joint space)
    origin: tuple[float, float]

    @classmethod
    def from_map(cls, spec: MapSpec) -> Grid:
        return cls(shape=spec.shape, cell=spec.resolution_m, origin=spec.origin)

    @property
    def size(self) -> tuple[float, float]:
        """Extent ``(width, height)`` [m]."""
        return (self.shape[1] * self.cell, self.shape[0] * self.cell)

    def centers(self) -> NDArray[np.float64]:
        """Cell centres, shape ``(rows, cols, 2)`` as ``(x, y)`` [m]."""
        rows, cols = self.shape
        xs = self.origin[0] + (np.arange(cols) + 0.5) * self.cell
        ys = self.origin[1] + (np.arange(rows) + 0.5) * self.cell
        out = np.empty((rows, cols, 2))
        out[..., 0] = xs[None, :]
        out[..., 1] = ys[:, None]
        return out

    def cell_to_world(self, cells: ArrayLike) -> NDArray[np.float64]:
        """Map ``[row, col]`` indices ``(..., 2)`` to cell-centre points ``(x, y)`` ``(..., 2)``."""
        rc = np.asarray(cells, dtype=float)
        x = self.origin[0] + (rc[..., 1] + 0.5) * self.cell
        y = self.origin[1] + (rc[..., 0] + 0.5) * self.cell
        return np.stack([x, y], axis=-1)

    def world_to_cell(self, points: ArrayLike) -> NDArray[np.intp]:
        """Map points ``(x, y)`` ``(..., 2)`` to the ``[row, col]`` of the cell holding them.

        Points on the outer edge belong to the last cell; points outside are clipped.
        """
        p = np.asarray(points, dtype=float)
        col = np.floor((p[..., 0] - self.origin[0]) / self.cell).astype(np.intp)
        row = np.floor((p[..., 1] - self.origin[1]) / self.cell).astype(np.intp)
        row = np.clip(row, 0, self.shape[0] - 1)
        col = np.clip(col, 0, self.shape[1] - 1)
        return np.stack([row, col], axis=-1)

    def flat_index(self, cells: ArrayLike) -> NDArray[np.intp]:
        """Row-major flat indices of ``[row, col]`` cells ``(..., 2)``."""
        rc = np.asarray(cells, dtype=np.intp)
        return rc[..., 0] * self.shape[1] + rc[..., 1]

    def contains(self, points: ArrayLike, *, tol: float = HARD_TOL_M) -> NDArray[np.bool_]:
        """Whether points lie in the map rectangle (closed, widened by ``tol`` [m])."""
        p = np.asarray(points, dtype=float)
        lo = np.asarray(self.origin)
        hi = lo + np.asarray(self.size)
        return np.all((p >= lo - tol) & (p <= hi + tol), axis=-1)
