"""PRM, the baseline planner, on any planning space (the plane or configuration space).

Uniform samples over the grid's extent, the free ones joined to their neighbours within a radius
by free segments (the space's exact tests), then Dijkstra (``scipy.sparse.csgraph``).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy import sparse
from scipy.sparse.csgraph import dijkstra
from scipy.spatial import cKDTree

from tpp.core.space import FreeSpace

__all__ = ["prm_path"]


def prm_path(
    space: FreeSpace,
    start: NDArray[np.float64],
    goal: NDArray[np.float64],
    rng: np.random.Generator,
    count: int,
    radius: float,
) -> tuple[NDArray[np.float64] | None, NDArray[np.float64], NDArray[np.intp]]:
    """PRM on ``space``: ``count`` uniform samples over the grid's extent, the free ones joined
    within ``radius`` (the space's unit) by free segments, then Dijkstra. Returns the path (None
    if start and goal are apart), the nodes (start and goal last) and the edges."""
    lo = np.asarray(space.grid.origin)
    hi = lo + np.asarray(space.grid.size)
    samples = rng.uniform(lo, hi, size=(count, 2))
    nodes = np.vstack([samples[space.checker.points_free(samples)], start, goal])
    pairs = cKDTree(nodes).query_pairs(radius, output_type="ndarray")
    pairs = pairs[np.lexsort((pairs[:, 1], pairs[:, 0]))]
    ok = space.checker.segments_free(nodes[pairs[:, 0]], nodes[pairs[:, 1]])
    edges = pairs[ok]
    n = nodes.shape[0]
    w = np.linalg.norm(nodes[edges[:, 0]] - nodes[edges[:, 1]], axis=1)
    graph = sparse.coo_matrix((w, (edges[:, 0], edges[:, 1])), shape=(n, n)).tocsr()
    dist, pred = dijkstra(graph, directed=False, indices=n - 2, return_predecessors=True)
    if not np.isfinite(dist[n - 1]):
        return None, nodes, edges
    chain = [n - 1]
    while chain[-1] != n - 2:
        chain.append(int(pred[chain[-1]]))
    return nodes[chain[::-1]], nodes, edges
