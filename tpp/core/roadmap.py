"""Roadmaps on the free-space grid: the skeleton (TPP*) and its controlled relaxation (TPP).

Definitions (``F`` the free cells, ``d(x)`` their clearance, ``res`` the cell size):

- **TPP\\*** is the skeleton ``S`` of ``F``: topology-preserving thinning (Zhang-Suen, as
  ``skimage.morphology.skeletonize``; on large grids its equal compiled loop,
  :mod:`tpp.core.thinning`) until it is one cell wide. It is GVD-like and encircles every
  obstacle.
- **TPP(alpha)** relaxes the influence-zone rule so that non-maximal disks survive near
  obstacles, more so where obstacles crowd::

      R(alpha) = S  U  { x in F : d(x) <= alpha * u * n(x) }

  with the unit ``u = ALPHA_UNIT`` = 1 cm (the paper's cell) and ``n(x) = min(2, number of
  distinct obstacles within the square window of half-width 2 alpha u around x)``; an obstacle
  is a connected component of the non-free cells (the region outside the map or the reach counts
  as one). A cell near one obstacle keeps its disk while its radius is at most ``alpha`` cm; in a
  passage between two obstacles up to ``2 alpha`` cm, so narrow passages are kept whole. Because
  ``alpha`` is in centimetres, not cells, it means the same on any grid.

Properties (tested): ``R(0) = S`` exactly; ``alpha <= beta`` implies ``R(alpha) <= R(beta)`` (both
the threshold and the window grow); ``R(alpha) <= F``, and because ``S <= R(alpha) <= F`` the
roadmap keeps every hole of ``F`` encircled.
"""

from __future__ import annotations

import math
import sys
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy import ndimage, sparse
from skimage.morphology import skeletonize

from tpp.core.space import FreeSpace, free_box

__all__ = ["grid_edges", "grid_graph", "roadmap_networkx", "skeleton_roadmap", "tpp_roadmap"]

_EIGHT = np.ones((3, 3), dtype=bool)
#: From how many cells (the padded grid) the roadmap's skeleton is thinned by the compiled
#: loop of :mod:`tpp.core.thinning` even in a process without numba yet (scikit-image's then
#: takes tens of milliseconds per map).
COMPILED_THINNING_FROM = 40_000

#: The length unit of ``alpha``, in the space's unit: the paper's 1 cm cell in the plane (0.01 m),
#: 0.01 rad in configuration space.
ALPHA_UNIT = 0.01


def _numba_started() -> bool:
    return "numba" in sys.modules


def skeleton_roadmap(space: FreeSpace) -> NDArray[np.bool_]:
    """Return the TPP\\* roadmap: the skeleton of the free cells, ``(rows, cols)`` bool."""
    padded = np.pad(space.free, 1, constant_values=False)
    if padded.size < COMPILED_THINNING_FROM and not _numba_started():
        # The same pixels (tpp.core.thinning): on small grids scikit-image's is as fast, and a
        # process that has not started numba (a third of a second, and as much again for its
        # compiler) need not start it for this.
        return np.asarray(skeletonize(padded)[1:-1, 1:-1], dtype=bool)
    from tpp.core.thinning import skeleton

    return np.asarray(skeleton(padded)[1:-1, 1:-1], dtype=bool)


def obstacle_count(space: FreeSpace, half_width: int) -> NDArray[np.int_]:
    """Return ``min(2, distinct obstacles in the window)`` per cell, ``(rows, cols)`` int.

    Obstacles are the 8-connected components of the non-free cells, the map border included.
    """
    return _obstacle_count(space.free, half_width)


def _obstacle_count(free: NDArray[np.bool_], half_width: int) -> NDArray[np.int_]:
    blocked = np.pad(~free, 1, constant_values=True)
    labels, count = ndimage.label(blocked, structure=_EIGHT)
    if count == 0:
        return np.zeros(free.shape, dtype=int)
    size = 2 * half_width + 1
    big = count + 1
    lo = ndimage.minimum_filter(np.where(labels > 0, labels, big), size=size, mode="nearest")
    hi = ndimage.maximum_filter(labels, size=size, mode="nearest")
    n = np.where(hi == 0, 0, np.where(lo == hi, 1, 2))
    return np.asarray(n[1:-1, 1:-1], dtype=int)


def tpp_roadmap(
    space: FreeSpace, alpha: float, *, skeleton: NDArray[np.bool_] | None = None
) -> NDArray[np.bool_]:
    """Return the TPP roadmap ``R(alpha)`` (module docstring), ``(rows, cols)`` bool.

    Parameters
    ----------
    space : FreeSpace
    alpha : float
        Relaxation in units of ``ALPHA_UNIT`` (1 cm), ``>= 0``; 0 gives the TPP\\* skeleton,
        ``inf`` the whole free space.
    skeleton : (rows, cols) ndarray of bool, optional
        ``skeleton_roadmap(space)``, if already computed.
    """
    if not (alpha >= 0):  # also rejects NaN
        raise ValueError(f"alpha must be >= 0, got {alpha!r}")
    s = skeleton_roadmap(space) if skeleton is None else skeleton
    if alpha == 0:
        return s.copy()
    if math.isinf(alpha):
        return space.free.copy()
    radius = alpha * ALPHA_UNIT
    half = math.ceil(2.0 * radius / space.grid.cell - 1e-9)
    n = _obstacle_count_at_free(space.free, min(half, max(space.free.shape)))
    keep = space.free & (space.clearance <= radius * n)
    return np.asarray(s | keep, dtype=bool)


