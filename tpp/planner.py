"""Plan a path for the SCARA's tool point with TPP, TPP* or PRM.

Pipeline: ``Scenario -> FreeSpace -> roadmap -> graph (start and goal joined by free segments)
-> Dijkstra (scipy.sparse.csgraph) -> waypoints``. ``PlanResult.points`` holds, by default, the
shortcut waypoints (``waypoints="shortcut"``: fewest free segments along the roadmap path, then
pulled taut); ``waypoints="paper"`` gives the paper's points (roadmap nodes joined within a
neighbour radius, ~13 points for ~43 cm); ``waypoints="raw"`` the roadmap path itself.
"""

from __future__ import annotations

import enum
import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy import sparse
from scipy.sparse.csgraph import dijkstra
from scipy.spatial import cKDTree

from scara import Scara
from tpp.errors import NoPathError
from tpp.freespace import FreeSpace, free_space
from tpp.geometry import ObstacleField
from tpp.roadmap import Edges, grid_edges, skeleton_roadmap, tpp_roadmap
from tpp.scenario import Scenario
from tpp.waypoints import paper_waypoints, path_length, shortcut, tighten

__all__ = [
    "DEFAULT_ALPHA",
    "Method",
    "PlanResult",
    "PlanStatus",
    "PrmFailedError",
    "Waypoints",
    "plan",
    "plan_path",
]

#: Default TPP relaxation (cells; see :mod:`tpp.roadmap`).
DEFAULT_ALPHA = 4.0
#: Radius within which start and goal are joined to roadmap cells [m].
CONNECT_RADIUS_M = 0.10
#: Spacing of the roadmap cells that start and goal link to [m] (tightening does the rest).
LINK_LATTICE_M = 0.01
#: PRM defaults: samples and neighbour radius [m] (the notes' baseline).
PRM_SAMPLES = 500
PRM_RADIUS_M = 0.10


class Method(enum.StrEnum):
    TPP = "tpp"
    TPP_STAR = "tpp-star"
    PRM = "prm"


class Waypoints(enum.StrEnum):
    """What ``PlanResult.points`` holds (module docstring)."""

    SHORTCUT = "shortcut"  # fewest free segments along the roadmap path, pulled taut
    PAPER = "paper"  # the paper's points: roadmap nodes joined within a neighbour radius
    RAW = "raw"  # the roadmap path itself


class PlanStatus(enum.StrEnum):
    OK = "ok"
    NO_PATH = "no_path"  # start and goal are not connected in the free space
    PRM_FAILED = "prm_failed"  # connected, but the samples did not connect them


class PrmFailedError(NoPathError):
    """PRM's samples did not connect start and goal (a path may exist)."""


@dataclass(frozen=True)
class PlanResult:
    """A planned path and what produced it.

    Attributes
    ----------
    points : (N, 2) ndarray
        Waypoints [m], first = start, last = goal; the polyline is free (exact geometry).
    length : float
        Polyline length [m].
    raw_points : (M, 2) ndarray
        The graph path before waypoint selection [m].
    roadmap : (rows, cols) ndarray of bool or None
        The grid roadmap (TPP, TPP*); None for PRM.
    prm_nodes : (K, 2) ndarray or None
        PRM samples (start and goal last) [m].
    prm_edges : (E, 2) ndarray of int or None
        PRM edges as node index pairs.
    """

    status: PlanStatus
    method: Method
    alpha: float | None
    seed: int | None
    waypoints: Waypoints
    points: NDArray[np.float64]
    length: float
    raw_points: NDArray[np.float64]
    compute_time_s: float
    space: FreeSpace = field(repr=False)
    roadmap: NDArray[np.bool_] | None = field(default=None, repr=False)
    prm_nodes: NDArray[np.float64] | None = field(default=None, repr=False)
    prm_edges: NDArray[np.intp] | None = field(default=None, repr=False)
    message: str = ""

    @property
    def ok(self) -> bool:
        return self.status is PlanStatus.OK

    def parameters(self) -> dict[str, Any]:
        """The ``parameters`` block of the result file."""
        out: dict[str, Any] = {"waypoints": self.waypoints.value}
        if self.method is Method.TPP:
            out["alpha"] = self.alpha
        if self.method is Method.PRM:
            out.update(seed=self.seed, samples=PRM_SAMPLES, radius_m=PRM_RADIUS_M)
        return out


Link = tuple[NDArray[np.intp], NDArray[np.float64]]


