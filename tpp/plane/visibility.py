"""The exact Euclidean shortest path of a scenario: the reference for benchmarks and tests.

The free region (map rectangle, reach annulus, obstacles grown by the safety margin) is built with
shapely, arcs as fine polygons; the shortest path is then exact on that polygonal region: Dijkstra
on its visibility graph (start, goal and the region's vertices; an edge wherever the segment lies
in the closed region, tested by GEOS). The grown obstacles have their vertices on the true arcs
(64 per circle), so they are a hair smaller than the true ones and the optimum is a hair shorter
(< 0.1 %): ratios against it are pessimistic for the planners, never flattering.
"""

from __future__ import annotations

import math

import numpy as np
import shapely
from shapely.geometry.polygon import orient

from scara import Scara
from tpp.problem.scenario import Circle, Polygon, Rectangle, Scenario

QUAD_SEGS = 16  # segments per quarter circle


def free_region(scenario: Scenario, robot: Scara) -> shapely.Polygon:
    """The free region as polygons (the piece holding the start)."""
    ox, oy = scenario.map.origin
    w, h = scenario.map.size
    region = shapely.box(ox, oy, ox + w, oy + h)
    base = shapely.Point(0.0, 0.0)
    region = region.intersection(base.buffer(robot.r_max_m, quad_segs=QUAD_SEGS))
    region = region.difference(base.buffer(robot.r_min_m, quad_segs=QUAD_SEGS))
    grown = []
    m = scenario.safety_margin_m
    for o in scenario.obstacles:
        if isinstance(o, Circle):
            grown.append(shapely.Point(o.center).buffer(o.radius_m + m, quad_segs=QUAD_SEGS))
        elif isinstance(o, Rectangle | Polygon):
            grown.append(shapely.Polygon(o.vertices()).buffer(m, quad_segs=QUAD_SEGS))
    if grown:
        region = region.difference(shapely.union_all(grown))
    start = shapely.Point(scenario.start)
    parts = list(shapely.get_parts(region))
    part = min(parts, key=lambda p: p.distance(start))
    return orient(part, sign=1.0)


def _convex_vertices(ring: np.ndarray, hole: bool) -> np.ndarray:
    """Vertices where a taut path can bend: convex corners of holes, reflex of the boundary."""
    prev = np.roll(ring, 1, axis=0)
    nxt = np.roll(ring, -1, axis=0)
    cross = (ring[:, 0] - prev[:, 0]) * (nxt[:, 1] - ring[:, 1]) - (ring[:, 1] - prev[:, 1]) * (
        nxt[:, 0] - ring[:, 0]
    )
    # Exterior is counter-clockwise, holes clockwise (orient sign=1): a bend of the free region's
    # boundary to the right (cross < 0) is a reflex corner of the free region.
    del hole
    return ring[cross < 0]


def shortest_path(scenario: Scenario, robot: Scara | None = None) -> tuple[float, np.ndarray]:
    """Return the length [m] and the vertices of the Euclidean shortest path."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import dijkstra

    robot = robot or Scara()
    poly = free_region(scenario, robot)
    shapely.prepare(poly)
    rings = [np.asarray(poly.exterior.coords)[:-1]] + [
        np.asarray(r.coords)[:-1] for r in poly.interiors
    ]
    corners = [_convex_vertices(r, i > 0) for i, r in enumerate(rings)]
    nodes = np.vstack([np.asarray(scenario.start), np.asarray(scenario.goal), *corners])
    n = nodes.shape[0]
    i, j = np.triu_indices(n, k=1)
    lines = shapely.linestrings(np.stack([nodes[i], nodes[j]], axis=1))
    # A hair of tolerance: segments along the region's own edges must count as inside.
    visible = shapely.covers(poly.buffer(1e-9, quad_segs=1), lines)
    w = np.linalg.norm(nodes[i] - nodes[j], axis=1)
    graph = coo_matrix((w[visible], (i[visible], j[visible])), shape=(n, n)).tocsr()
    dist, pred = dijkstra(graph, directed=False, indices=0, return_predecessors=True)
    if not math.isfinite(dist[1]):
        raise RuntimeError(f"no Euclidean path in scenario {scenario.name!r}")
    chain = [1]
    while chain[-1] != 0:
        chain.append(int(pred[chain[-1]]))
    return float(dist[1]), nodes[chain[::-1]]
