"""Paths in distinct homotopy classes: search on the skeleton, then pulled taut in their class.

The skeleton of the free cells (TPP*'s roadmap) is a retract of the free space: every class of
paths has a representative on it, and it has few junctions. Its chains of two-neighbour cells are
contracted into edges between junctions (each edge carries its length and its ray crossings,
:meth:`tpp.core.homotopy.Holes.crossings`), start and goal are joined to it as for planning
(:func:`tpp.core.graph.connections`), and an A* search runs over states ``(junction, crossing
counts)`` (Bhattacharya et al. 2012's H-augmented graph) with the straight-line distance to the goal
as its heuristic. Goal states come out in order of their graph length, one per class; a state whose
path has turned a full circle around a hole is never expanded, which keeps loops out. Each class's
skeleton path fixes the class's ray crossings; the class's path is then the shortest path on the
TPP roadmap with those crossings (:class:`_Lifted`: Dijkstra on the roadmap lifted to layers of
crossing counts), shortened by :func:`tpp.core.waypoints.shortcut` and
:func:`tpp.core.waypoints.tighten` with the holes as guard, so it stays in its class while it is
pulled taut (all classes in one batch), with one more round of tightening than the default path
gets. A class whose roadmap path is missing starts from its skeleton path instead, pulled taut round
after round (:func:`_taut`).
"""

from __future__ import annotations

import heapq
import itertools
import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray
from scipy.sparse import csgraph, csr_matrix

from tpp.core.graph import RoadmapGraph, connections, stride_mask
from tpp.core.homotopy import TWO_PI, Holes, Signature
from tpp.core.roadmap import grid_edges, skeleton_roadmap
from tpp.core.space import FreeSpace
from tpp.core.waypoints import path_length, shortcut, shortcut_many, tighten, tighten_many

__all__ = ["ClassPath", "class_paths", "skeleton_classes"]

Array = NDArray[np.float64]
#: A skeleton path starts farther from taut than a TPP roadmap path (the skeleton keeps away
#: from the obstacles): it is tightened and shortcut again, up to this many times, until a round
#: gains less than ``TAUT_GAIN`` of its length.
TAUT_ROUNDS = 6
TAUT_GAIN = 1e-4
#: Corners turning by less are not cut: a polygon hugging an arc then has corners of about this
#: turn, and is longer than the arc by about turn^2 / 24 of it (0.1 %).
TAUT_MIN_TURN_RAD = 0.15
#: Rounds of tightening for a TPP roadmap path of another class than the default's.
ROADMAP_ROUNDS = 3
#: Candidates per shortcut step while pulling taut (see :func:`tpp.core.waypoints.shortcut`).
TAUT_WINDOW = 24
#: A cap on the search's expanded states (never reached on 60 x 60 maps; bounds pathological ones).
MAX_EXPANSIONS = 200_000
#: A cap on the layers of the lifted roadmap (:class:`_Lifted`); a class needing more is
#: pulled taut from its skeleton path instead.
MAX_LAYERS = 64


@dataclass(frozen=True)
class ClassPath:
    """A path from start to goal in one homotopy class.

    Attributes
    ----------
    points : (N, 2) ndarray
        Waypoints [m]; the polyline is free.
    length : float
        [m]
    signature : Signature
    raw_points : (M, 2) ndarray
        The roadmap path it was made from [m].
    """

    points: Array
    length: float
    signature: Signature
    raw_points: Array = field(repr=False)


@dataclass(frozen=True)
class _Chain:
    """An edge of the contracted graph: a chain of roadmap nodes from ``a`` to ``b``."""

    a: int
    b: int
    length: float
    counts: tuple[int, ...]  # net ray crossings from a to b
    nodes: tuple[int, ...]  # roadmap nodes, a first and b last


def _graph(
    space: FreeSpace, mask: NDArray[np.bool_], start: Array, goal: Array, holes: Holes
) -> tuple[Array, list[tuple[int, int, float]], int, int]:
    """The roadmap's nodes (start and goal appended) and its undirected edges with lengths."""
    (src, dst, w), cells = grid_edges(mask, space)
    xy = space.nodes(cells)
    n = xy.shape[0]
    lattice = stride_mask(cells, space.grid.cell)
    (si, sd), (gi, gd), direct = connections(
        start, goal, xy, space, lattice, np.ones(n, dtype=bool)
    )
    edges = list(zip(src.tolist(), dst.tolist(), w.tolist(), strict=True))
    edges += [(n, int(i), float(d)) for i, d in zip(si, sd, strict=True)]
    edges += [(n + 1, int(i), float(d)) for i, d in zip(gi, gd, strict=True)]
    if direct:
        edges.append((n, n + 1, float(np.linalg.norm(goal - start))))
    return np.vstack([xy, start, goal]), edges, n, n + 1