def _connections(
    start: NDArray[np.float64],
    goal: NDArray[np.float64],
    xy: NDArray[np.float64],
    space: FreeSpace,
    lattice: NDArray[np.bool_],
    anchor: NDArray[np.bool_],
) -> tuple[Link, Link, bool]:
    """Roadmap nodes that start and goal are joined to by free segments, with the lengths, and
    whether the straight segment from start to goal is free.

    All lattice nodes within ``CONNECT_RADIUS_M`` that an end sees; if none of them is an
    ``anchor`` node, also the nearest visible anchor node however far. The anchor links do not
    depend on what else the roadmap holds. The segments are checked in one batch.
    """
    ends = (start, goal)
    dists = [np.linalg.norm(xy - p, axis=1) for p in ends]
    near = [np.nonzero((d <= CONNECT_RADIUS_M) & lattice)[0] for d in dists]
    a = np.vstack(
        [np.repeat(start[None], near[0].size, 0), np.repeat(goal[None], near[1].size, 0), start]
    )
    b = np.vstack([xy[near[0]], xy[near[1]], goal])
    ok = space.checker.segments_free(a, b)
    seen = (near[0][ok[: near[0].size]], near[1][ok[near[0].size : -1]])
    links = []
    for p, d, visible in zip(ends, dists, seen, strict=True):
        if not anchor[visible].any():
            candidates = np.nonzero(anchor)[0]
            order = candidates[np.argsort(d[candidates], kind="stable")]
            for first in range(0, order.size, 256):
                batch = order[first : first + 256]
                hit = space.checker.segments_free(np.repeat(p[None], batch.size, 0), xy[batch])
                if hit.any():
                    visible = np.union1d(visible, batch[hit][:1])
                    break
        links.append((visible, d[visible]))
    return links[0], links[1], bool(ok[-1])


