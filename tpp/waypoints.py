"""From a roadmap path to waypoints: collision-checked shortcutting, or the paper's spacing.

Every segment these functions emit is checked against the true geometry with
:class:`tpp.freespace.FreeChecker`.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
from numpy.typing import NDArray

from tpp.freespace import FreeChecker

__all__ = ["paper_waypoints", "path_length", "shortcut", "tighten"]

#: The paper's neighbour radius between consecutive path points [m] (~13 points for ~43 cm).
PAPER_NEIGHBOUR_RADIUS_M = 0.035


def path_length(points: NDArray[np.float64]) -> float:
    """Length of a polyline ``(N, 2)`` [m]."""
    return float(np.sum(np.linalg.norm(np.diff(points, axis=0), axis=1)))


def shortcut(raw: NDArray[np.float64], checker: FreeChecker) -> NDArray[np.float64]:
    """Return the greedy fewest-segment subsequence of ``raw`` whose segments are free.

    From each kept point the next one is the farthest later point of ``raw`` that it sees
    (all candidates are tested in one batch). ``raw`` must be a free polyline itself.
    """
    n = raw.shape[0]
    keep = [0]
    i = 0
    while i < n - 1:
        later = np.arange(i + 1, n)
        ok = checker.segments_free(np.repeat(raw[i : i + 1], later.size, axis=0), raw[later])
        visible = later[ok]
        if visible.size == 0:
            raise RuntimeError(f"roadmap segment {i}->{i + 1} is not free: raster bug")
        i = int(visible.max())
        keep.append(i)
    return raw[keep]


def tighten(
    points: NDArray[np.float64], checker: FreeChecker, *, passes: int = 4, steps: int = 12
) -> NDArray[np.float64]:
    """Pull interior waypoints toward their neighbours' chord while the segments stay free.

    Each move slides a vertex toward its projection on the chord of its neighbours, the largest
    free fraction of the way among ``steps`` candidates; ``|a - v| + |v - b|`` is convex in
    ``v``, so no move lengthens the path. Vertices whose neighbours see each other are dropped.
    """
    p = points.copy()
    fractions = np.linspace(1.0, 0.0, steps + 1)[:-1]
    for _ in range(passes):
        moved = False
        k = 1
        while k < p.shape[0] - 1:
            a, v, b = p[k - 1], p[k], p[k + 1]
            if checker.segments_free(a[None], b[None])[0]:
                p = np.delete(p, k, axis=0)
                moved = True
                continue
            ab = b - a
            t = np.clip(np.dot(v - a, ab) / max(float(np.dot(ab, ab)), 1e-300), 0.0, 1.0)
            m = a + t * ab
            cand = v + fractions[:, None] * (m - v)
            ok = checker.segments_free(np.repeat(a[None], len(cand), 0), cand)
            ok &= checker.segments_free(cand, np.repeat(b[None], len(cand), 0))
            if ok.any():
                best = cand[int(np.argmax(ok))]
                if np.linalg.norm(best - v) > 1e-7:
                    p[k] = best
                    moved = True
            k += 1
        if not moved:
            break
    return p


def paper_waypoints(
    raw: NDArray[np.float64],
    checker: FreeChecker,
    *,
    radius_m: float = PAPER_NEIGHBOUR_RADIUS_M,
) -> NDArray[np.float64]:
    """Return the paper-style path points: roadmap nodes linked within a neighbour radius.

    Long roadmap edges (start/goal links) are first split into pieces of at most ``radius_m``;
    then from each kept point the next is the farthest later point within ``radius_m`` that it
    sees. The goal is always last.
    """
    pieces = [raw[:1]]
    for a, b in itertools.pairwise(raw):
        k = max(1, math.ceil(float(np.linalg.norm(b - a)) / radius_m - 1e-9))
        pieces.append(a + np.outer(np.arange(1, k) / k, b - a))
        pieces.append(b[None])
    raw = np.vstack(pieces)
    n = raw.shape[0]
    keep = [0]
    i = 0
    while i < n - 1:
        later = np.arange(i + 1, n)
        near = np.linalg.norm(raw[later] - raw[i], axis=1) <= radius_m
        near[0] = True  # the next roadmap point is always a neighbour
        cand = later[near]
        ok = checker.segments_free(np.repeat(raw[i : i + 1], cand.size, axis=0), raw[cand])
        i = int(cand[ok].max()) if ok.any() else i + 1
        keep.append(i)
    return raw[keep]
