"""The plan-view primitives of the compiled distances (:mod:`scara.distance_kernel`): a point's
distance to a segment, a segment's signed distance to a convex piece (separating axes), the
solids' distance from the plan view and the heights, each as :mod:`scara.bodies` computes it for
one value, with the rounding of numpy's matrix products (:func:`numpy_rounding`).
"""

from __future__ import annotations

import functools
import math
from typing import Any

import numba
import numpy as np
from llvmlite import ir
from numba import types
from numba.extending import intrinsic
from numpy.typing import NDArray

__all__ = [
    "FUSED_FIRST",
    "FUSED_SECOND",
    "PLAIN",
    "TOL_M",
    "disk_exact",
    "numpy_rounding",
    "point_segment",
    "point_segment_fast",
    "rounded_dot",
    "segment_convex",
    "solid",
    "solid_fast",
]

FloatArray = NDArray[np.float64]

#: The most a square-root value (``sqrt(x*x + y*y)``) differs from numpy's ``hypot`` in
#: distances of up to kilometres [m] (a few 1e-16 relative; this is 1e-12 absolute).
TOL_M = 1e-12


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
    """How this machine's numpy rounds the products of :func:`segment_convex`, with one row and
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
def point_segment(px: float, py: float, ax: float, ay: float, bx: float, by: float) -> float:
    """``scara.bodies.point_segment`` for one point and one segment."""
    abx, aby = bx - ax, by - ay
    apx, apy = px - ax, py - ay
    den = abx * abx + aby * aby
    t = apx * abx + apy * aby
    t = min(max(t / den, 0.0), 1.0) if den > 0 else 0.0
    return math.hypot(apx - t * abx, apy - t * aby)


@numba.njit(cache=True, inline="always")
def point_segment_fast(px: float, py: float, ax: float, ay: float, bx: float, by: float) -> float:
    """:func:`point_segment` within ``TOL_M`` (a square root for ``hypot``: seven times
    faster), to find the few values whose exact rounding matters."""
    abx, aby = bx - ax, by - ay
    apx, apy = px - ax, py - ay
    den = abx * abx + aby * aby
    t = apx * abx + apy * aby
    t = min(max(t / den, 0.0), 1.0) if den > 0 else 0.0
    ex, ey = apx - t * abx, apy - t * aby
    return math.sqrt(ex * ex + ey * ey)


@numba.njit(cache=True, inline="always")
def solid_fast(sd_xy: float, zb: float, height: float) -> float:
    """:func:`solid` within ``TOL_M``."""
    dz = zb - height
    if sd_xy > 0 and dz > 0:
        return math.sqrt(sd_xy * sd_xy + dz * dz)
    return max(sd_xy, dz)  # one of them apart: hypot(x, 0) is x exactly


@numba.njit(cache=True, inline="always")
def solid(sd_xy: float, zb: float, height: float) -> float:
    """``scara.bodies._solid_distance`` for one value."""
    dz = zb - height
    if sd_xy > 0 or dz > 0:
        return math.hypot(max(sd_xy, 0.0), max(dz, 0.0))
    return max(sd_xy, dz)


@numba.njit(cache=True)
def segment_convex(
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
    """``scara.bodies.segment_convex`` for one segment and the piece ``verts[v0:v1]``;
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
        fast = min(fast, point_segment_fast(ax, ay, px, py, qx, qy))
        fast = min(fast, point_segment_fast(bx, by, px, py, qx, qy))
        fast = min(fast, point_segment_fast(px, py, ax, ay, bx, by))
    cut = fast + 2.0 * TOL_M
    dist = math.inf
    for j in range(v0, v1):
        k = j + 1 if j + 1 < v1 else v0
        px, py, qx, qy = verts[j, 0], verts[j, 1], verts[k, 0], verts[k, 1]
        if point_segment_fast(ax, ay, px, py, qx, qy) <= cut:
            dist = min(dist, point_segment(ax, ay, px, py, qx, qy))
        if point_segment_fast(bx, by, px, py, qx, qy) <= cut:
            dist = min(dist, point_segment(bx, by, px, py, qx, qy))
        if point_segment_fast(px, py, ax, ay, bx, by) <= cut:
            dist = min(dist, point_segment(px, py, ax, ay, bx, by))
    return dist


@numba.njit(cache=True, inline="always")
def disk_exact(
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
    """The exact bound of prism ``k``'s disk (``scara.bodies``' arithmetic); with ``use_memo``,
    its plan-view distance kept in ``memo`` (``scara.distance_kernel._body_bound``)."""
    if use_memo and memo[1, k] == memo[1, k]:
        d = memo[1, k]
    else:
        d = point_segment(disks[k, 0], disks[k, 1], ax, ay, bx, by)
        if use_memo:
            memo[1, k] = d
    return solid(d - disks[k, 2] - radius, zb, disks[k, 3])