def _graph_path(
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
    bound = 3.0 * float(np.linalg.norm(goal - start)) + 2.0 * CONNECT_RADIUS_M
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


def _connected_in_free_space(
    space: FreeSpace, start: NDArray[np.float64], goal: NDArray[np.float64]
) -> bool:
    """Whether start and goal are joined through the whole free grid (for PRM's status)."""
    edges, cells = grid_edges(space.free, space)
    xy = space.nodes(cells)
    lattice = _stride_mask(cells, space.grid.resolution_m)
    everything = np.ones(cells.shape[0], dtype=bool)
    from_start, to_goal, direct = _connections(start, goal, xy, space, lattice, everything)
    return _graph_path(edges, xy, start, goal, (from_start, to_goal), direct) is not None


def _stride_mask(cells: NDArray[np.intp], resolution_m: float) -> NDArray[np.bool_]:
    """A fixed sub-lattice of about 1 cm spacing: the roadmap cells start and goal may link to."""
    stride = max(1, round(LINK_LATTICE_M / resolution_m))
    return np.asarray((cells[:, 0] % stride == 0) & (cells[:, 1] % stride == 0))


def _roadmap_path(
    space: FreeSpace,
    roadmap: NDArray[np.bool_],
    anchor: NDArray[np.bool_],
    start: NDArray[np.float64],
    goal: NDArray[np.float64],
) -> NDArray[np.float64] | None:
    edges, cells = grid_edges(roadmap, space)
    xy = space.nodes(cells)
    lattice = _stride_mask(cells, space.grid.resolution_m)
    # Links to the skeleton (``anchor``) do not depend on alpha, so a larger roadmap only ever
    # adds edges and the graph distance cannot grow with alpha.
    on_anchor = anchor[cells[:, 0], cells[:, 1]]
    from_start, to_goal, direct = _connections(start, goal, xy, space, lattice, on_anchor)
    return _graph_path(edges, xy, start, goal, (from_start, to_goal), direct)


def _prm(
    space: FreeSpace,
    start: NDArray[np.float64],
    goal: NDArray[np.float64],
    rng: np.random.Generator,
) -> tuple[NDArray[np.float64] | None, NDArray[np.float64], NDArray[np.intp]]:
    lo = np.asarray(space.grid.origin)
    hi = lo + np.asarray(space.grid.size)
    samples = rng.uniform(lo, hi, size=(PRM_SAMPLES, 2))
    nodes = np.vstack([samples[space.checker.points_free(samples)], start, goal])
    pairs = cKDTree(nodes).query_pairs(PRM_RADIUS_M, output_type="ndarray")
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


def plan_path(
    scenario: Scenario,
    method: Method | str = Method.TPP,
    *,
    alpha: float = DEFAULT_ALPHA,
    seed: int = 0,
    waypoints: Waypoints | str = Waypoints.SHORTCUT,
    robot: Scara | None = None,
    space: FreeSpace | None = None,
    field: ObstacleField | None = None,
) -> PlanResult:
    """Plan and return a :class:`PlanResult` whose ``status`` says whether it worked.

    Parameters
    ----------
    scenario : Scenario
    method : {"tpp", "tpp-star", "prm"}
    alpha : float, keyword-only
        TPP relaxation (>= 0); ignored by the other methods.
    seed : int, keyword-only
        PRM's random seed; ignored by the other methods.
    waypoints : Waypoints or its value, keyword-only
        What ``points`` holds (module docstring).
    robot : Scara, optional
    space : FreeSpace, optional
        A precomputed ``free_space(scenario, robot)`` (its time is then not counted).
    """
    method = Method(method)
    if waypoints not in tuple(Waypoints):
        choices = ", ".join(w.value for w in Waypoints)
        raise ValueError(f"waypoints must be one of {choices}, got {waypoints!r}")
    waypoints = Waypoints(waypoints)
    if method is Method.TPP and not (alpha >= 0 and math.isfinite(alpha)):
        raise ValueError(f"alpha must be a finite number >= 0, got {alpha!r}")
    t0 = time.perf_counter()
    robot = robot or Scara()
    space = space or free_space(scenario, robot, field=field)
    start = np.asarray(scenario.start, dtype=float)
    goal = np.asarray(scenario.goal, dtype=float)
    roadmap = None
    prm_nodes = prm_edges = None
    if method is Method.PRM:
        raw, prm_nodes, prm_edges = _prm(space, start, goal, np.random.default_rng(seed))
    else:
        skeleton = skeleton_roadmap(space)
        roadmap = (
            skeleton if method is Method.TPP_STAR else tpp_roadmap(space, alpha, skeleton=skeleton)
        )
        raw = _roadmap_path(space, roadmap, skeleton, start, goal)
    common: dict[str, Any] = dict(
        method=method,
        alpha=alpha if method is Method.TPP else None,
        seed=seed if method is Method.PRM else None,
        waypoints=waypoints,
        space=space,
        roadmap=roadmap,
        prm_nodes=prm_nodes,
        prm_edges=prm_edges,
    )
    if raw is None:
        if method is Method.PRM and _connected_in_free_space(space, start, goal):
            status, msg = (
                PlanStatus.PRM_FAILED,
                (
                    f"prm did not connect start and goal with {PRM_SAMPLES} samples "
                    f"(radius {PRM_RADIUS_M} m, seed {seed}); a path exists"
                ),
            )
        else:
            status, msg = PlanStatus.NO_PATH, "start and goal are not connected in the free space"
        empty = np.zeros((0, 2))
        return PlanResult(
            status=status,
            points=empty,
            length=math.inf,
            raw_points=empty,
            compute_time_s=time.perf_counter() - t0,
            message=msg,
            **common,
        )
    if waypoints is Waypoints.SHORTCUT:
        points = tighten(shortcut(raw, space.checker), space.checker)
    elif waypoints is Waypoints.PAPER:
        points = paper_waypoints(raw, space.checker)
    else:
        points = raw
    return PlanResult(
        status=PlanStatus.OK,
        points=points,
        length=path_length(points),
        raw_points=raw,
        compute_time_s=time.perf_counter() - t0,
        **common,
    )


def plan(
    scenario: Scenario,
    method: Method | str = Method.TPP,
    *,
    alpha: float = DEFAULT_ALPHA,
    seed: int = 0,
    waypoints: Waypoints | str = Waypoints.SHORTCUT,
    robot: Scara | None = None,
) -> PlanResult:
    """Plan a path (no trajectory optimisation); raise :class:`NoPathError` if there is none.

    Raises
    ------
    NoPathError
        Start and goal are not connected (``PrmFailedError`` when only PRM failed).
    ValueError
        Bad ``method``, ``alpha`` or ``waypoints``.
    """
    result = plan_path(scenario, method, alpha=alpha, seed=seed, waypoints=waypoints, robot=robot)
    if result.status is PlanStatus.PRM_FAILED:
        raise PrmFailedError(result.message)
    if result.status is PlanStatus.NO_PATH:
        raise NoPathError(result.message)
    return result
