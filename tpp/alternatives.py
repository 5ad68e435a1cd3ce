"""Paths in distinct homotopy classes: search on the skeleton, then pulled taut in their class.

The skeleton of the free cells (TPP*'s roadmap) is a retract of the free space: every class of
paths has a representative on it, and it has few junctions. Its chains of two-neighbour cells are
contracted into edges between junctions (each edge carries its length and its ray crossings,
:meth:`tpp.homotopy.Holes.crossings`), start and goal are joined to it as for planning
(:func:`tpp.graph.connections`), and an A* search runs over states ``(junction, crossing counts)``
(Bhattacharya et al. 2012's H-augmented graph) with the straight-line distance to the goal as its
heuristic. Goal states come out in order of their graph length, one per class; a state whose path
has turned a full circle around a hole is never expanded, which keeps loops out. Each class's
skeleton path is then shortened by :func:`tpp.waypoints.shortcut` and
:func:`tpp.waypoints.tighten` with the holes as guard, so it stays in its class while it is
pulled taut, round after round (:func:`_taut`), as far as the default path is.
"""

from __future__ import annotations

import heapq
import itertools
import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray
from scipy import ndimage

from tpp.freespace import FreeSpace
from tpp.graph import RoadmapGraph, connections, stride_mask
from tpp.homotopy import TWO_PI, Holes, Signature
from tpp.roadmap import grid_edges, skeleton_roadmap
from tpp.waypoints import path_length, shortcut, tighten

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
ROADMAP_ROUNDS = 4
#: Candidates per shortcut step while pulling taut (see :func:`tpp.waypoints.shortcut`).
TAUT_WINDOW = 24
#: A cap on the search's expanded states (never reached on 60 x 60 maps; bounds pathological ones).
MAX_EXPANSIONS = 200_000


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
    lattice = stride_mask(cells, space.grid.resolution_m)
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
) -> list[tuple[Array, Signature]]:
    """Up to ``count`` skeleton paths from start to goal in distinct accepted classes, shortest
    first (module docstring); each is ``(points (M, 2), signature)``."""
    start, goal = holes.start, holes.goal
    nodes, edges, s, g = _graph(space, skeleton_roadmap(space), start, goal, holes)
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


def _nearest_skeleton_cell(skeleton: NDArray[np.bool_]) -> NDArray[np.intp]:
    """For every cell the flat index of its nearest skeleton cell, ``(rows, cols)``."""
    if not skeleton.any():
        return np.full(skeleton.shape, -1, dtype=np.intp)
    index = ndimage.distance_transform_edt(~skeleton, return_distances=False, return_indices=True)
    return np.asarray(index[0] * skeleton.shape[1] + index[1], dtype=np.intp)


def _outside_tube(
    space: FreeSpace, nearest: NDArray[np.intp], skeleton_path: Array, holes: Holes
) -> Callable[[Array, Array], NDArray[np.bool_]]:
    """A blocker that keeps a search in the cells retracting onto ``skeleton_path``: the
    skeleton is a retract of the free space, so those cells form a tube around the path, and a
    path inside it is (almost always; the caller checks) in the skeleton path's class."""
    grid = space.grid
    on_path = np.zeros(nearest.size, dtype=bool)
    cells = grid.world_to_cell(skeleton_path[1:-1])
    on_path[grid.flat_index(cells)] = True
    tube = on_path[nearest.ravel()].reshape(nearest.shape) if nearest.size else on_path
    ends = np.stack([holes.start, holes.goal])

    def inside(p: Array) -> NDArray[np.bool_]:
        rc = grid.world_to_cell(p)
        ok = tube[rc[:, 0], rc[:, 1]]
        for end in ends:
            ok |= np.all(p == end, axis=1)
        return np.asarray(ok)

    def blocked(a: Array, b: Array) -> NDArray[np.bool_]:
        return ~(inside(a) & inside(b))

    return blocked


def _pull_taut(raw: Array, space: FreeSpace, holes: Holes) -> Array:
    """Pull a TPP roadmap path taut in its class: as the default path, with more rounds."""
    checker = space.checker
    points = shortcut(raw, checker, guard=holes)
    points = tighten(
        points, checker, rounds=ROADMAP_ROUNDS, guard=holes, min_turn_rad=TAUT_MIN_TURN_RAD
    )
    return shortcut(points, checker, guard=holes, window=TAUT_WINDOW)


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


def class_paths(
    space: FreeSpace,
    holes: Holes,
    *,
    count: int,
    accept: Callable[[Signature], bool] | None = None,
    taut: bool = True,
    roadmap: tuple[NDArray[np.bool_], NDArray[np.bool_]] | None = None,
) -> list[ClassPath]:
    """Up to ``count`` paths in distinct accepted classes, shortest first.

    Each class is found on the skeleton (:func:`skeleton_classes`). With ``roadmap`` (a grid
    roadmap and its skeleton, as TPP plans on), its path is the roadmap's shortest path with the
    rays the class need not cross blocked (:meth:`~tpp.homotopy.Holes.blocker`), shortened as the
    pulled taut in its class (:func:`_taut`); when that path is not of the class (or there is
    none), the skeleton path pulled taut in its class. Without ``taut`` the path itself.
    """
    out = []
    graph = None
    nearest = None
    if roadmap is not None:
        graph = RoadmapGraph.build(space, roadmap[0], roadmap[1], holes.start, holes.goal)
        nearest = _nearest_skeleton_cell(roadmap[1])
    for skeleton_path, sig in skeleton_classes(space, holes, count=count, accept=accept):
        raw = points = None
        if graph is not None and nearest is not None:
            tries = (holes.blocker(sig), _outside_tube(space, nearest, skeleton_path, holes))
            for blocked in tries:
                raw = graph.path(blocked=blocked)
                if raw is None or holes.signature(raw) != sig:
                    continue
                points = _pull_taut(raw, space, holes) if taut else raw
                if holes.signature(points) == sig:
                    break
                points = None
        if points is None or raw is None:
            raw = skeleton_path
            points = _taut(raw, space, holes) if taut else raw
        if holes.signature(points) != sig:  # cannot happen with the guard; never trust it blindly
            raise RuntimeError(f"shortening changed the class {sig} of a path")
        out.append(ClassPath(points, path_length(points), sig, raw))
    out.sort(key=lambda p: p.length)
    return out
