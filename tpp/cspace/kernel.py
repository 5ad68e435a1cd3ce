"""The compiled body of :meth:`tpp.cspace.checker.ArmChecker.rooms`: per configuration, the
bodies' clearances (:mod:`scara.distance_kernel`), the tool tip's room in the map rectangle, the
elbow's sign and the joint limits, in one pass (the same arithmetic as the numpy expressions it
replaces: equal results, bit for bit).
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numpy.typing import NDArray

from scara.distance_kernel import PackedPrisms, arm_bounds_compiled, arm_ends, numpy_rounding

__all__ = ["rooms"]

FloatArray = NDArray[np.float64]

_NONE = np.zeros(0)


@numba.njit(cache=True)
def _rooms(
    q: FloatArray,
    d3: float,
    lengths: FloatArray,
    bodies: FloatArray,
    which: NDArray[np.bool_],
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
) -> FloatArray:
    n = q.shape[0]
    ends = arm_ends(q, lengths)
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


def rooms(
    q: FloatArray,
    d3_m: float,
    lengths: tuple[float, float],
    bodies: FloatArray,
    which: NDArray[np.bool_],
    exact_below_m: float,
    packed: PackedPrisms,
    reach_m: float,
    given: dict[str, FloatArray],
    box: FloatArray,
    elbow: float,
    limits: FloatArray,
    norms: FloatArray,
    skip_below: float = -math.inf,
) -> FloatArray:
    """:meth:`~tpp.cspace.checker.ArmChecker.rooms` ``(N, 5)`` for configurations ``q``
    ``(N, 2)`` at ``d3_m``: the bodies' columns ``given`` (by name), the others the clearance
    bound less ``reach_m``; ``box`` rows: the map's low corner, its high corner and (first
    column) the tip's tolerance; ``elbow`` NaN when free; ``limits``: the joint box, widened by
    the caller's tolerance; ``norms``: the columns' speed bounds (``room_rad``'s divisors).

    Rows whose tip and elbow columns alone give a room of at most ``skip_below`` [rad] get no
    body distances: their body columns are ``inf`` (rows outside the joint limits get none
    either: every column there is ``-inf``).
    """
    return np.asarray(
        _rooms(
            np.ascontiguousarray(q, dtype=np.float64),
            float(d3_m),
            np.asarray(lengths, dtype=np.float64),
            bodies,
            np.ascontiguousarray(which),
            float(exact_below_m),
            packed.disks,
            packed.pieces,
            packed.verts,
            packed.axes,
            float(reach_m),
            _column(given, "link1"),
            _column(given, "link2"),
            _column(given, "quill"),
            box,
            float(elbow),
            limits,
            norms,
            float(skip_below),
            np.array(numpy_rounding(), dtype=np.int64),
        ),
        dtype=float,
    )


def _column(given: dict[str, FloatArray], name: str) -> FloatArray:
    """A body's given column, or an empty one (computed)."""
    return np.ascontiguousarray(given.get(name, _NONE), dtype=np.float64)
