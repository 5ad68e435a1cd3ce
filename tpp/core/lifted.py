"""The roadmap lifted to layers of ray crossings: the shortest roadmap paths of a given class
(:mod:`tpp.core.alternatives`), and the reduced crossing word that tells the homotopy classes a
class of crossings holds apart.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy.sparse import csgraph, csr_matrix

from tpp.core.graph import RoadmapGraph
from tpp.core.homotopy import Holes, Signature
from tpp.core.waypoints import path_length

__all__ = ["LIFT_SLACK", "MAX_LAYERS", "Lifted", "crossing_word", "roadmap_paths"]

Array = NDArray[np.float64]
#: A cap on the layers of the lifted roadmap (:class:`Lifted`); a class needing more is
#: pulled taut from its skeleton path instead.
MAX_LAYERS = 64
#: Layers of the lifted roadmap beyond the skeleton path's span, on each side, for a second
#: roadmap path of its class (:func:`roadmap_paths`).
LIFT_SLACK = 1


class Lifted:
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

    def path(self, skeleton_path: Array, *, slack: int = 0) -> Array | None:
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
        # With ``slack``, the holes whose rays the skeleton path crosses get more layers.
        wound = slack * np.any(running != 0, axis=0)
        lo = np.minimum(running.min(axis=0), 0).astype(np.int64) - wound
        hi = np.maximum(running.max(axis=0), 0).astype(np.int64) + wound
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


def roadmap_paths(
    lifted: Lifted | None, skeleton_path: Array, sig: Signature, holes: Holes
) -> list[Array]:
    """The roadmap paths of a class to pull taut: the shortest with the skeleton path's ray
    crossings within the layers its running counts span, and, when it differs, the shortest
    within ``LIFT_SLACK`` more layers on each side.

    A class (the ray crossings at the goal) holds paths of several homotopy classes, e.g. two
    ways to weave through a neck, and the skeleton path and the shortest roadmap path may take
    different ones; which one is the shorter when taut only pulling them taut tells.
    """
    if lifted is None:
        return []
    out = [raw for raw in (lifted.path(skeleton_path),) if raw is not None]
    out = [raw for raw in out if holes.signature(raw) == sig]
    wide = lifted.path(skeleton_path, slack=LIFT_SLACK)
    if (
        wide is not None
        and holes.signature(wide) == sig
        and (not out or crossing_word(wide, holes) != crossing_word(out[0], holes))
    ):
        out.append(wide)
    return out


def crossing_word(points: Array, holes: Holes) -> tuple[tuple[int, int], ...]:
    """The homotopy class of a polyline ``(N, 2)`` with its ends fixed: the rays up from the
    holes' points that it crosses, in order, as ``(hole, direction)``, freely reduced.

    The rays cut the plane minus the holes' points into a simply connected piece, so two paths
    with the same ends are homotopic exactly when their reduced words agree (rays of holes on
    one vertical are told apart as if each were shifted right by a hair, by its index).
    """
    p, q = points[:-1], points[1:]
    hits: list[tuple[int, float, int, int, int]] = []
    for h, (zx, zy) in enumerate(holes.points.tolist()):
        left_p, left_q = p[:, 0] < zx, q[:, 0] < zx
        k = np.nonzero(left_p != left_q)[0]
        if k.size == 0:
            continue
        t = (zx - p[k, 0]) / (q[k, 0] - p[k, 0])
        y = p[k, 1] + t * (q[k, 1] - p[k, 1])
        up = y > zy
        sense = np.where(left_q[k], 1, -1)  # +1 from right to left
        for j, tj, sj in zip(k[up].tolist(), t[up].tolist(), sense[up].tolist(), strict=True):
            hits.append((j, tj, -sj * h, h, sj))
    hits.sort()
    word: list[tuple[int, int]] = []
    for *_, h, sj in hits:
        if word and word[-1] == (h, -sj):
            word.pop()
        else:
            word.append((h, sj))
    return tuple(word)