def _contract(
    nodes: Array, edges: list[tuple[int, int, float]], keep: set[int], holes: Holes
) -> list[_Chain]:
    """Contract chains of two-neighbour nodes into :class:`_Chain` edges between junctions."""
    e = np.asarray([(a, b) for a, b, _ in edges], dtype=np.intp).reshape(-1, 2)
    cross = holes.crossings(nodes[e[:, 0]], nodes[e[:, 1]]).astype(np.int64)
    adjacent: list[list[tuple[int, int]]] = [[] for _ in range(nodes.shape[0])]
    for k, (a, b, _) in enumerate(edges):
        adjacent[a].append((b, k))
        adjacent[b].append((a, k))
    key = {v for v, nb in enumerate(adjacent) if len(nb) != 2 and nb} | keep
    used = np.zeros(len(edges), dtype=bool)
    chains: list[_Chain] = []

    def walk(u: int, v: int, k: int) -> None:
        path, length, counts = [u, v], edges[k][2], np.zeros(len(holes), dtype=np.int64)
        counts += cross[k] if edges[k][0] == u else -cross[k]
        used[k] = True
        prev, cur = u, v
        while cur not in key:
            (n1, k1), (n2, k2) = adjacent[cur]
            nxt, kk = (n2, k2) if k1 == k or used[k1] else (n1, k1)
            if used[kk]:  # a closed loop back to its first node
                break
            used[kk] = True
            counts += cross[kk] if edges[kk][0] == cur else -cross[kk]
            length += edges[kk][2]
            prev, cur, k = cur, nxt, kk
            path.append(cur)
        del prev
        chains.append(_Chain(u, cur, length, tuple(int(c) for c in counts), tuple(path)))

    for u in sorted(key):
        for v, k in adjacent[u]:
            if not used[k]:
                walk(u, v, k)
    for k in np.nonzero(~used)[0].tolist():  # cycles with no junction on them: make one
        if not used[k]:
            a, b, _ = edges[int(k)]
            key.add(a)
            walk(a, b, int(k))
    return chains


def skeleton_classes(
    space: FreeSpace,
    holes: Holes,
    *,
    count: int,
    accept: Callable[[Signature], bool] | None = None,
    skeleton: NDArray[np.bool_] | None = None,
) -> list[tuple[Array, Signature]]:
    """Up to ``count`` skeleton paths from start to goal in distinct accepted classes, shortest
    first (module docstring); each is ``(points (M, 2), signature)``. ``skeleton``: the free
    space's skeleton when the caller has it (:func:`tpp.core.roadmap.skeleton_roadmap`)."""
    start, goal = holes.start, holes.goal
    mask = skeleton if skeleton is not None else skeleton_roadmap(space)
    nodes, edges, s, g = _graph(space, mask, start, goal, holes)
    chains = _contract(nodes, edges, {s, g}, holes)
    out_edges: dict[int, list[tuple[int, int, int]]] = {}
    for c, ch in enumerate(chains):
        out_edges.setdefault(ch.a, []).append((ch.b, c, +1))
        out_edges.setdefault(ch.b, []).append((ch.a, c, -1))
    # Plain Python in the loop: per state the work is a handful of additions (numpy per edge
    # would cost more than the search).
    phi = holes.cut_angles(nodes)  # (N, H)
    rel = (phi - phi[s]).tolist()  # phi_h(v) - phi_h(start)
    zero = (0,) * len(holes)
    heuristic = np.linalg.norm(nodes - goal, axis=1).tolist()
    best: dict[tuple[int, tuple[int, ...]], float] = {(s, zero): 0.0}
    parent: dict[tuple[int, tuple[int, ...]], tuple[tuple[int, tuple[int, ...]], int, int]] = {}
    tie = itertools.count()
    heap = [(heuristic[s], 0.0, next(tie), s, zero)]
    found: list[tuple[Array, Signature]] = []
    seen: set[Signature] = set()
    closed: set[tuple[int, tuple[int, ...]]] = set()
    while heap and len(found) < count and len(closed) < MAX_EXPANSIONS:
        _, dist, _, v, cnt = heapq.heappop(heap)
        state = (v, cnt)
        if state in closed:
            continue
        closed.add(state)
        if v == g:
            sig = holes.signature_of_angles(
                [r + TWO_PI * c for r, c in zip(rel[g], cnt, strict=True)]
            )
            if sig not in seen and (accept is None or accept(sig)):
                seen.add(sig)
                found.append((_points(state, parent, chains, nodes), sig))
            continue
        for w, c, sense in out_edges.get(v, ()):
            ch = chains[c]
            new = tuple(a + sense * b for a, b in zip(cnt, ch.counts, strict=True))
            # A full turn around a hole is a loop: kept out.
            if any(abs(r + TWO_PI * k) >= TWO_PI for r, k in zip(rel[w], new, strict=True)):
                continue
            d = dist + ch.length
            nxt = (w, new)
            if d < best.get(nxt, math.inf) - 1e-15:
                best[nxt] = d
                parent[nxt] = (state, c, sense)
                heapq.heappush(heap, (d + heuristic[w], d, next(tie), w, new))
    return found