def _obstacle_count_at_free(free: NDArray[np.bool_], half_width: int) -> NDArray[np.int_]:
    """:func:`obstacle_count` at the free cells (0 elsewhere), computed on the free cells' box
    and ``half_width + 1`` cells around it: there all is blocked, so the obstacles that reach
    out of the box are joined by that ring as they are beyond it, and no free cell's window
    reaches the edge of the crop (configuration-space maps are mostly not free)."""
    out = np.zeros(free.shape, dtype=int)
    box = free_box(free, grow=half_width + 1)
    if box is None:
        return out
    out[box] = _obstacle_count(free[box], half_width)
    return np.where(free, out, 0)


Edges = tuple[NDArray[np.intp], NDArray[np.intp], NDArray[np.float64]]


def grid_edges(
    mask: NDArray[np.bool_], space: FreeSpace, *, exact: bool = True
) -> tuple[Edges, NDArray[np.intp]]:
    """Return the 8-connected edges between True cells, each once, with their lengths [m].

    Edges that the cells' room to spare does not prove free (see :mod:`tpp.plane.space`) are kept
    only if the exact check passes, so every edge is a free segment.

    Returns
    -------
    (src, dst, length) : three (E,) ndarrays
        Node indices and centre distances [m].
    cells : (n, 2) ndarray of int
        ``[row, col]`` of node ``i``.
    """
    rows, cols = mask.shape
    cell = space.grid.cell
    # The index map is padded by one cell, so that every neighbour lookup lands in it.
    index = np.full((rows + 2, cols + 2), -1, dtype=np.intp)
    cells = np.argwhere(mask)
    flat = (cells[:, 0] + 1) * (cols + 2) + cells[:, 1] + 1
    index.ravel()[flat] = np.arange(cells.shape[0])
    index = index.ravel()
    # Per-cell flags that make an edge need a closer look: its node is not the cell centre (the
    # edge's length differs), or it lies next to a joint-1 limit.
    odd = (space.moved | space.sector_tight)[cells[:, 0], cells[:, 1]]
    room = space.spare[cells[:, 0], cells[:, 1]]
    src: list[NDArray[np.intp]] = []
    dst: list[NDArray[np.intp]] = []
    wts: list[NDArray[np.float64]] = []
    looks: list[NDArray[np.bool_]] = []
    diag = cell * math.sqrt(2.0)
    for dr, dc, step in ((0, 1, cell), (1, 0, cell), (1, 1, diag), (1, -1, diag)):
        # Cells in row-major order, each with its neighbour in this direction: the edges come
        # out sorted by their first cell.
        other = index.take(flat + (dr * (cols + 2) + dc))
        s_k = np.nonzero(other >= 0)[0]
        d_k = other[s_k]
        # The room at both ends proves the edge free unless it is short of the length (module
        # docstring of tpp.plane.space); those edges, and the odd ones, get a closer look.
        src.append(s_k)
        dst.append(d_k)
        wts.append(np.full(s_k.size, step))
        looks.append((room[s_k] + room[d_k] < step) | odd[s_k] | odd[d_k])
    s = np.concatenate(src)
    d = np.concatenate(dst)
    w = np.concatenate(wts)
    pick = np.nonzero(np.concatenate(looks))[0]
    if pick.size:
        ca, cb = cells[s[pick]], cells[d[pick]]
        xa, xb = space.nodes(ca), space.nodes(cb)
        moved = space.moved[ca[:, 0], ca[:, 1]] | space.moved[cb[:, 0], cb[:, 1]]
        w[pick[moved]] = np.linalg.norm(xa[moved] - xb[moved], axis=1)
        spare = space.spare[ca[:, 0], ca[:, 1]] + space.spare[cb[:, 0], cb[:, 1]]
        tight = space.sector_tight[ca[:, 0], ca[:, 1]] | space.sector_tight[cb[:, 0], cb[:, 1]]
        test = np.nonzero((spare < w[pick]) | tight)[0]
        if test.size:
            # Without ``exact`` the edges that the spares do not prove are dropped unchecked
            # (conservative; used in configuration space, where a check costs far more).
            ok = (
                space.checker.segments_free(xa[test], xb[test])
                if exact
                else np.zeros(test.size, bool)
            )
            bad = pick[test[~ok]]
            if bad.size:
                keep = np.ones(s.size, dtype=bool)
                keep[bad] = False
                s, d, w = s[keep], d[keep], w[keep]
    return (s, d, w), cells


def grid_graph(mask: NDArray[np.bool_], space: FreeSpace) -> tuple[Any, NDArray[np.intp]]:
    """Return :func:`grid_edges` as a symmetric ``scipy.sparse.csr_matrix`` and the cells."""
    (s, d, w), cells = grid_edges(mask, space)
    n = cells.shape[0]
    graph = sparse.coo_matrix(
        (np.concatenate([w, w]), (np.concatenate([s, d]), np.concatenate([d, s]))), shape=(n, n)
    ).tocsr()
    return graph, cells


def roadmap_networkx(space: FreeSpace, roadmap: NDArray[np.bool_]) -> Any:
    """Return the roadmap as a ``networkx.Graph`` for users.

    Nodes are ``(row, col)`` tuples with attribute ``pos = (x, y)`` [m]; edges carry
    ``weight`` [m].
    """
    import networkx as nx

    graph, cells = grid_graph(roadmap, space)
    coo = sparse.triu(graph).tocoo()
    g = nx.Graph()
    points = space.nodes(cells)
    for (r, c), p in zip(cells, points, strict=True):
        g.add_node((int(r), int(c)), pos=(float(p[0]), float(p[1])))
    for i, j, w in zip(coo.row, coo.col, coo.data, strict=True):
        g.add_edge(
            (int(cells[i, 0]), int(cells[i, 1])), (int(cells[j, 0]), int(cells[j, 1])), weight=w
        )
    return g
