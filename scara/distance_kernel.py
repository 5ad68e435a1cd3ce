"""The compiled inner loop of :func:`scara.bodies.clearance_bounds`: per configuration and moving
body, a lower bound on the body's distance to the nearest prism, exact below a threshold.

The arithmetic is :mod:`scara.bodies`' own, one configuration at a time (no ``(N, K)``
temporaries): the prisms' bounding disks first, the separating-axis signed distance to each
convex piece only where the disk's bound is below ``exact_below_m``. The results are equal to the
numpy functions' bit for bit (the tests compare both), rounding included: numpy's matrix products
of two-term dot products round as a fused multiply-add, in an order that depends on whether the
product has one row or more (OpenBLAS's vector or matrix kernel); this loop finds the order once
(:func:`numpy_rounding`) and counts, per prism, how many configurations numpy's code would have
measured. The numpy functions of :mod:`scara.bodies` stay the reference; ``body_distances`` uses
them.

Why compiled (measured with ``scara-tpp bench arm``, see docs/benchmarks.md): the whole arm's
planner spends most of its time in these distances, called thousands of times per plan on one to
tens of thousands of configurations; numpy's cost there is its temporaries and its per-call
overhead, not the arithmetic.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from typing import Any

import numba
import numpy as np
from llvmlite import ir
from numba import types
from numba.extending import intrinsic
from numpy.typing import NDArray

from scara.prisms import Prism, PrismKind

__all__ = [
    "PackedPrisms",
    "arm_bounds",
    "arm_bounds_compiled",
    "arm_ends",
    "numpy_rounding",
    "rounded_dot",
]

FloatArray = NDArray[np.float64]

#: The most a square-root value (``sqrt(x*x + y*y)``) differs from numpy's ``hypot`` in
#: distances of up to kilometres [m] (a few 1e-16 relative; this is 1e-12 absolute).
_TOL_M = 1e-12


def _fma_typing(typingctx: Any, a: Any, b: Any, c: Any) -> Any:
    """``a * b + c`` rounded once (LLVM's ``fma``), as OpenBLAS's kernels compute."""
    sig = types.float64(types.float64, types.float64, types.float64)

    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        d = ir.DoubleType()
        fn = builder.module.declare_intrinsic("llvm.fma", [d], ir.FunctionType(d, [d, d, d]))
        return builder.call(fn, args)

    return sig, codegen


#: ``_fma(a, b, c)`` in compiled code.
_fma: Any = intrinsic(_fma_typing)


#: How numpy rounds one element of a ``(N, 2) @ (2, K)`` product (K >= 3): each term rounded
#: (plain), or fused with the second term added to the first's product, or the other way.
PLAIN, FUSED_SECOND, FUSED_FIRST = 0, 1, 2


@numba.njit(cache=True, inline="always")
def rounded_dot(x0: float, x1: float, y0: float, y1: float, mode: int) -> float:
    """One element ``x . y`` of numpy's ``(N, 2) @ (2, K)`` (K >= 3) rounded as ``mode`` says
    (:func:`numpy_rounding`)."""
    if mode == FUSED_SECOND:
        return _fma(x1, y1, x0 * y0)
    if mode == FUSED_FIRST:
        return _fma(x0, y0, x1 * y1)
    return x0 * y0 + x1 * y1


@numba.njit(cache=True)
def _dots(x0: float, x1: float, y0: float, y1: float) -> tuple[float, float, float]:
    return (
        rounded_dot(x0, x1, y0, y1, PLAIN),
        rounded_dot(x0, x1, y0, y1, FUSED_SECOND),
        rounded_dot(x0, x1, y0, y1, FUSED_FIRST),
    )


@functools.cache
def numpy_rounding() -> tuple[int, int]:
    """How this machine's numpy rounds the products of :func:`_segment_convex`, with one row and
    with more (OpenBLAS's vector and matrix kernels fuse different terms; another BLAS may not
    fuse at all): found once, on a product whose three roundings all differ."""
    a = np.array([[0.6941719367070082, -0.7583697508984092]] * 2)
    n = np.array([[0.843732662303268, 1.1648639811110282]] * 3)
    candidates = _dots(a[0, 0], a[0, 1], n[0, 0], n[0, 1])
    modes = []
    for rows in (a[:1], a):
        got = float((rows @ n.T)[0, 0])
        modes.append(candidates.index(got) if got in candidates else PLAIN)
    return modes[0], modes[1]


@numba.njit(cache=True, inline="always")
def _point_segment(px: float, py: float, ax: float, ay: float, bx: float, by: float) -> float:
    """``scara.bodies._point_segment`` for one point and one segment."""
    abx, aby = bx - ax, by - ay
    apx, apy = px - ax, py - ay
    den = abx * abx + aby * aby
    t = apx * abx + apy * aby
    t = min(max(t / den, 0.0), 1.0) if den > 0 else 0.0
    return math.hypot(apx - t * abx, apy - t * aby)


@numba.njit(cache=True, inline="always")
def _point_segment_fast(px: float, py: float, ax: float, ay: float, bx: float, by: float) -> float:
    """:func:`_point_segment` within ``_TOL_M`` (a square root for ``hypot``: seven times
    faster), to find the few values whose exact rounding matters."""
    abx, aby = bx - ax, by - ay
    apx, apy = px - ax, py - ay
    den = abx * abx + aby * aby
    t = apx * abx + apy * aby
    t = min(max(t / den, 0.0), 1.0) if den > 0 else 0.0
    ex, ey = apx - t * abx, apy - t * aby
    return math.sqrt(ex * ex + ey * ey)


@numba.njit(cache=True, inline="always")
def _solid_fast(sd_xy: float, zb: float, height: float) -> float:
    """:func:`_solid` within ``_TOL_M``."""
    dz = zb - height
    if sd_xy > 0 and dz > 0:
        return math.sqrt(sd_xy * sd_xy + dz * dz)
    return max(sd_xy, dz)  # one of them apart: hypot(x, 0) is x exactly


@numba.njit(cache=True, inline="always")
def _solid(sd_xy: float, zb: float, height: float) -> float:
    """``scara.bodies._solid_distance`` for one value."""
    dz = zb - height
    if sd_xy > 0 or dz > 0:
        return math.hypot(max(sd_xy, 0.0), max(dz, 0.0))
    return max(sd_xy, dz)


@numba.njit(cache=True)
def _segment_convex(
    ax: float,
    ay: float,
    bx: float,
    by: float,
    verts: FloatArray,
    axes: FloatArray,
    v0: int,
    v1: int,
    mode: int,
) -> float:
    """``scara.bodies._segment_convex`` for one segment and the piece ``verts[v0:v1]``;
    ``axes`` rows: each edge's unit normal and the piece's extent along it."""
    pen = math.inf
    for j in range(v0, v1):
        nx, ny = axes[j, 0], axes[j, 1]
        sa = rounded_dot(ax, ay, nx, ny, mode)
        sb = rounded_dot(bx, by, nx, ny, mode)
        pen = min(pen, min(max(sa, sb) - axes[j, 2], axes[j, 3] - min(sa, sb)))
    abx, aby = bx - ax, by - ay
    length = math.hypot(abx, aby)
    if length > 0:
        ux, uy = -aby / length, abx / length
        c = ux * ax + uy * ay
        lo, hi = math.inf, -math.inf
        for j in range(v0, v1):
            pu = rounded_dot(ux, uy, verts[j, 0], verts[j, 1], mode)
            lo = min(lo, pu)
            hi = max(hi, pu)
        pen = min(pen, min(c - lo, hi - c))
    if pen > 0:
        return -pen
    # The smallest of the point-segment distances: found with square roots, then the exact
    # (hypot) values of those within twice the tolerance of it.
    fast = math.inf
    for j in range(v0, v1):
        k = j + 1 if j + 1 < v1 else v0
        px, py, qx, qy = verts[j, 0], verts[j, 1], verts[k, 0], verts[k, 1]
        fast = min(fast, _point_segment_fast(ax, ay, px, py, qx, qy))
        fast = min(fast, _point_segment_fast(bx, by, px, py, qx, qy))
        fast = min(fast, _point_segment_fast(px, py, ax, ay, bx, by))
    cut = fast + 2.0 * _TOL_M
    dist = math.inf
    for j in range(v0, v1):
        k = j + 1 if j + 1 < v1 else v0
        px, py, qx, qy = verts[j, 0], verts[j, 1], verts[k, 0], verts[k, 1]
        if _point_segment_fast(ax, ay, px, py, qx, qy) <= cut:
            dist = min(dist, _point_segment(ax, ay, px, py, qx, qy))
        if _point_segment_fast(bx, by, px, py, qx, qy) <= cut:
            dist = min(dist, _point_segment(bx, by, px, py, qx, qy))
        if _point_segment_fast(px, py, ax, ay, bx, by) <= cut:
            dist = min(dist, _point_segment(px, py, ax, ay, bx, by))
    return dist


@numba.njit(cache=True, inline="always")
def _disk_bound(
    disks: FloatArray,
    k: int,
    ax: float,
    ay: float,
    bx: float,
    by: float,
    radius: float,
    zb: float,
) -> float:
    """The exact bound of prism ``k``'s disk (``scara.bodies``' arithmetic)."""
    d = _point_segment(disks[k, 0], disks[k, 1], ax, ay, bx, by)
    return _solid(d - disks[k, 2] - radius, zb, disks[k, 3])


@numba.njit(cache=True, inline="always")
def _body_bound(
    ax: float,
    ay: float,
    bx: float,
    by: float,
    radius: float,
    zb: float,
    exact_below_m: float,
    which: NDArray[np.bool_],
    one_row: NDArray[np.bool_],
    rounding: NDArray[np.int64],
    disks: FloatArray,
    pieces: NDArray[np.int64],
    verts: FloatArray,
    axes: FloatArray,
    near: NDArray[np.bool_],
    values: FloatArray,
    pending: NDArray[np.bool_],
    memo: FloatArray,
    use_memo: bool,
) -> float:
    """One body's bound at one configuration: segment ``[a, b]``, radius, bottom ``zb``, over
    the prisms ``which``; ``one_row`` per prism: whether numpy's exact distance had one row,
    and ``rounding`` how numpy rounds with one row and with more (:func:`numpy_rounding`).
    Marks in ``near`` the prisms whose disk's bound is below the threshold; ``values`` and
    ``pending``: room for the bounds found with square roots and the polygons still to measure.

    Each disk's bound is first found within ``_TOL_M`` with square roots; its exact value (with
    numpy's hypot) only where that decides something: near the threshold, or near the minimum.

    With ``use_memo``, ``memo`` ``(3, M)`` keeps per prism the plan-view parts that do not
    depend on the body's bottom (NaN until computed): the disk's distance with square roots and
    with hypot, and the polygon's signed distance (the rounding of more than one row): the
    quill's at the same tip in every layer.
    """
    best = math.inf  # exact values
    fast = math.inf  # bounds within the tolerance
    polygons = 0
    for k in range(disks.shape[0]):
        near[k], pending[k] = False, False
        if not which[k]:
            continue
        if use_memo and memo[0, k] == memo[0, k]:
            d = memo[0, k]
        else:
            d = _point_segment_fast(disks[k, 0], disks[k, 1], ax, ay, bx, by)
            if use_memo:
                memo[0, k] = d
        value = _solid_fast(d - disks[k, 2] - radius, zb, disks[k, 3])
        if abs(value - exact_below_m) <= 2.0 * _TOL_M:
            value = _disk_exact(disks, k, ax, ay, bx, by, radius, zb, memo, use_memo)
        if value < exact_below_m:
            near[k] = True
        values[k] = value
        pending[k] = near[k] and disks[k, 4] == 0.0
        if pending[k]:
            polygons += 1
        else:
            fast = min(fast, value)
    # The near polygons' exact distances, nearest disk first: a disk's bound is below its
    # polygon's distance, so one whose bound is beyond the smallest value known cannot be the
    # minimum and needs no exact distance.
    done = 0
    while done < polygons:
        k_min, low = -1, math.inf
        for k in range(disks.shape[0]):
            if pending[k] and values[k] <= low:
                k_min, low = k, values[k]
        pending[k_min] = False
        done += 1
        if low > min(best, fast + _TOL_M) + 2.0 * _TOL_M:
            continue
        keep = use_memo and not one_row[k_min]
        if keep and memo[2, k_min] == memo[2, k_min]:
            sd = memo[2, k_min]
        else:
            sd = math.inf
            mode = rounding[0] if one_row[k_min] else rounding[1]
            for p in range(pieces[k_min, 0], pieces[k_min, 1]):
                piece = _segment_convex(
                    ax, ay, bx, by, verts, axes, pieces[p, 2], pieces[p, 3], mode
                )
                sd = min(sd, piece)
            if keep:
                memo[2, k_min] = sd
        best = min(best, _solid(sd - radius, zb, disks[k_min, 3]))
    if fast <= best + 2.0 * _TOL_M:
        cut = min(fast, best) + 2.0 * _TOL_M
        for k in range(disks.shape[0]):
            exact = near[k] and disks[k, 4] == 0.0
            if which[k] and not exact and values[k] <= cut:
                value = _disk_exact(disks, k, ax, ay, bx, by, radius, zb, memo, use_memo)
                best = min(best, value)
    return best


@numba.njit(cache=True, inline="always")
def _disk_exact(
    disks: FloatArray,
    k: int,
    ax: float,
    ay: float,
    bx: float,
    by: float,
    radius: float,
    zb: float,
    memo: FloatArray,
    use_memo: bool,
) -> float:
    """:func:`_disk_bound`, its plan-view distance kept in ``memo`` (see :func:`_body_bound`)."""
    if use_memo and memo[1, k] == memo[1, k]:
        d = memo[1, k]
    else:
        d = _point_segment(disks[k, 0], disks[k, 1], ax, ay, bx, by)
        if use_memo:
            memo[1, k] = d
    return _solid(d - disks[k, 2] - radius, zb, disks[k, 3])


@numba.njit(cache=True)
def arm_ends(q: FloatArray, lengths: FloatArray) -> FloatArray:
    """Per configuration ``(theta1, theta2, ...)``, the elbow and the tip ``(x, y)``: ``(N, 4)``
    (``scara.bodies._footprints``' arithmetic)."""
    l1, l2 = lengths[0], lengths[1]
    ends = np.empty((q.shape[0], 4))
    for i in range(q.shape[0]):
        t1 = q[i, 0]
        jx, jy = l1 * np.cos(t1), l1 * np.sin(t1)
        t12 = t1 + q[i, 1]
        ends[i, 0], ends[i, 1] = jx, jy
        ends[i, 2], ends[i, 3] = jx + l2 * np.cos(t12), jy + l2 * np.sin(t12)
    return ends


@numba.njit(cache=True, inline="always")
def _segment(ends: FloatArray, i: int, body: int) -> tuple[float, float, float, float]:
    """Body ``body``'s segment at configuration ``i``: link 1 from the base to the elbow, link 2
    from the elbow to the tip, the quill at the tip."""
    if body == 0:
        return 0.0, 0.0, ends[i, 0], ends[i, 1]
    if body == 1:
        return ends[i, 0], ends[i, 1], ends[i, 2], ends[i, 3]
    return ends[i, 2], ends[i, 3], ends[i, 2], ends[i, 3]


@numba.njit(cache=True)
def arm_bounds_compiled(
    ends: FloatArray,
    d3: FloatArray,
    bodies: FloatArray,
    which: NDArray[np.bool_],
    exact_below_m: float,
    disks: FloatArray,
    pieces: NDArray[np.int64],
    verts: FloatArray,
    axes: FloatArray,
    active: NDArray[np.bool_],
    rounding: NDArray[np.int64],
    quill_memo: FloatArray,
) -> FloatArray:
    """:func:`arm_bounds` on :func:`arm_ends` and :class:`PackedPrisms`' arrays, for other
    compiled loops (``d3`` per configuration); rows that are not ``active`` are left ``inf``
    (the others are as if all were computed). ``quill_memo``: ``(N, 3, M)`` plan-view parts of
    the quill's distances kept from another call on the same configurations at another ``d3``
    and added to (:func:`_body_bound`), or empty."""
    n, m = ends.shape[0], disks.shape[0]
    out = np.full((n, 3), np.inf)
    # How many configurations are near each prism (numpy's exact distance had that many rows,
    # which decides its rounding, see rounded_dot), and the last of them.
    count = np.zeros((3, m), dtype=np.int64)
    last = np.zeros((3, m), dtype=np.int64)
    one_row = np.zeros(m, dtype=np.bool_)
    near = np.zeros(m, dtype=np.bool_)
    values = np.zeros(m)
    pending = np.zeros(m, dtype=np.bool_)
    measured = np.zeros(3, dtype=np.bool_)
    memo_on = quill_memo.shape[0] == n and n > 0
    spare = np.empty((3, m))
    for body in range(3):
        for k in range(m):
            measured[body] = measured[body] or which[body, k]
    for i in range(n):
        if not active[i]:
            continue
        for body in range(3):
            if not measured[body]:
                continue
            ax, ay, bx, by = _segment(ends, i, body)
            zb = bodies[body, 1] - (d3[i] if body == 2 else 0.0)
            out[i, body] = _body_bound(
                ax,
                ay,
                bx,
                by,
                bodies[body, 0],
                zb,
                exact_below_m,
                which[body],
                one_row,
                rounding,
                disks,
                pieces,
                verts,
                axes,
                near,
                values,
                pending,
                quill_memo[i] if memo_on and body == 2 else spare,
                memo_on and body == 2,
            )
            for k in range(m):
                if near[k]:
                    count[body, k] += 1
                    last[body, k] = i
    for body in range(3):
        # A prism near one active configuration alone: is it near an inactive one too?
        for k in range(m):
            if count[body, k] != 1 or disks[k, 4] != 0.0:
                continue
            for i in range(n):
                if active[i]:
                    continue
                ax, ay, bx, by = _segment(ends, i, body)
                zb = bodies[body, 1] - (d3[i] if body == 2 else 0.0)
                radius = bodies[body, 0]
                d = _point_segment_fast(disks[k, 0], disks[k, 1], ax, ay, bx, by)
                value = _solid_fast(d - disks[k, 2] - radius, zb, disks[k, 3])
                if abs(value - exact_below_m) <= 2.0 * _TOL_M:
                    value = _disk_bound(disks, k, ax, ay, bx, by, radius, zb)
                if value < exact_below_m:
                    count[body, k] += 1
                    break
        # Where a prism was near one configuration alone, that one again with one-row rounding.
        redo = False
        for k in range(m):
            one_row[k] = count[body, k] == 1 and disks[k, 4] == 0.0
            redo = redo or one_row[k]
        if not redo:
            continue
        for k in range(m):
            if one_row[k]:
                i = last[body, k]
                ax, ay, bx, by = _segment(ends, i, body)
                zb = bodies[body, 1] - (d3[i] if body == 2 else 0.0)
                out[i, body] = _body_bound(
                    ax,
                    ay,
                    bx,
                    by,
                    bodies[body, 0],
                    zb,
                    exact_below_m,
                    which[body],
                    one_row,
                    rounding,
                    disks,
                    pieces,
                    verts,
                    axes,
                    near,
                    values,
                    pending,
                    quill_memo[i] if memo_on and body == 2 else spare,
                    memo_on and body == 2,
                )
        one_row[:] = False
    return out


class PackedPrisms:
    """Prisms as the compiled loop reads them.

    ``disks`` ``(M, 5)``: each prism's bounding disk (centre x, y, radius), its height, and 1 for a
    circle (whose disk is its footprint). ``pieces``: rows ``0..M-1`` give a prism's piece rows
    ``[start, stop)`` (columns 0, 1); a piece's row gives its vertex rows ``[start, stop)``
    (columns 2, 3). ``verts`` ``(V, 2)``: the pieces' vertices (convex, counter-clockwise);
    ``axes`` ``(V, 4)``: per vertex, the unit normal of the edge that starts there and the
    piece's extent along it (min, max), as ``scara.bodies._segment_convex`` computes them.
    """

    def __init__(self, prisms: Sequence[Prism], disks: Sequence[tuple[FloatArray, float]]) -> None:
        m = len(prisms)
        self.disks = np.zeros((m, 5))
        rows: list[list[int]] = [[0, 0, 0, 0] for _ in range(m)]
        verts: list[FloatArray] = [np.zeros((0, 2))]
        axes: list[FloatArray] = [np.zeros((0, 4))]
        count = 0
        for k, (prism, (center, radius)) in enumerate(zip(prisms, disks, strict=True)):
            circle = prism.kind is PrismKind.CIRCLE
            self.disks[k] = (center[0], center[1], radius, prism.height_m, float(circle))
            start = len(rows)
            for piece in () if circle else prism.convex_pieces:
                rows.append([0, 0, count, count + piece.shape[0]])
                count += piece.shape[0]
                verts.append(np.asarray(piece, dtype=float))
                axes.append(_piece_axes(piece))
            rows[k][0], rows[k][1] = start, len(rows)
        self.pieces = np.array(rows, dtype=np.int64).reshape(-1, 4)
        self.verts = np.ascontiguousarray(np.vstack(verts))
        self.axes = np.ascontiguousarray(np.vstack(axes))


def _piece_axes(poly: FloatArray) -> FloatArray:
    """A convex piece's edge normals and its extent along each, ``(K, 4)``, by
    ``scara.bodies._segment_convex``'s own numpy expressions."""
    nxt = np.roll(poly, -1, axis=0)
    edge = nxt - poly
    normal = np.stack([edge[:, 1], -edge[:, 0]], axis=1) / np.hypot(*edge.T)[:, None]
    proj = poly @ normal.T
    return np.column_stack([normal, proj.min(axis=0), proj.max(axis=0)])


def arm_bounds(
    q: FloatArray,
    lengths: tuple[float, float],
    bodies: FloatArray,
    which: NDArray[np.bool_],
    exact_below_m: float,
    packed: PackedPrisms,
) -> FloatArray:
    """Per configuration ``q`` ``(N, 3)`` and moving body, the lower bound of
    ``scara.bodies.clearance_bounds`` ``(N, 3)`` [m] (link 1, link 2, quill; ``inf`` where
    ``which`` names no prism). ``lengths``: ``(l1, l2)``; ``bodies`` ``(3, 2)``: per body its
    radius and bottom (the quill's: the tip's height at ``d3 = 0``); ``which`` ``(3, M)``: the
    prisms each body is measured against."""
    q = np.ascontiguousarray(q, dtype=np.float64)
    return np.asarray(
        arm_bounds_compiled(
            arm_ends(q, np.asarray(lengths, dtype=np.float64)),
            np.ascontiguousarray(q[:, 2]),
            np.ascontiguousarray(bodies, dtype=np.float64),
            np.ascontiguousarray(which, dtype=np.bool_),
            float(exact_below_m),
            packed.disks,
            packed.pieces,
            packed.verts,
            packed.axes,
            np.ones(q.shape[0], dtype=np.bool_),
            np.array(numpy_rounding(), dtype=np.int64),
            np.zeros((0, 3, len(packed.disks))),
        ),
        dtype=float,
    )
