"""The compiled rooms of :class:`tpp.cspace.kernel.RoomsKernel`: per configuration, the
bodies' clearances (:mod:`scara.distance_kernel`), the tool tip's room in the map rectangle, the
elbow's sign and the joint limits, in one pass, as the numpy code computed them.
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numpy.typing import NDArray

from scara.distance_kernel import arm_bounds_compiled, arm_ends

__all__ = ["bad_rows", "room_rad", "rooms_of"]

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]


@numba.njit(cache=True)
def _rooms(
    q: FloatArray,
    d3: float,
    lengths: FloatArray,
    bodies: FloatArray,
    which: BoolArray,
    exact_below_m: float,
    disks: FloatArray,
    pieces: NDArray[np.int64],
    verts: FloatArray,
    axes: FloatArray,
    reach: float,
    link1: FloatArray,
    link2: FloatArray,
    quill: FloatArray,
    box: FloatArray,
    elbow: float,
    limits: FloatArray,
    norms: FloatArray,
    skip_below: float,
    rounding: NDArray[np.int64],
    quill_memo: FloatArray,
    known_ends: FloatArray,
) -> FloatArray:
    n = q.shape[0]
    ends = known_ends if known_ends.shape[0] == n and n > 0 else arm_ends(q, lengths)
    out = np.empty((n, 5))
    active = np.ones(n, dtype=np.bool_)
    within = np.ones(n, dtype=np.bool_)
    for i in range(n):
        x, y = ends[i, 2], ends[i, 3]
        inside = min(min(x - box[0, 0], box[1, 0] - x), min(y - box[0, 1], box[1, 1] - y))
        out[i, 3] = inside + box[2, 0]
        out[i, 4] = math.inf if math.isnan(elbow) else elbow * q[i, 1]
        ok = q[i, 0] >= limits[0, 0] and q[i, 0] <= limits[1, 0]
        within[i] = ok and q[i, 1] >= limits[0, 1] and q[i, 1] <= limits[1, 1]
        cheap = min(out[i, 3] / norms[3], out[i, 4] / norms[4])
        active[i] = within[i] and not cheap <= skip_below
    bounds = arm_bounds_compiled(
        ends,
        np.full(n, d3),
        bodies,
        which,
        exact_below_m,
        disks,
        pieces,
        verts,
        axes,
        active,
        rounding,
        quill_memo,
    )
    given = (link1, link2, quill)
    for i in range(n):
        if not within[i]:
            for c in range(5):
                out[i, c] = -math.inf
            continue
        for body in range(3):
            column = given[body]
            if not active[i]:
                out[i, body] = math.inf
            elif column.size:
                out[i, body] = column[i]
            else:
                out[i, body] = bounds[i, body] - reach
    return out


@numba.njit(cache=True)
def _distinct(x: FloatArray) -> tuple[FloatArray, NDArray[np.int64]]:
    """``np.unique(x, return_inverse=True)``; a grid's column, which repeats with the period of
    its row, without sorting it all."""
    n = x.size
    period = n
    for i in range(1, n):
        if x[i] == x[0]:
            period = i
            break
    repeats = True
    for i in range(period, n):
        if x[i] != x[i - period]:
            repeats = False
            break
    if not repeats:
        period = n
    values = np.unique(x[:period])
    first = np.searchsorted(values, x[:period])
    back = np.empty(n, dtype=np.int64)
    for i in range(n):
        back[i] = first[i % period]
    return values, back


@numba.njit(cache=True)
def rooms_of(
    q: FloatArray,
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
    link1: FloatArray,
    link2: FloatArray,
    quill: FloatArray,
    box: FloatArray,
    elbow: float,
    limits: FloatArray,
    norms: FloatArray,
    skip_below: float,
    rounding: NDArray[np.int64],
    unique_from: int,
    quill_memo: FloatArray,
    known_ends: FloatArray,
) -> FloatArray:
    """The rooms of ``q``: the prisms each body is measured against are ``relevant``'s, and a
    given column (non-empty) replaces that body's. With more than ``unique_from``
    configurations and link 1 not given, link 1 is measured once per distinct theta1 (it
    depends on nothing else)."""
    n, m = q.shape[0], disks.shape[0]
    which = relevant.copy()
    if link1.size == 0 and n > unique_from:
        theta1, back = _distinct(q[:, 0])
        rows = np.zeros((theta1.size, 3))
        rows[:, 0] = theta1
        only = np.zeros((3, m), dtype=np.bool_)
        only[0] = relevant[0]
        one = arm_bounds_compiled(
            arm_ends(rows, lengths),
            rows[:, 2].copy(),
            bodies,
            only,
            exact_below_m,
            disks,
            pieces,
            verts,
            axes,
            np.ones(theta1.size, dtype=np.bool_),
            rounding,
            np.zeros((0, 3, m)),
        )[:, 0]
        link1 = (one - reach)[back]
    for body, column in enumerate((link1, link2, quill)):
        if column.size:
            which[body] = False
    return _rooms(
        q,
        d3,
        lengths,
        bodies,
        which,
        exact_below_m,
        disks,
        pieces,
        verts,
        axes,
        reach,
        link1,
        link2,
        quill,
        box,
        elbow,
        limits,
        norms,
        skip_below,
        rounding,
        quill_memo,
        known_ends,
    )


@numba.njit(cache=True)
def _room_rad(rooms: FloatArray, norms: FloatArray) -> FloatArray:
    out = np.empty(rooms.shape[0])
    for i in range(rooms.shape[0]):
        best = rooms[i, 0] / norms[0]
        for c in range(1, rooms.shape[1]):
            value = rooms[i, c] / norms[c]
            if value != value or best != best:
                best = math.nan  # as numpy's minimum: NaN wins
            elif value < best:
                best = value
        out[i] = best
    return out


def room_rad(rooms: FloatArray, norms: FloatArray) -> FloatArray:
    """``min_k rooms[:, k] / norms[k]`` per row ``(N,)``, as numpy's minimum gives it."""
    return np.asarray(_room_rad(np.ascontiguousarray(rooms, dtype=np.float64), norms))


@numba.njit(cache=True)
def bad_rows(rooms: FloatArray) -> BoolArray:
    """Rows with a column that is not ``>= 0`` (NaN included)."""
    out = np.zeros(rooms.shape[0], dtype=np.bool_)
    for i in range(rooms.shape[0]):
        for c in range(rooms.shape[1]):
            if not rooms[i, c] >= 0.0:
                out[i] = True
                break
    return out
