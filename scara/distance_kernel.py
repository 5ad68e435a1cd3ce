"""The compiled inner loop of :func:`scara.bodies.clearance_bounds`: per configuration and moving
body, a lower bound on the body's distance to the nearest prism, exact below a threshold.

The arithmetic is :mod:`scara.bodies`' own, one configuration at a time (no ``(N, K)``
temporaries): the prisms' bounding disks first, the separating-axis signed distance to each
convex piece only where the disk's bound is below ``exact_below_m``. The results are equal to the
numpy functions' bit for bit (the tests compare both), rounding included: numpy's matrix products
of two-term dot products round as a fused multiply-add, in an order that depends on whether the
product has one row or more (OpenBLAS's vector or matrix kernel); this loop finds the order once
(:func:`scara.distance_primitives.numpy_rounding`) and counts, per prism, how many
configurations numpy's code would have measured. The numpy functions of :mod:`scara.bodies`
stay the reference; ``body_distances`` uses them.

Why compiled (measured with ``scara-tpp bench arm``, see docs/benchmarks.md): the whole arm's
planner spends most of its time in these distances, called thousands of times per plan on one to
tens of thousands of configurations; numpy's cost there is its temporaries and its per-call
overhead, not the arithmetic.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numba
import numpy as np
from numpy.typing import NDArray

from scara.distance_primitives import (
    TOL_M,
    disk_exact,
    numpy_rounding,
    point_segment_fast,
    segment_convex,
    solid,
    solid_fast,
)
from scara.prisms import Prism, PrismKind

__all__ = ["PackedPrisms", "arm_bounds", "arm_bounds_compiled", "arm_ends"]

FloatArray = NDArray[np.float64]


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

    Each disk's bound is first found within ``TOL_M`` with square roots; its exact value (with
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
            d = point_segment_fast(disks[k, 0], disks[k, 1], ax, ay, bx, by)
            if use_memo:
                memo[0, k] = d
        value = solid_fast(d - disks[k, 2] - radius, zb, disks[k, 3])
        if abs(value - exact_below_m) <= 2.0 * TOL_M:
            value = disk_exact(disks, k, ax, ay, bx, by, radius, zb, memo, use_memo)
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
        if low > min(best, fast + TOL_M) + 2.0 * TOL_M:
            continue
        keep = use_memo and not one_row[k_min]
        if keep and memo[2, k_min] == memo[2, k_min]:
            sd = memo[2, k_min]
        else:
            sd = math.inf
            mode = rounding[0] if one_row[k_min] else rounding[1]
            for p in range(pieces[k_min, 0], pieces[k_min, 1]):
                piece = segment_convex(
                    ax, ay, bx, by, verts, axes, pieces[p, 2], pieces[p, 3], mode
                )
                sd = min(sd, piece)
            if keep:
                memo[2, k_min] = sd
        best = min(best, solid(sd - radius, zb, disks[k_min, 3]))
    if fast <= best + 2.0 * TOL_M:
        cut = min(fast, best) + 2.0 * TOL_M
        for k in range(disks.shape[0]):
            exact = near[k] and disks[k, 4] == 0.0
            if which[k] and not exact and values[k] <= cut:
                value = disk_exact(disks, k, ax, ay, bx, by, radius, zb, memo, use_memo)
                best = min(best, value)
    return best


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
                d = point_segment_fast(disks[k, 0], disks[k, 1], ax, ay, bx, by)
                value = solid_fast(d - disks[k, 2] - radius, zb, disks[k, 3])
                if abs(value - exact_below_m) <= 2.0 * TOL_M:
                    value = disk_exact(disks, k, ax, ay, bx, by, radius, zb, spare, False)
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
    piece's extent along it (min, max), as ``scara.bodies.segment_convex`` computes them.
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
    ``scara.bodies.segment_convex``'s own numpy expressions."""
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
