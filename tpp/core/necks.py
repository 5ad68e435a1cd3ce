"""Necks of a grid's free space for the class search: a skeleton mended where its steps graze
an obstacle (:mod:`tpp.core.alternatives`).

The skeleton is a retract of the free cells as a set of 8-neighbours, but a step between two of
its cells that grazes an obstacle is no graph edge (:func:`tpp.core.roadmap.grid_edges`): in a neck
one cell or two wide the skeleton's only step across it may be such a step, and the classes
through the neck would be lost although the neck is open. :func:`mend_skeleton` replaces each such
step by a detour through free cells, or by a bend point that both cells see.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy import ndimage
from scipy.sparse import csgraph, csr_matrix

from tpp.core.roadmap import grid_edges
from tpp.core.space import FreeSpace

__all__ = ["BEND_OFFSETS", "MEND_RADIUS", "Bend", "mend_skeleton"]

Array = NDArray[np.float64]
#: Cells around a skeleton step that is no edge within which a detour is looked for
#: (:func:`mend_skeleton`).
MEND_RADIUS = 3
#: Offsets of a bend's point from the middle of the step it replaces, across it, in step lengths
#: (:func:`mend_skeleton`).
BEND_OFFSETS = (0.1, -0.1, 0.2, -0.2, 0.3, -0.3, 0.5, -0.5)


def _steps(mask: NDArray[np.bool_]) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
    """All 8-neighbour steps between True cells, each once, as node indices into
    ``np.argwhere(mask)`` (the cells of :func:`tpp.core.roadmap.grid_edges`)."""
    rows, cols = mask.shape
    index = np.full((rows + 2, cols + 2), -1, dtype=np.intp)
    cells = np.argwhere(mask)
    index[cells[:, 0] + 1, cells[:, 1] + 1] = np.arange(cells.shape[0])
    src, dst = [], []
    for dr, dc in ((0, 1), (1, 0), (1, 1), (1, -1)):
        other = index[cells[:, 0] + 1 + dr, cells[:, 1] + 1 + dc]
        k = np.nonzero(other >= 0)[0]
        src.append(k)
        dst.append(other[k])
    return np.concatenate(src), np.concatenate(dst)


Bend = tuple[tuple[int, int], tuple[int, int], Array]


def mend_skeleton(
    space: FreeSpace, skeleton: NDArray[np.bool_], edges: Any = None
) -> tuple[NDArray[np.bool_], list[Bend]]:
    """The skeleton with a way around each of its steps that is no free segment: ``(rows, cols)``
    bool, and the bends ``(cell a, cell b, point)`` that join two cells by two free segments.

    The skeleton is a retract of the free cells as a set of 8-neighbours, but a step between two
    of its cells that grazes an obstacle is no graph edge (:func:`tpp.core.roadmap.grid_edges`):
    in a neck one cell or two wide the skeleton's only step across it may be such a step, and the
    classes through the neck are lost although the neck is open. Each such step is replaced by the
    shortest path of free graph edges between its cells within ``MEND_RADIUS`` cells, else by a
    bend: a point off the step's middle (``BEND_OFFSETS``) that both cells see. A step with
    neither stays open (the free space does not open that passage). The skeleton comes back
    unchanged (the same array, no bends) when all its steps are edges. ``edges``: the
    skeleton's :func:`~tpp.core.roadmap.grid_edges` when the caller has them.
    """
    (src, dst, _), cells = edges if edges is not None else grid_edges(skeleton, space)
    a, b = _steps(skeleton)
    n = max(cells.shape[0], 1)
    missing = ~np.isin(a * n + b, src * n + dst)
    if not missing.any():
        return skeleton, []
    a, b = a[missing], b[missing]
    near = np.zeros(skeleton.shape, dtype=bool)
    ends = np.concatenate([a, b])
    near[cells[ends, 0], cells[ends, 1]] = True
    window = ndimage.binary_dilation(near, iterations=MEND_RADIUS) & space.free
    (fs, fd, fw), free_cells = grid_edges(window, space)
    m = free_cells.shape[0]
    where = np.full(skeleton.shape, -1, dtype=np.intp)
    where[free_cells[:, 0], free_cells[:, 1]] = np.arange(m)
    graph = csr_matrix(
        (np.concatenate([fw, fw]), (np.concatenate([fs, fd]), np.concatenate([fd, fs]))),
        shape=(m, m),
    )
    u = where[cells[a, 0], cells[a, 1]]
    v = where[cells[b, 0], cells[b, 1]]
    sources, first = np.unique(u, return_inverse=True)
    limit = MEND_RADIUS * space.grid.cell * math.sqrt(2.0)
    dist, pred = csgraph.dijkstra(graph, indices=sources, return_predecessors=True, limit=limit)
    mended = skeleton.copy()
    unmended = []
    for k, (row, target) in enumerate(zip(first.tolist(), v.tolist(), strict=True)):
        if not np.isfinite(dist[row, target]):
            unmended.append(k)
            continue
        node = target
        while node >= 0:
            mended[free_cells[node, 0], free_cells[node, 1]] = True
            node = int(pred[row, node])
    return mended, _bends(space, cells[a[unmended]], cells[b[unmended]])


def _bends(space: FreeSpace, ca: NDArray[np.intp], cb: NDArray[np.intp]) -> list[Bend]:
    """For each step from cell ``ca[k]`` to ``cb[k]`` (``(K, 2)`` each) the first point off its
    middle, by ``BEND_OFFSETS`` of its length, that both nodes see, if any."""
    if ca.shape[0] == 0:
        return []
    p, q = space.nodes(ca), space.nodes(cb)
    d = q - p
    normal = np.stack([-d[:, 1], d[:, 0]], axis=1)
    offsets = np.asarray(BEND_OFFSETS)
    mid = (p + q)[:, None, :] / 2.0 + offsets[None, :, None] * normal[:, None, :]  # (K, O, 2)
    flat = mid.reshape(-1, 2)
    ends_p = np.repeat(p, offsets.size, axis=0)
    ends_q = np.repeat(q, offsets.size, axis=0)
    ok = space.checker.segments_free(np.vstack([ends_p, flat]), np.vstack([flat, ends_q]))
    ok = (ok[: flat.shape[0]] & ok[flat.shape[0] :]).reshape(mid.shape[:2])
    out: list[Bend] = []
    for k in np.nonzero(ok.any(axis=1))[0].tolist():
        j = int(np.argmax(ok[k]))
        out.append(((int(ca[k, 0]), int(ca[k, 1])), (int(cb[k, 0]), int(cb[k, 1])), mid[k, j]))
    return out
