"""The compiled bodies of :meth:`tpp.cspace.checker.ArmChecker.rooms` and
:meth:`~tpp.cspace.checker.ArmChecker.segments_free`.

``rooms``: per configuration, the bodies' clearances (:mod:`scara.distance_kernel`), the tool
tip's room in the map rectangle, the elbow's sign and the joint limits, in one pass.
``segments_free``: the checker's proof of straight joint-space segments (its docstring), every
batch of configurations measured as the numpy code measured it. Both give the numpy code's
results bit for bit (the tests compare them): the same arithmetic, and the same batches, since a
batch's size decides how numpy rounds (:func:`scara.distance_kernel.numpy_rounding`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np
from numpy.typing import NDArray

from scara.distance_kernel import (
    PackedPrisms,
    arm_bounds_compiled,
    arm_ends,
    numpy_rounding,
    rounded_dot,
)

__all__ = ["GridMemo", "RoomsKernel", "room_rad"]

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

_NONE = np.zeros(0)
#: The tool tip's column of the rooms.
_TIP = 3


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
def _rooms_of(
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
def _bad(rooms: FloatArray) -> BoolArray:
    """Rows with a column that is not ``>= 0`` (NaN included)."""
    out = np.zeros(rooms.shape[0], dtype=np.bool_)
    for i in range(rooms.shape[0]):
        for c in range(rooms.shape[1]):
            if not rooms[i, c] >= 0.0:
                out[i] = True
                break
    return out


@numba.njit(cache=True)
def _segments_free(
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
    rooms = _rooms_of(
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
    bad = _bad(rooms)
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
        rm = _rooms_of(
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
        bad = _bad(rm)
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


@dataclass(frozen=True)
class GridMemo:
    """What the rooms of a grid's cells keep from one quill position to the next: the elbow
    and tip of each cell ``(N, 4)`` (:func:`scara.distance_kernel.arm_ends`) and, NaN until
    measured, the plan-view parts of the quill's distances ``(N, 3, M)``
    (:func:`scara.distance_kernel.arm_bounds_compiled`)."""

    ends: FloatArray
    quill: FloatArray

    @classmethod
    def of(cls, q: FloatArray, lengths: FloatArray, prisms: int) -> GridMemo:
        q = np.ascontiguousarray(q, dtype=np.float64)
        return cls(arm_ends(q, lengths), np.full((q.shape[0], 3, prisms), np.nan))

    @classmethod
    def empty(cls, prisms: int) -> GridMemo:
        return cls(np.zeros((0, 4)), np.zeros((0, 3, prisms)))


@dataclass(frozen=True)
class RoomsKernel:
    """What the compiled rooms need of an :class:`~tpp.cspace.checker.ArmChecker`, packed once:
    ``lengths`` ``(l1, l2)``; ``bodies`` ``(3, 2)`` (:func:`scara.bodies.body_rows`);
    ``relevant`` ``(3, M)``: the prisms each body is measured against; ``exact_below_m`` and
    ``reach_m`` (the margin plus the plan buffer); ``box`` rows: the map's low corner, its high
    corner and (first column) the tip's tolerance; ``elbow`` NaN when free; ``limits``: the
    joint box, widened by the checker's tolerance; ``speeds`` ``(5, 2)`` and their ``norms``
    (``room_rad``'s divisors); ``unique_from``: from how many configurations link 1 is measured
    once per distinct theta1."""

    d3_m: float
    lengths: FloatArray
    bodies: FloatArray
    relevant: BoolArray
    exact_below_m: float
    packed: PackedPrisms
    reach_m: float
    box: FloatArray
    elbow: float
    limits: FloatArray
    speeds: FloatArray
    norms: FloatArray
    unique_from: int

    def rooms(
        self,
        q: FloatArray,
        given: dict[str, FloatArray],
        skip_below: float = -math.inf,
        memo: GridMemo | None = None,
    ) -> FloatArray:
        """:meth:`~tpp.cspace.checker.ArmChecker.rooms` ``(N, 5)`` of configurations ``q``
        ``(N, 2)``: the bodies' columns ``given`` (by name), the others measured. Rows whose
        tip and elbow columns alone give a room of at most ``skip_below`` [rad] get no body
        distances: their body columns are ``inf`` (rows outside the joint limits get none
        either: every column there is ``-inf``). ``memo``: what does not depend on ``d3`` at
        these ``q``, kept between calls at other ``d3`` (:class:`GridMemo`)."""
        p = self.packed
        memo = memo or GridMemo.empty(len(p.disks))
        return np.asarray(
            _rooms_of(
                np.ascontiguousarray(q, dtype=np.float64),
                self.d3_m,
                self.lengths,
                self.bodies,
                self.relevant,
                self.exact_below_m,
                p.disks,
                p.pieces,
                p.verts,
                p.axes,
                self.reach_m,
                _column(given, "link1"),
                _column(given, "link2"),
                _column(given, "quill"),
                self.box,
                self.elbow,
                self.limits,
                self.norms,
                float(skip_below),
                np.array(numpy_rounding(), dtype=np.int64),
                self.unique_from,
                memo.quill,
                memo.ends,
            ),
            dtype=np.float64,
        )

    def segments_free(
        self, a: FloatArray, b: FloatArray, sample_step: float, max_splits: int
    ) -> BoolArray:
        """:meth:`~tpp.cspace.checker.ArmChecker.segments_free` of segments ``[a_k, b_k]``."""
        p = self.packed
        return np.asarray(
            _segments_free(
                np.ascontiguousarray(a, dtype=np.float64),
                np.ascontiguousarray(b, dtype=np.float64),
                float(sample_step),
                int(max_splits),
                self.speeds,
                self.d3_m,
                self.lengths,
                self.bodies,
                self.relevant,
                self.exact_below_m,
                p.disks,
                p.pieces,
                p.verts,
                p.axes,
                self.reach_m,
                self.box,
                self.elbow,
                self.limits,
                self.norms,
                np.array(numpy_rounding(), dtype=np.int64),
                self.unique_from,
            ),
            dtype=np.bool_,
        )


def _column(given: dict[str, FloatArray], name: str) -> FloatArray:
    """A body's given column, or an empty one (measured)."""
    return np.ascontiguousarray(given.get(name, _NONE), dtype=np.float64)
