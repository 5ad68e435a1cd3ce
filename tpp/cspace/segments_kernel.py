"""The compiled segment proofs of :class:`tpp.cspace.kernel.RoomsKernel` (the proof itself is
:meth:`tpp.cspace.checker.ArmChecker.segments_free`'s docstring): the numpy code's points, pieces
and halvings, each batch of configurations measured as it measured them.
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numpy.typing import NDArray

from scara.distance_primitives import rounded_dot
from tpp.cspace.rooms_kernel import bad_rows, rooms_of

__all__ = ["segments_free"]

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

_NONE = np.zeros(0)
#: The tool tip's column of the rooms.
_TIP = 3


@numba.njit(cache=True)
def segments_free(
    a: FloatArray,
    b: FloatArray,
    sample_step: float,
    max_splits: int,
    speeds: FloatArray,
    d3: float,
    lengths: FloatArray,
    bodies: FloatArray,
    relevant: BoolArray,
    exact_below_m: float,
    disks: FloatArray,
    pieces: NDArray[np.int64],
    verts: FloatArray,
    axes: FloatArray,
    reach: float,
    box: FloatArray,
    elbow: float,
    limits: FloatArray,
    norms: FloatArray,
    rounding: NDArray[np.int64],
    unique_from: int,
) -> BoolArray:
    n = a.shape[0]
    ok = np.ones(n, dtype=np.bool_)
    if n == 0:
        return ok
    l1, l2 = lengths[0], lengths[1]
    # Points every sample_step along each segment, both ends included.
    count = np.empty(n, dtype=np.int64)
    total = 0
    for k in range(n):
        span = max(abs(b[k, 0] - a[k, 0]), abs(b[k, 1] - a[k, 1]))
        count[k] = max(1, int(np.ceil(span / sample_step)))
        total += count[k] + 1
    owner = np.empty(total, dtype=np.int64)
    points = np.empty((total, 2))
    j = 0
    for k in range(n):
        dx, dy = b[k, 0] - a[k, 0], b[k, 1] - a[k, 1]
        for step in range(count[k] + 1):
            frac = step / count[k]
            owner[j] = k
            points[j, 0], points[j, 1] = a[k, 0] + frac * dx, a[k, 1] + frac * dy
            j += 1
    rooms = rooms_of(
        points,
        d3,
        lengths,
        bodies,
        relevant,
        exact_below_m,
        disks,
        pieces,
        verts,
        axes,
        reach,
        _NONE,
        _NONE,
        _NONE,
        box,
        elbow,
        limits,
        norms,
        -math.inf,
        rounding,
        unique_from,
        np.zeros((0, 3, disks.shape[0])),
        np.zeros((0, 4)),
    )
    bad = bad_rows(rooms)
    for j in range(total):
        if bad[j]:
            ok[owner[j]] = False
    # Consecutive points of the same segment make its pieces.
    size = 0
    for j in range(total - 1):
        if owner[j + 1] == owner[j] and ok[owner[j]]:
            size += 1
    own = np.empty(size, dtype=np.int64)
    pa, pb = np.empty((size, 2)), np.empty((size, 2))
    ra, rb = np.empty((size, 5)), np.empty((size, 5))
    i = 0
    for j in range(total - 1):
        if owner[j + 1] == owner[j] and ok[owner[j]]:
            own[i] = owner[j]
            pa[i], pb[i], ra[i], rb[i] = points[j], points[j + 1], rooms[j], rooms[j + 1]
            i += 1
    for _ in range(max_splits + 1):
        # A piece is proven when its ends' rooms cover what its points can lose (the speed
        # bounds; numpy's |step| @ speeds.T, rounded as numpy rounds it for this many rows).
        mode = rounding[0] if size == 1 else rounding[1]
        keep = np.zeros(size, dtype=np.bool_)
        for i in range(size):
            s0, s1 = pb[i, 0] - pa[i, 0], pb[i, 1] - pa[i, 1]
            # The map is a box: the tip's room along the piece is at least its ends' smaller
            # one less the tip path's distance from its chord, at most max |p''| / 8.
            bow = (l1 * (s0 * s0) + l2 * ((s0 + s1) * (s0 + s1))) / 8.0
            for c in range(5):
                moved = rounded_dot(abs(s0), abs(s1), speeds[c, 0], speeds[c, 1], mode)
                covered = ra[i, c] + rb[i, c] >= moved
                if c == _TIP:
                    covered = covered or min(ra[i, c], rb[i, c]) >= bow
                if not covered:
                    keep[i] = True
                    break
        left = 0
        for i in range(size):
            if keep[i]:
                own[left], pa[left], pb[left], ra[left], rb[left] = (
                    own[i],
                    pa[i],
                    pb[i],
                    ra[i],
                    rb[i],
                )
                left += 1
        size = left
        if size == 0:
            break
        mid = np.empty((size, 2))
        for i in range(size):
            mid[i, 0], mid[i, 1] = 0.5 * (pa[i, 0] + pb[i, 0]), 0.5 * (pa[i, 1] + pb[i, 1])
        rm = rooms_of(
            mid,
            d3,
            lengths,
            bodies,
            relevant,
            exact_below_m,
            disks,
            pieces,
            verts,
            axes,
            reach,
            _NONE,
            _NONE,
            _NONE,
            box,
            elbow,
            limits,
            norms,
            -math.inf,
            rounding,
            unique_from,
            np.zeros((0, 3, disks.shape[0])),
            np.zeros((0, 4)),
        )
        bad = bad_rows(rm)
        for i in range(size):
            if bad[i]:
                ok[own[i]] = False
        # The pieces of segments still open, halved: the left halves, then the right ones.
        left = 0
        for i in range(size):
            if ok[own[i]]:
                left += 1
        own2 = np.empty(2 * left, dtype=np.int64)
        pa2, pb2 = np.empty((2 * left, 2)), np.empty((2 * left, 2))
        ra2, rb2 = np.empty((2 * left, 5)), np.empty((2 * left, 5))
        j = 0
        for i in range(size):
            if ok[own[i]]:
                own2[j], pa2[j], pb2[j], ra2[j], rb2[j] = own[i], pa[i], mid[i], ra[i], rm[i]
                own2[j + left], pa2[j + left], pb2[j + left] = own[i], mid[i], pb[i]
                ra2[j + left], rb2[j + left] = rm[i], rb[i]
                j += 1
        own, pa, pb, ra, rb, size = own2, pa2, pb2, ra2, rb2, 2 * left
    for i in range(size):
        ok[own[i]] = False  # not proven within max_splits halvings
    return ok
