"""The roadmap as a graph: start and goal joined by free segments, then Dijkstra.

:func:`connections` finds the roadmap nodes that start and goal see, :func:`graph_path` runs
Dijkstra (``scipy.sparse.csgraph``) on the roadmap's edges plus those links, and
:func:`roadmap_path` does both for a grid roadmap. Every edge is a free segment (the grid edges by
:func:`tpp.core.roadmap.grid_edges`, the links by the exact segment test).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy import sparse
from scipy.sparse.csgraph import dijkstra

from tpp.core.roadmap import Edges, grid_edges
from tpp.core.space import FreeSpace

__all__ = [
    "CONNECT_RADIUS",
    "LINK_LATTICE",
    "Blocker",
    "Link",
    "RoadmapGraph",
    "connected_in_free_space",
    "connections",
    "graph_path",
    "roadmap_path",
    "stride_mask",
]

#: Radius within which start and goal are joined to roadmap cells, in the space's unit (0.1 m in
#: the plane, 0.1 rad in configuration space).
CONNECT_RADIUS = 0.10
#: Spacing of the roadmap cells that start and goal link to, in the space's unit (tightening does
#: the rest).
LINK_LATTICE = 0.01

Link = tuple[NDArray[np.intp], NDArray[np.float64]]


def connections(
    start: NDArray[np.float64],
    goal: NDArray[np.float64],
    xy: NDArray[np.float64],
    space: FreeSpace,
    lattice: NDArray[np.bool_],
    anchor: NDArray[np.bool_],
) -> tuple[Link, Link, bool]:
    """Roadmap nodes that start and goal are joined to by free segments, with the lengths, and
    whether the straight segment from start to goal is free.

    All lattice nodes within ``CONNECT_RADIUS`` that an end sees; if none of them is an
    ``anchor`` node, also the nearest visible anchor node however far. The anchor links do not
    depend on what else the roadmap holds. The segments are checked in one batch.
    """
    ends = (start, goal)
    dists = [np.linalg.norm(xy - p, axis=1) for p in ends]
    near = [np.nonzero((d <= CONNECT_RADIUS) & lattice)[0] for d in dists]
    a = np.vstack(
        [np.repeat(start[None], near[0].size, 0), np.repeat(goal[None], near[1].size, 0), start]
    )
    b = np.vstack([xy[near[0]], xy[near[1]], goal])
    ok = space.checker.segments_free(a, b)
    seen = (near[0][ok[: near[0].size]], near[1][ok[near[0].size : -1]])
    links = [
        _anchored(p, d, visible, xy, space, anchor)
        for p, d, visible in zip(ends, dists, seen, strict=True)
    ]
    return links[0], links[1], bool(ok[-1])


def end_links(
    point: NDArray[np.float64],
    xy: NDArray[np.float64],
    space: FreeSpace,
    lattice: NDArray[np.bool_],
    anchor: NDArray[np.bool_],
) -> Link:
    """The links of one end, as :func:`connections` makes them (for callers that reuse an end's
    links with several other ends)."""
    d = np.linalg.norm(xy - point, axis=1)
    near = np.nonzero((d <= CONNECT_RADIUS) & lattice)[0]
    ok = space.checker.segments_free(np.repeat(point[None], near.size, 0), xy[near])
    return _anchored(point, d, near[ok], xy, space, anchor)


def _anchored(
    p: NDArray[np.float64],
    d: NDArray[np.float64],
    visible: NDArray[np.intp],
    xy: NDArray[np.float64],
    space: FreeSpace,
    anchor: NDArray[np.bool_],
) -> Link:
    """``visible`` and, when none of them is an anchor, the nearest visible anchor node."""
    if not anchor[visible].any():
        candidates = np.nonzero(anchor)[0]
        order = candidates[np.argsort(d[candidates], kind="stable")]
        # Nearest first, in growing batches: the same node as one batch of all (the first
        # visible in order), with far fewer segments proven when it is near.
        first, size = 0, 16
        while first < order.size:
            batch = order[first : first + size]
            hit = space.checker.segments_free(np.repeat(p[None], batch.size, 0), xy[batch])
            if hit.any():
                visible = np.union1d(visible, batch[hit][:1])
                break
            first, size = first + size, min(4 * size, 256)
    return visible, d[visible]


def graph_path(
    edges: Edges,
    nodes_xy: NDArray[np.float64],
    start: NDArray[np.float64],
    goal: NDArray[np.float64],
    links: tuple[tuple[NDArray[np.intp], NDArray[np.float64]], ...],
    direct: bool,
) -> NDArray[np.float64] | None:
    """Dijkstra from start to goal on the edges plus the start/goal links; None if apart.

    ``edges`` are undirected (each once); start and goal become nodes ``n`` and ``n + 1``.
    """
    n = nodes_xy.shape[0]
    s_idx, g_idx = n, n + 1
    src, dst, w = edges
    rows: list[NDArray[np.intp]] = [src]
    cols: list[NDArray[np.intp]] = [dst]
    vals: list[NDArray[np.float64]] = [w]
    for end, (idx, dist) in zip((s_idx, g_idx), links, strict=True):
        rows.append(np.full(idx.size, end))
        cols.append(idx)
        vals.append(dist)
    if direct:
        rows.append(np.array([s_idx]))
        cols.append(np.array([g_idx]))
        vals.append(np.array([float(np.linalg.norm(goal - start))]))
    r, c, v = np.concatenate(rows), np.concatenate(cols), np.concatenate(vals)
    if r.size <= _SMALL_GRAPH_EDGES:
        graph, directed = _symmetric_csr(r, c, v, n + 2), True
    else:  # scipy's linear-time build of one direction; Dijkstra then reads it both ways
        graph, directed = sparse.csr_matrix((v, (r, c)), shape=(n + 2, n + 2)), False
    # Dijkstra settles nodes in order of distance: a bound on the path length lets it stop early;
    # if the goal lies beyond the bound, search again without it.
    bound = 3.0 * float(np.linalg.norm(goal - start)) + 2.0 * CONNECT_RADIUS
    dist, pred = dijkstra(
        graph, directed=directed, indices=s_idx, return_predecessors=True, limit=bound
    )
    if not np.isfinite(dist[g_idx]):
        dist, pred = dijkstra(graph, directed=directed, indices=s_idx, return_predecessors=True)
    if not np.isfinite(dist[g_idx]):
        return None
    chain = [g_idx]
    while chain[-1] != s_idx:
        chain.append(int(pred[chain[-1]]))
    chain.reverse()
    inner = [nodes_xy[i] for i in chain[1:-1]]
    return np.array([start, *inner, goal])


#: Up to this many edges the graph is built in both directions by a sort (fast on small graphs).
_SMALL_GRAPH_EDGES = 100_000


def _symmetric_csr(
    rows: NDArray[np.intp], cols: NDArray[np.intp], weights: NDArray[np.float64], n: int
) -> sparse.csr_matrix:
    """The ``n x n`` CSR matrix with both ``(rows, cols)`` and ``(cols, rows)`` set to the weights
    (pairs are distinct; built directly, without scipy's sum of duplicates)."""
    r = np.concatenate([rows, cols])
    c = np.concatenate([cols, rows])
    order = np.argsort(r, kind="stable")
    indptr = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(np.bincount(r, minlength=n), out=indptr[1:])
    return sparse.csr_matrix((np.concatenate([weights, weights])[order], c[order], indptr), (n, n))


def connected_in_free_space(
    space: FreeSpace, start: NDArray[np.float64], goal: NDArray[np.float64]
) -> bool:
    """Whether start and goal are joined through the whole free grid (for PRM's status)."""
    edges, cells = grid_edges(space.free, space)
    xy = space.nodes(cells)
    lattice = stride_mask(cells, space.grid.cell)
    everything = np.ones(cells.shape[0], dtype=bool)
    from_start, to_goal, direct = connections(start, goal, xy, space, lattice, everything)
    return graph_path(edges, xy, start, goal, (from_start, to_goal), direct) is not None


def stride_mask(cells: NDArray[np.intp], cell: float) -> NDArray[np.bool_]:
    """A fixed sub-lattice of about 1 cm spacing: the roadmap cells start and goal may link to."""
    stride = max(1, round(LINK_LATTICE / cell))
    return np.asarray((cells[:, 0] % stride == 0) & (cells[:, 1] % stride == 0))


#: ``blocked(a, b)``: which segments ``a_k -> b_k`` (``(E, 2)`` each) a search may not use.
Blocker = Callable[[NDArray[np.float64], NDArray[np.float64]], NDArray[np.bool_]]


@dataclass(frozen=True)
class RoadmapGraph:
    """A grid roadmap's edges and the links of start and goal to it, built once, searched often."""

    edges: Edges
    xy: NDArray[np.float64]
    start: NDArray[np.float64]
    goal: NDArray[np.float64]
    links: tuple[Link, Link]
    direct: bool

    @classmethod
    def build(
        cls,
        space: FreeSpace,
        roadmap: NDArray[np.bool_],
        anchor: NDArray[np.bool_],
        start: NDArray[np.float64],
        goal: NDArray[np.float64],
    ) -> RoadmapGraph:
        edges, cells = grid_edges(roadmap, space)
        xy = space.nodes(cells)
        lattice = stride_mask(cells, space.grid.cell)
        # Links to the skeleton (``anchor``) do not depend on alpha, so a larger roadmap only
        # ever adds edges and the graph distance cannot grow with alpha.
        on_anchor = anchor[cells[:, 0], cells[:, 1]]
        from_start, to_goal, direct = connections(start, goal, xy, space, lattice, on_anchor)
        return cls(edges, xy, start, goal, (from_start, to_goal), direct)

    def path(self, *, blocked: Blocker | None = None) -> NDArray[np.float64] | None:
        """The shortest path from start to goal, or None if they are apart; ``blocked`` removes
        edges and links (e.g. those crossing a ray, to keep a path in a class)."""
        edges, links, direct = self.edges, self.links, self.direct
        if blocked is not None:
            src, dst, w = edges
            keep = ~blocked(self.xy[src], self.xy[dst])
            edges = (src[keep], dst[keep], w[keep])
            kept = []
            for (idx, dist), end in zip(links, (self.start, self.goal), strict=True):
                ok = ~blocked(np.repeat(end[None], idx.size, 0), self.xy[idx])
                kept.append((idx[ok], dist[ok]))
            links = (kept[0], kept[1])
            direct = direct and not bool(blocked(self.start[None], self.goal[None])[0])
        return graph_path(edges, self.xy, self.start, self.goal, links, direct)


def roadmap_path(
    space: FreeSpace,
    roadmap: NDArray[np.bool_],
    anchor: NDArray[np.bool_],
    start: NDArray[np.float64],
    goal: NDArray[np.float64],
) -> NDArray[np.float64] | None:
    """The shortest path from start to goal on a grid roadmap, or None if they are apart."""
    return RoadmapGraph.build(space, roadmap, anchor, start, goal).path()
