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
TPP roadmap with those crossings (:class:`tpp.core.lifted.Lifted`: Dijkstra on the roadmap lifted
to layers of crossing counts), shortened by :func:`tpp.core.waypoints.shortcut` and
:func:`tpp.core.waypoints.tighten` with the holes as guard, so it stays in its class while it is
pulled taut (all classes in one batch), with one more round of tightening than the default path
gets. A class whose roadmap path is missing starts from its skeleton path instead, pulled taut round
after round (:func:`_taut`).

Necks: a skeleton step that grazes an obstacle is no graph edge, so the skeleton is mended first
(:func:`tpp.core.necks.mend_skeleton`: a detour through free cells, or a bend point both cells
see), else the classes through a neck one or two cells wide are lost. A class (ray crossings at
the goal) can hold paths of several homotopy classes, e.g. the two ways to weave through a neck
between two holes; so a class's roadmap paths are the lifted one within the skeleton path's
layers and, when it winds another way (:func:`tpp.core.lifted.crossing_word`), one with a layer
more on each side; the skeleton path is pulled taut too when it winds another way than both, and
each class keeps its shortest. Paths a round of tightening still shortens by more than
``SETTLE_GAIN`` are pulled on (:func:`_settle`). :func:`closed_passages` names the holes a class
would pass between where the grid opens no passage, for messages.
"""

from __future__ import annotations

import heapq
import itertools
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.sparse import csgraph, csr_matrix

from tpp.core.graph import RoadmapGraph, connections, end_links, stride_mask
from tpp.core.homotopy import TWO_PI, Holes, Signature
from tpp.core.lifted import Lifted, crossing_word, roadmap_paths
from tpp.core.necks import Bend, mend_skeleton
from tpp.core.roadmap import grid_edges, skeleton_roadmap
from tpp.core.space import FreeSpace
from tpp.core.waypoints import path_length, shortcut, shortcut_many, tighten, tighten_many

__all__ = ["ClassPath", "class_paths", "closed_passages", "skeleton_classes"]

Array = NDArray[np.float64]
#: A skeleton path starts farther from taut than a TPP roadmap path (the skeleton keeps away
#: from the obstacles): it is tightened and shortcut again, up to this many times, until a round
#: gains less than ``TAUT_GAIN`` of its length.
TAUT_ROUNDS = 6
TAUT_GAIN = 1e-4
#: Corners turning by less are not cut: a polygon hugging an arc then has corners of about this
#: turn, and is longer than the arc by about turn^2 / 24 of it (0.1 %).
TAUT_MIN_TURN_RAD = 0.15
#: A pulled roadmap path that one more round shortens by more than this is pulled on
#: (:func:`_settle`).
SETTLE_GAIN = 1e-3
#: Rounds of tightening for a TPP roadmap path of another class than the default's.
ROADMAP_ROUNDS = 3
#: Candidates per shortcut step while pulling taut (see :func:`tpp.core.waypoints.shortcut`).
TAUT_WINDOW = 24
#: A cap on the search's expanded states (never reached on 60 x 60 maps; bounds pathological ones).
MAX_EXPANSIONS = 200_000
#: The skeleton search keeps out a state whose path has turned this far around a hole. The
#: skeleton keeps away from the holes, so its junctions beyond a neck may lie farther round a
#: hole than the class's taut path comes (which turns less than a full circle); the goal's
#: class must still be loop-free (:attr:`Signature.loop_free`).
SEARCH_TURN_RAD = 1.25 * TWO_PI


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
    space: FreeSpace,
    mask: NDArray[np.bool_],
    start: Array,
    goal: Array,
    holes: Holes,
    bends: list[Bend],
    cache: dict[Any, Any] | None = None,
) -> tuple[Array, list[tuple[int, int, float]], int, int]:
    """The roadmap's nodes (start and goal appended, then the bends' points) and its undirected
    edges with lengths. ``cache`` (one per map and mask) keeps the edges and each end's links
    for the next pair of ends."""
    if cache is not None and "edges" in cache:
        (src, dst, w), cells, xy, lattice = cache["edges"]
    else:
        (src, dst, w), cells = grid_edges(mask, space)
        xy = space.nodes(cells)
        lattice = stride_mask(cells, space.grid.cell)
        if cache is not None:
            cache["edges"] = ((src, dst, w), cells, xy, lattice)
    n = xy.shape[0]
    anchor = np.ones(n, dtype=bool)
    if cache is None:
        (si, sd), (gi, gd), direct = connections(start, goal, xy, space, lattice, anchor)
    else:
        ends = []
        for p in (start, goal):
            key = ("end", p.tobytes())
            if key not in cache:
                cache[key] = end_links(p, xy, space, lattice, anchor)
            ends.append(cache[key])
        (si, sd), (gi, gd) = ends
        direct = bool(space.checker.segments_free(start[None], goal[None])[0])
    edges = list(zip(src.tolist(), dst.tolist(), w.tolist(), strict=True))
    edges += [(n, int(i), float(d)) for i, d in zip(si, sd, strict=True)]
    edges += [(n + 1, int(i), float(d)) for i, d in zip(gi, gd, strict=True)]
    if direct:
        edges.append((n, n + 1, float(np.linalg.norm(goal - start))))
    index = {(int(r), int(c)): i for i, (r, c) in enumerate(cells.tolist())} if bends else {}
    for k, (ca, cb, point) in enumerate(bends):
        for i in (index[ca], index[cb]):
            edges.append((n + 2 + k, i, float(np.linalg.norm(xy[i] - point))))
    points = [point for _, _, point in bends]
    return np.vstack([xy, start, goal, *points]), edges, n, n + 1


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
    cache: dict[Any, Any] | None = None,
) -> list[tuple[Array, Signature]]:
    """Up to ``count`` skeleton paths from start to goal in distinct accepted classes, shortest
    first (module docstring); each is ``(points (M, 2), signature)``. ``skeleton``: the free
    space's skeleton when the caller has it (:func:`tpp.core.roadmap.skeleton_roadmap`);
    ``cache``: a dict the caller keeps per map and skeleton, to search several pairs of ends (the
    mended skeleton, its edges and each end's links are made once)."""
    start, goal = holes.start, holes.goal
    cache = {} if cache is None else cache
    if "mended" not in cache:
        plain = skeleton if skeleton is not None else skeleton_roadmap(space)
        found_edges = grid_edges(plain, space)
        mask, bends = mend_skeleton(space, plain, found_edges)
        cache["mended"] = (mask, bends)
        if mask is plain:  # unchanged: its edges are the graph's
            cells = found_edges[1]
            cache["edges"] = (
                found_edges[0],
                cells,
                space.nodes(cells),
                stride_mask(cells, space.grid.cell),
            )
    mask, bends = cache["mended"]
    nodes, edges, s, g = _graph(space, mask, start, goal, holes, bends, cache)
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
            if sig not in seen and sig.loop_free and (accept is None or accept(sig)):
                seen.add(sig)
                found.append((_points(state, parent, chains, nodes), sig))
            continue
        for w, c, sense in out_edges.get(v, ()):
            ch = chains[c]
            new = tuple(a + sense * b for a, b in zip(cnt, ch.counts, strict=True))
            # A full turn around a hole is a loop: kept out.
            if any(
                abs(r + TWO_PI * k) >= SEARCH_TURN_RAD for r, k in zip(rel[w], new, strict=True)
            ):
                continue
            d = dist + ch.length
            nxt = (w, new)
            if d < best.get(nxt, math.inf) - 1e-15:
                best[nxt] = d
                parent[nxt] = (state, c, sense)
                heapq.heappush(heap, (d + heuristic[w], d, next(tie), w, new))
    return found


def closed_passages(
    space: FreeSpace,
    holes: Holes,
    sig: Signature,
    *,
    skeleton: NDArray[np.bool_] | None = None,
) -> list[tuple[int, int]]:
    """The pairs of holes ``(i, j)``, ``i < j``, that a loop-free class ``sig`` passes on
    different sides (so its paths go between them) although the free space's grid opens no
    passage between them: no cycle of the grid's graph (the skeleton of :func:`skeleton_classes`,
    start and goal left out) winds around one of them and not around the other. Empty when
    ``sig`` is not loop-free. For messages when no path of ``sig`` is found.
    """
    left = [a > 0 for a in sig.angles_rad]
    pairs = [(i, j) for i, j in itertools.combinations(range(len(holes)), 2) if left[i] != left[j]]
    if not sig.loop_free or not pairs:
        return []
    mask, bends = mend_skeleton(
        space, skeleton if skeleton is not None else skeleton_roadmap(space)
    )
    nodes, edges, s, g = _graph(space, mask, holes.start, holes.goal, holes, bends)
    e = np.asarray([(a, b) for a, b, _ in edges if s not in (a, b) and g not in (a, b)])
    e = e.reshape(-1, 2).astype(np.intp)
    m = nodes.shape[0]
    cross = holes.crossings(nodes[e[:, 0]], nodes[e[:, 1]]).astype(np.int64)  # (E, H)
    graph = csr_matrix((np.ones(e.shape[0]), (e[:, 0], e[:, 1])), shape=(m, m))
    # Net crossings from a spanning tree's root to each node; each other edge closes a cycle
    # whose winding around each hole is its crossings less the difference of its ends'.
    step = {(int(a), int(b)): k for k, (a, b) in enumerate(e.tolist())}
    potential = np.zeros((m, len(holes)), dtype=np.int64)
    seen = np.zeros(m, dtype=bool)
    for root in np.unique(e).tolist():
        if seen[root]:
            continue
        order, pred = csgraph.breadth_first_order(graph, root, directed=False)
        seen[order] = True
        for v in order[1:].tolist():
            u = int(pred[v])
            k = step.get((u, v))
            potential[v] = potential[u] + (cross[k] if k is not None else -cross[step[(v, u)]])
    winding = potential[e[:, 0]] + cross - potential[e[:, 1]]  # (E, H), zero on tree edges
    return [(i, j) for i, j in pairs if np.array_equal(winding[:, i], winding[:, j])]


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


def _pull_taut(raws: list[Array], space: FreeSpace, holes: Holes) -> list[Array]:
    """Pull TPP roadmap paths taut, each in its class: as the default path, with one more
    round of tightening (all paths in one batch)."""
    checker = space.checker
    points = shortcut_many(raws, checker, guard=holes, window=TAUT_WINDOW)
    return tighten_many(
        points, checker, rounds=ROADMAP_ROUNDS, guard=holes, min_turn_rad=TAUT_MIN_TURN_RAD
    )


def _settle(paths: list[Array], space: FreeSpace, holes: Holes) -> list[Array]:
    """Pulled roadmap paths, each as it is unless one more round of tightening still shortens
    it by more than ``SETTLE_GAIN`` (a roadmap path that came far from taut, e.g. around a neck
    the roadmap does not pass): those are tightened on, round after round while they gain that
    much (all in one batch), and then shortcut."""
    checker = space.checker
    out = list(paths)
    active = list(range(len(out)))
    for _ in range(TAUT_ROUNDS):
        more = tighten_many(
            [out[i] for i in active],
            checker,
            rounds=1,
            guard=holes,
            min_turn_rad=TAUT_MIN_TURN_RAD,
        )
        gained = [
            (i, m)
            for i, m in zip(active, more, strict=True)
            if path_length(m) < path_length(out[i]) * (1.0 - SETTLE_GAIN)
        ]
        for i, m in gained:
            out[i] = m
        active = [i for i, _ in gained]
        if not active:
            break
    moved = [i for i in range(len(out)) if out[i] is not paths[i]]
    if moved:
        cut = shortcut_many([out[i] for i in moved], checker, guard=holes, window=TAUT_WINDOW)
        for i, c in zip(moved, cut, strict=True):
            out[i] = c
    return out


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
    graph: RoadmapGraph | None = None,
    skeleton: NDArray[np.bool_] | None = None,
    spare: int = 0,
    cache: dict[Any, Any] | None = None,
) -> list[ClassPath]:
    """Up to ``count`` paths in distinct accepted classes, shortest first.

    Each class is found on the skeleton (:func:`skeleton_classes`; ``skeleton`` is the free
    space's skeleton when the caller has it). With ``graph`` (the roadmap TPP plans on, with
    start and goal joined), its path is the graph's shortest path with the skeleton path's ray
    crossings (:class:`tpp.core.lifted.Lifted`), pulled taut in its class; when there is none,
    the skeleton path pulled taut in its class (:func:`_taut`). Without ``taut`` the path
    itself. With ``spare``, that many more classes are searched and the ones whose roadmap
    paths are the longest are dropped before pulling taut. ``cache``: as for
    :func:`skeleton_classes`.
    """
    lifted = Lifted(graph, holes) if graph is not None else None
    found = skeleton_classes(
        space, holes, count=count + spare, accept=accept, skeleton=skeleton, cache=cache
    )
    # Each class's roadmap paths in its class (none, one or two: see _roadmap_paths); with a
    # spare class, the longest is dropped before the costly pulling taut (a roadmap path's
    # length ranks it well among the classes).
    raws = [roadmap_paths(lifted, sp, sig, holes) for sp, sig in found]
    if len(found) > count:
        keep = sorted(
            range(len(found)),
            key=lambda i: min(path_length(r) for r in raws[i] or [found[i][0]]),
        )[:count]
        found = [found[i] for i in sorted(keep)]
        raws = [raws[i] for i in sorted(keep)]
    # Roadmap paths are pulled taut together, each class keeps its shortest; a class with none
    # (or whose pulled paths all left it, which the guard prevents) starts from its skeleton path.
    batch = [(i, raw) for i, rs in enumerate(raws) for raw in rs]
    pulled = [raw for _, raw in batch]
    if taut and batch:
        pulled = _settle(_pull_taut(pulled, space, holes), space, holes)
    out = []
    for i, (skeleton_path, sig) in enumerate(found):
        tries = [
            (path_length(points), k)
            for k, ((j, _), points) in enumerate(zip(batch, pulled, strict=True))
            if j == i and holes.signature(points) == sig
        ]
        if tries:
            k = min(tries)[1]
            raw, points = batch[k][1], pulled[k]
            if taut and crossing_word(skeleton_path, holes) not in {
                crossing_word(r, holes) for r in raws[i]
            }:
                # The skeleton path winds another way than the roadmap paths: pulled taut too.
                other = _taut(skeleton_path, space, holes)
                if path_length(other) < path_length(points) and holes.signature(other) == sig:
                    raw, points = skeleton_path, other
        else:
            raw = skeleton_path
            points = _taut(raw, space, holes) if taut else raw
        if holes.signature(points) != sig:  # cannot happen with the guard; never trust it blindly
            raise RuntimeError(f"shortening changed the class {sig} of a path")
        out.append(ClassPath(points, path_length(points), sig, raw))
    out.sort(key=lambda p: p.length)
    return out