def _points(
    state: tuple[int, tuple[int, ...]],
    parent: dict[tuple[int, tuple[int, ...]], tuple[tuple[int, tuple[int, ...]], int, int]],
    chains: list[_Chain],
    nodes: Array,
) -> Array:
    """The roadmap polyline of the search path that ends in ``state``."""
    pieces: list[tuple[int, ...]] = []
    while state in parent:
        state, c, sense = parent[state]
        pieces.append(chains[c].nodes if sense > 0 else chains[c].nodes[::-1])
    order: list[int] = []
    for piece in reversed(pieces):
        order.extend(piece if not order else piece[1:])
    return nodes[np.asarray(order, dtype=np.intp)]


class _Lifted:
    """A roadmap graph lifted to layers of net ray crossings, for the shortest roadmap path of a
    given class (the H-augmented graph of :func:`skeleton_classes`, here on the whole roadmap and
    searched by scipy).

    A node of the lifted graph is a roadmap node with the crossing counts so far; an edge adds
    its crossings. Edges that cross no ray (most) stay in their layer and are replicated as one
    block per layer; the few that cross one join two layers. The edges and their crossings are
    measured once per scenario; each class only builds its layers and searches them.
    """

    def __init__(self, graph: RoadmapGraph, holes: Holes) -> None:
        n = graph.xy.shape[0]
        self.size = n + 2  # start and goal are nodes n and n + 1
        self.xy = np.vstack([graph.xy, graph.start, graph.goal])
        src, dst, w = graph.edges
        (si, sd), (gi, gd) = graph.links
        a = np.concatenate([src, np.full(si.size, n), np.full(gi.size, n + 1)])
        b = np.concatenate([dst, si, gi])
        length = np.concatenate([w, sd, gd])
        if graph.direct:
            a, b = np.append(a, n), np.append(b, n + 1)
            length = np.append(length, float(np.linalg.norm(graph.goal - graph.start)))
        cross = holes.crossings(self.xy[a], self.xy[b]).astype(np.int64)  # (E, H), a -> b
        u, v = np.concatenate([a, b]), np.concatenate([b, a])
        d, wt = np.concatenate([cross, -cross]), np.concatenate([length, length])
        level = ~np.any(d != 0, axis=1)
        self.level = csr_matrix((wt[level], (u[level], v[level])), shape=(self.size, self.size))
        self.steps = (u[~level], v[~level], d[~level], wt[~level])
        self.holes = holes

    def path(self, skeleton_path: Array) -> Array | None:
        """The shortest roadmap path with the ray crossings of ``skeleton_path`` (hence of its
        class), or None when there is none or it needs more than ``MAX_LAYERS`` layers.

        The counts of a layer are kept within the range that the skeleton path's running counts
        (and 0) span, hole by hole, so the lifted graph holds a path of the class whenever the
        roadmap holds one that crosses the rays as the skeleton path does; the search stops at
        the skeleton path's length.
        """
        holes = self.holes
        running = np.cumsum(holes.crossings(skeleton_path[:-1], skeleton_path[1:]), axis=0)
        if running.size == 0:
            running = np.zeros((1, len(holes)), dtype=np.int64)
        target = running[-1]
        lo = np.minimum(running.min(axis=0), 0).astype(np.int64)
        hi = np.maximum(running.max(axis=0), 0).astype(np.int64)
        span = hi - lo + 1
        layers = int(np.prod(span))
        if layers > MAX_LAYERS:
            return None
        radix = np.concatenate([[1], np.cumprod(span)[:-1]]).astype(np.int64)
        counts = lo + (np.arange(layers)[:, None] // radix) % span  # (K, H)
        u, v, d, wt = self.steps
        new = counts[:, None, :] + d[None, :, :]  # (K, S, H)
        k, j = np.nonzero(np.all((new >= lo) & (new <= hi), axis=2))
        to = ((new[k, j] - lo) * radix).sum(axis=1)
        m = self.size
        total = m * layers
        level = self.level
        shift = np.arange(layers)
        blocks = csr_matrix(
            (
                np.tile(level.data, layers),
                (level.indices[None, :] + m * shift[:, None]).ravel(),
                np.append(
                    (level.indptr[:-1][None, :] + level.nnz * shift[:, None]).ravel(),
                    level.nnz * layers,
                ),
            ),
            shape=(total, total),
        )
        steps = csr_matrix((wt[j], (k * m + u[j], to * m + v[j])), shape=(total, total))
        lifted = blocks + steps
        source = int(((-lo) * radix).sum()) * m + m - 2
        sink = int(((target - lo) * radix).sum()) * m + m - 1
        bound = path_length(skeleton_path) * (1.0 + 1e-9) + 1e-9
        dist, pred = csgraph.dijkstra(lifted, indices=source, return_predecessors=True, limit=bound)
        if not np.isfinite(dist[sink]):
            return None
        chain = [sink]
        while chain[-1] != source:
            chain.append(int(pred[chain[-1]]))
        return self.xy[np.asarray(chain[::-1]) % m]


def _pull_taut(raws: list[Array], space: FreeSpace, holes: Holes) -> list[Array]:
    """Pull TPP roadmap paths taut, each in its class: as the default path, with one more
    round of tightening (all paths in one batch)."""
    checker = space.checker
    points = shortcut_many(raws, checker, guard=holes, window=TAUT_WINDOW)
    return tighten_many(
        points, checker, rounds=ROADMAP_ROUNDS, guard=holes, min_turn_rad=TAUT_MIN_TURN_RAD
    )


def _taut(raw: Array, space: FreeSpace, holes: Holes) -> Array:
    """Pull a skeleton path taut in its class: rounds of tightening (two slides per cut), each
    followed by a shortcut that drops the vertices the tightening made redundant."""
    checker = space.checker
    points = shortcut(raw, checker, guard=holes, window=TAUT_WINDOW)
    for _ in range(TAUT_ROUNDS):
        before = path_length(points)
        points = tighten(
            points, checker, rounds=1, passes=2, guard=holes, min_turn_rad=TAUT_MIN_TURN_RAD
        )
        points = shortcut(points, checker, guard=holes, window=TAUT_WINDOW)
        if path_length(points) > before * (1.0 - TAUT_GAIN):
            break
    return points


def _or(a: Array | None, b: Array) -> Array:
    return a if a is not None else b


def class_paths(
    space: FreeSpace,
    holes: Holes,
    *,
    count: int,
    accept: Callable[[Signature], bool] | None = None,
    taut: bool = True,
    graph: RoadmapGraph | None = None,
    skeleton: NDArray[np.bool_] | None = None,
    spare: int = 0,
) -> list[ClassPath]:
    """Up to ``count`` paths in distinct accepted classes, shortest first.

    Each class is found on the skeleton (:func:`skeleton_classes`; ``skeleton`` is the free
    space's skeleton when the caller has it). With ``graph`` (the roadmap TPP plans on, with
    start and goal joined), its path is the graph's shortest path with the skeleton path's ray
    crossings (:class:`_Lifted`), pulled taut in its class; when there is none, the skeleton
    path pulled taut in its class (:func:`_taut`). Without ``taut`` the path itself. With
    ``spare``, that many more classes are searched and the ones whose roadmap paths are the
    longest are dropped before pulling taut.
    """
    lifted = _Lifted(graph, holes) if graph is not None else None
    found = skeleton_classes(space, holes, count=count + spare, accept=accept, skeleton=skeleton)
    # Each class's roadmap path (or None); with a spare class, the longest is dropped before
    # the costly pulling taut (a roadmap path's length ranks it well among the classes).
    raws = [lifted.path(sp) if lifted is not None else None for sp, _ in found]
    if len(found) > count:
        keep = sorted(
            range(len(found)),
            key=lambda i: path_length(_or(raws[i], found[i][0])),
        )[:count]
        found = [found[i] for i in sorted(keep)]
        raws = [raws[i] for i in sorted(keep)]
    # Roadmap paths of their class are pulled taut together; the others (and any the pulling
    # took out of its class, which the guard prevents) start from the skeleton path.
    ready: dict[int, Array] = {}
    for i, raw in enumerate(raws):
        if raw is not None and holes.signature(raw) == found[i][1]:
            ready[i] = raw
    pulled = ready
    if taut and ready:
        pulled = dict(zip(ready, _pull_taut(list(ready.values()), space, holes), strict=True))
    out = []
    for i, (skeleton_path, sig) in enumerate(found):
        raw, points = raws[i], pulled.get(i)
        if points is None or raw is None or holes.signature(points) != sig:
            raw = skeleton_path
            points = _taut(raw, space, holes) if taut else raw
        if holes.signature(points) != sig:  # cannot happen with the guard; never trust it blindly
            raise RuntimeError(f"shortening changed the class {sig} of a path")
        out.append(ClassPath(points, path_length(points), sig, raw))
    out.sort(key=lambda p: p.length)
    return out
